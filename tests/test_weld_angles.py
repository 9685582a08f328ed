"""A welder's tolerance: travel and work angles in the seam frame, in solvers and verifier."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from redres.bounds.displacement import displacement_bound
from redres.core.compiled import COMPILED
from redres.errors import ScenarioError
from redres.methods.registry import resolve
from redres.methods.sequential import why_unmet
from redres.results.summary import summary_dict
from redres.runner import run_scenario
from redres.scenario.file import builtin_text, parse_scenario
from redres.solvers.pattern_search import kernel, serial_kernel
from redres.spatial.problem import SpatialProblem, build_spatial_problem
from redres.spatial.rotations import axis_angle_matrix, matrix_to_quaternion, quaternion_to_matrix
from redres.spatial.scenario import SpatialScenario
from redres.spatial.verify import verify_spatial_trajectory
from redres.spatial.weld_angles import path_frames, weld_angles

SEAM = Path(__file__).resolve().parents[1] / "benchmarks" / "data" / "ur5-torch-seam.toml"
CONE = "orientation_deg = 0.5"
BOX = "travel_angle_deg = 10.0\nwork_angle_deg = 3.0"
CIRCLE_CONE = "orientation_deg = 0.5                       # angle between torch axes"


def seam(*replacements: tuple[str, str]) -> SpatialScenario:
    """The straight torch seam (free torch axis) with its text edited."""
    text = SEAM.read_text()
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    loaded = parse_scenario(text, source="seam.toml", base_dir=SEAM.parent)
    assert isinstance(loaded, SpatialScenario)
    return loaded


def circle(free_axis: bool = True) -> SpatialScenario:
    """ur5-seam (a full circle) with ±10° travel, ±3° work (and ±5° twist without free axis)."""
    text = builtin_text("ur5-seam").replace(CIRCLE_CONE, BOX + ("" if free_axis else "\n" + CONE))
    if not free_axis:
        text = text.replace("free_axis = true ", "free_axis = false ")
        text = text.replace(CONE, "orientation_deg = 5.0")
    loaded = parse_scenario(text, source="circle.toml")
    assert isinstance(loaded, SpatialScenario)
    return loaded


@pytest.mark.parametrize(
    ("new", "key", "words"),
    [
        ("travel_angle_deg = 10.0", "tolerance.work_angle_deg", "together"),
        ("work_angle_deg = 3.0", "tolerance.travel_angle_deg", "together"),
        ("travel_angle_deg = 0.0\nwork_angle_deg = 3.0", "tolerance.travel_angle_deg", "> 0"),
        ("travel_angle_deg = 10.0\nwork_angle_deg = -3", "tolerance.work_angle_deg", "> 0"),
        ("travel_angle_deg = 90\nwork_angle_deg = 3", "tolerance.travel_angle_deg", "< 90"),
        ("travel_angle_deg = '10'\nwork_angle_deg = 3", "tolerance.travel_angle_deg", "number"),
        (CONE + "\n" + BOX, "tolerance.orientation_deg", "replace the cone"),
        (BOX + "\nfree_axis = false", "tolerance.orientation_deg", "missing"),
    ],
)
def test_bad_angles_are_one_line_errors(new: str, key: str, words: str) -> None:
    free = "" if "free_axis" in new else "\nfree_axis = true"
    text = SEAM.read_text().replace(CONE + "\nfree_axis = true", new + free)
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(text, source="bad.toml", base_dir=SEAM.parent)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"bad.toml: {key}:"), message
    assert words in message, message


def test_a_path_without_travel_direction_is_refused() -> None:
    along_axis = "end = [0.45, -0.25, 0.05, 0.0, 1.0, 0.0, 0.0]"  # straight down the torch
    with pytest.raises(ScenarioError) as caught:
        seam((CONE, BOX), ("end = [0.45, 0.25, 0.15, 0.0, 1.0, 0.0, 0.0]", along_axis))
    assert str(caught.value).startswith("seam.toml: tolerance.travel_angle_deg: the path has no")


def test_the_keys_load_as_radians_and_the_cone_is_the_inner_one() -> None:
    tolerance = seam((CONE, BOX)).tolerance
    assert tolerance.travel_angle == pytest.approx(math.radians(10.0))
    assert tolerance.work_angle == pytest.approx(math.radians(3.0))
    assert tolerance.twist_angle is None and tolerance.free_axis
    assert tolerance.orientation == pytest.approx(math.radians(3.0))
    assert seam().tolerance.travel_angle is None


def test_path_frames_on_a_circle_with_an_approach(rng: np.random.Generator) -> None:
    scenario = parse_scenario(
        builtin_text("ur5-seam")
        .replace(CIRCLE_CONE, BOX)
        .replace("steps = 90 ", "approach = 0.02\nsteps = 90 ")
    )
    targets = np.asarray(scenario.targets)
    axes = quaternion_to_matrix(targets[:, 3:])[:, :, 2]
    travel, binormal = path_frames(targets[:, :3], axes)
    np.testing.assert_allclose(np.linalg.norm(travel, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(binormal, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(travel * axes, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(binormal * axes, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.cross(travel, binormal), axes, atol=1e-12)  # right-handed
    seam_poses = scenario.seam
    assert seam_poses is not None
    first = seam_poses[0] - 1  # 0-based index of the seam's first pose
    # the approach runs along the torch axis: its poses borrow the seam's first frame
    np.testing.assert_allclose(travel[:first], np.tile(travel[first], (first, 1)))
    # on the seam the travel direction is the circle's tangent (central differences)
    i = first + 10 + int(rng.integers(40))
    chord = targets[i + 1, :3] - targets[i - 1, :3]
    np.testing.assert_allclose(travel[i], chord / np.linalg.norm(chord), atol=1e-12)


def test_angles_of_a_tilted_torch() -> None:
    """A torch turned by 4° about b leans 4° forward (toward t'); about t', 4° toward -b;
    about its own axis, it twists by 4°."""
    desired = quaternion_to_matrix(np.array([0.0, 1.0, 0.0, 0.0]))  # torch down
    travel, binormal = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    tilt = math.radians(4.0)
    cases = [
        (axis_angle_matrix(binormal, tilt), (tilt, 0.0, 0.0)),
        (axis_angle_matrix(travel, tilt), (0.0, -tilt, 0.0)),
        (axis_angle_matrix(desired[:, 2], tilt), (0.0, 0.0, tilt)),
    ]
    for turn, expected in cases:
        angles = weld_angles(turn @ desired, desired, travel, binormal)
        np.testing.assert_allclose(angles, expected, atol=1e-12)


@pytest.mark.parametrize("free_axis", [True, False])
def test_residual_jacobian_matches_finite_differences(
    free_axis: bool, rng: np.random.Generator
) -> None:
    problem = build_spatial_problem(circle(free_axis))
    q0 = np.asarray(problem.initial_joints, dtype=float)
    h = 1e-6
    for _ in range(4):
        q = q0 + rng.normal(0.0, 0.2, q0.size)
        target = problem.targets[int(rng.integers(problem.n_poses))]
        jac = problem.task_jacobian(q, target)
        numeric = np.column_stack(
            [
                (
                    problem.task_residual(q + h * e, target)
                    - problem.task_residual(q - h * e, target)
                )
                / (2 * h)
                for e in np.eye(q.size)
            ]
        )
        np.testing.assert_allclose(-numeric, jac, atol=1e-7)
        rotation = -problem.task_residual(q, target)[3:]
        errors = problem.weld_errors(q, target)
        np.testing.assert_allclose(np.abs(rotation[: errors.size]), errors, atol=1e-12)
        assert free_axis == (rotation[2] == 0.0)
    with pytest.raises(ValueError, match="needs the pose"):
        problem.task_jacobian(q0)


@pytest.mark.parametrize("free_axis", [True, False])
def test_the_verifier_measures_the_same_angles(free_axis: bool, rng: np.random.Generator) -> None:
    scenario = circle(free_axis)
    problem = build_spatial_problem(scenario)
    q0 = scenario.initial_joints()
    rows = np.vstack([q0, q0 + rng.normal(0.0, 0.05, (6, q0.size))])
    check = verify_spatial_trajectory(scenario, rows, check_box=False, expect_complete=False)
    errors = problem.weld_errors(rows[1:], problem.targets[:6])
    assert check.max_travel_angle_rad == pytest.approx(errors[:, 0].max(), abs=1e-9)
    assert check.max_work_angle_rad == pytest.approx(errors[:, 1].max(), abs=1e-9)
    if free_axis:
        assert check.max_twist_angle_rad is None
    else:
        assert check.max_twist_angle_rad == pytest.approx(errors[:, 2].max(), abs=1e-9)
    constraints = problem.constraints(rows[1:], problem.targets[:6])
    for pose in range(1, 7):
        weld_rows = constraints[pose - 1, 1 : 1 + errors.shape[1]]
        said = [f for f in check.failures if f.startswith(f"pose {pose}: ") and "angle" in f]
        assert len(said) == int(np.sum(weld_rows > 1e-9)), (said, weld_rows)


def _tilted(axis: str, degrees: float) -> SpatialScenario:
    """The straight seam, its targets turned about the seam frame's b or t' (torch down,
    travel +y: b = +x, t' = +y)."""
    turn = axis_angle_matrix(
        np.array([1.0, 0.0, 0.0] if axis == "b" else [0.0, 1.0, 0.0]), math.radians(degrees)
    )
    quat = matrix_to_quaternion(turn @ quaternion_to_matrix(np.array([0.0, 1.0, 0.0, 0.0])))
    shown = ", ".join(f"{v:.15g}" for v in quat)
    return seam(
        (CONE, BOX),
        ("-0.25, 0.15, 0.0, 1.0, 0.0, 0.0]", f"-0.25, 0.15, {shown}]"),
        ("0.25, 0.15, 0.0, 1.0, 0.0, 0.0]", f"0.25, 0.15, {shown}]"),
    )


def test_a_travel_tilt_of_5_deg_is_accepted_a_work_tilt_rejected() -> None:
    """The trajectory that meets the seam with its torch straight down (within 0.5°) meets
    the targets tilted 5° in travel (±10°) and misses those tilted 5° in work (±3°)."""
    solved = run_scenario(seam(), "slsqp")
    assert solved.verification.ok
    rows = solved.result.trajectory
    for axis, accepted in (("b", True), ("t'", False)):
        scenario = _tilted(axis, 5.0)
        check = verify_spatial_trajectory(scenario, rows)
        assert check.ok == accepted, check.failures[:3]
        tilt = check.max_travel_angle_rad if axis == "b" else check.max_work_angle_rad
        assert tilt is not None and 4.4 < math.degrees(tilt) < 5.6
        problem = build_spatial_problem(scenario)
        worst = problem.constraints(rows[1:], problem.targets)[:, 1:3].max()
        assert (worst <= 0.0) == accepted
        if not accepted:
            assert "work angle" in check.failures[0] and "outside ±3 deg" in check.failures[0]
            step = problem.step(1, rows[0])
            errors, clearance, met = step.check(rows[1])
            reason = why_unmet(step, rows[1], errors, float(np.min(clearance)))
            assert not met and "best work angle" in reason and "tolerance 3 deg" in reason
            assert "travel" not in reason and "orientation" not in reason, reason


@pytest.mark.parametrize("method", ["slsqp", "dynamic_programming"])
def test_the_box_is_honoured_and_never_costs_more_than_a_3_deg_cone(method: str) -> None:
    """±10° travel × ±3° work holds the 3° cone: the verifier keeps both angles, and the
    total Σ|Δq| is at most the cone's (measured figures in docs/weld-cell.md)."""
    box = run_scenario(seam((CONE, BOX)), method)
    cone = run_scenario(seam((CONE, "orientation_deg = 3.0")), method)
    assert box.verification.ok and cone.verification.ok
    assert box.result.success and cone.result.success
    travel = box.verification.max_travel_angle_rad
    work = box.verification.max_work_angle_rad
    assert travel is not None and work is not None
    assert travel <= math.radians(10.0) + 1e-9 and work <= math.radians(3.0) + 1e-9
    assert travel > math.radians(3.0)  # the box is used beyond the cone
    assert box.result.total_displacement_l1 <= cone.result.total_displacement_l1
    summary = summary_dict(box.scenario, box.result, box.verification, {})
    assert summary["max_travel_angle_deg"] == pytest.approx(math.degrees(travel))
    assert "max_twist_angle_deg" not in summary
    assert "max_travel_angle_deg" not in summary_dict(
        cone.scenario, cone.result, cone.verification, {}
    )


def test_pattern_search_and_the_jacobian_methods_keep_the_angles() -> None:
    """Every other per-pose method on the box (15 poses of the line): the verifier keeps the
    angles of every pose it solved."""
    end = "end = [0.45, 0.25, 0.15, 0.0, 1.0, 0.0, 0.0]"
    first_sixth = "end = [0.45, -0.16666666666666666, 0.15, 0.0, 1.0, 0.0, 0.0]"
    short = (CONE, BOX), (end, first_sixth), ("steps = 90", "steps = 15")  # same spacing
    problem: SpatialProblem = build_spatial_problem(seam(*short))
    assert problem.weld is not None
    for method in ("pattern_search", "gradient_projection", "extended_jacobian"):
        run = run_scenario(seam(*short), method)
        assert run.verification.ok, (method, run.verification.failures)
        assert run.result.success, (method, run.result.message)
        travel = run.verification.max_travel_angle_rad
        work = run.verification.max_work_angle_rad
        assert travel is not None and travel <= math.radians(10.0) + 1e-9
        assert work is not None and work <= math.radians(3.0) + 1e-9


def test_the_lower_bound_relaxes_to_the_box_corner() -> None:
    """The displacement bound with the box equals the one of the cone through its corner
    (a bound must relax: the box's inner 3° cone would overstate it)."""
    box = build_spatial_problem(seam((CONE, BOX)))
    corner = math.atan(math.hypot(math.tan(math.radians(10.0)), math.tan(math.radians(3.0))))
    assert box.orientation_radius == pytest.approx(corner, abs=1e-15)
    through_corner = build_spatial_problem(
        seam((CONE, f"orientation_deg = {math.degrees(corner)!r}"))
    )
    assert displacement_bound(box) == pytest.approx(displacement_bound(through_corner), abs=1e-12)
    inner = build_spatial_problem(seam((CONE, "orientation_deg = 3.0")))
    assert displacement_bound(box) <= displacement_bound(inner)


@pytest.mark.parametrize("free_axis", [True, False])
def test_the_compiled_serial_kernel_states_the_angles(
    free_axis: bool, rng: np.random.Generator
) -> None:
    problem = build_spatial_problem(circle(free_axis))
    step = problem.step(7, problem.initial_joints, use_box=False)
    packed = serial_kernel.pack_serial(step)
    assert packed is not None
    data_f, data_i = packed
    c = kernel.constraint_buffer(data_i)
    m = kernel.constraint_count(data_i)
    assert m == (3 if free_axis else 4) + problem.capsule_radii.size  # type: ignore[union-attr]
    limits = problem.spatial_chain.limits
    for q in rng.uniform(np.maximum(limits[:, 0], -4.0), np.minimum(limits[:, 1], 4.0), (30, 6)):
        kernel.evaluate(q, data_f, data_i, c)
        expected = problem.constraints(q[None], step.target)[0]
        np.testing.assert_allclose(c[:m], expected, rtol=0, atol=1e-12)


@pytest.mark.skipif(not COMPILED, reason="the kernel runs compiled only")
def test_compiled_and_numpy_pattern_search_agree_with_the_angles() -> None:
    problem = build_spatial_problem(circle())
    problem = dataclasses.replace(problem, targets=problem.targets[:3])
    fast = resolve(problem, "pattern_search")
    slow = resolve(problem, "pattern_search", {"backend": "numpy"})
    assert fast.success and slow.success
    assert fast.total_displacement_l1 == pytest.approx(slow.total_displacement_l1, abs=1e-9)


def test_clearance_png_draws_the_angles_against_their_limits() -> None:
    """The pictures judge a pose by the torch angles, not by the cone they replace."""
    pytest.importorskip("matplotlib")
    from redres.plots.clearance import clearance_figure
    from redres.plots.data import spatial_geometry

    end = "end = [0.45, 0.25, 0.15, 0.0, 1.0, 0.0, 0.0]"
    first_sixth = "end = [0.45, -0.16666666666666666, 0.15, 0.0, 1.0, 0.0, 0.0]"
    scenario = seam((CONE, BOX), (end, first_sixth), ("steps = 90", "steps = 15"))
    run = run_scenario(scenario, "slsqp")
    assert run.verification.ok
    assert math.degrees(run.verification.max_orientation_error_rad) > 3.0  # past the inner cone
    geo = spatial_geometry(scenario, run.result.trajectory, run.summary)
    assert geo.weld_errors is not None and geo.weld_errors.shape == (15, 2)
    assert not geo.unmet().any()
    bottom = clearance_figure(geo).axes[2]
    assert bottom.get_ylabel() == "torch angles [deg]"
    labels = bottom.get_legend_handles_labels()[1]
    assert "±10 deg" in labels and "±3 deg" in labels


def test_a_pose_missed_by_an_angle_points_to_its_key() -> None:
    from redres.cli.hints import next_steps

    message = "target (…) not met: best work angle 5.1 deg > tolerance 3 deg"
    hints = next_steps({"status": "infeasible", "message": message}, "seam.toml", True)
    assert any("tolerance.work_angle_deg" in hint for hint in hints), hints
    assert not any("orientation_deg" in hint or "travel" in hint for hint in hints), hints
