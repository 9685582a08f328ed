"""Reachability before the solve: an unreachable pose is named with how near the nearest
configuration comes and what stops it; the run stops there (exit 2, nothing written) unless
``--keep-going``; no built-in pose is refused."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redres.cli import main
from redres.core.kinds import build_problem
from redres.errors import UnreachablePoseError
from redres.runner import run_scenario
from redres.scenario.file import builtin_names, load_scenario, parse_scenario
from redres.scenario.reachability import check_reachability
from tests.test_fuzz import fk_tip

FAR_PLANAR = """
name = "far"
[robot]
kind = "planar"
link_lengths = [0.12, 0.12, 0.10, 0.05]
initial_joints = [0.72, 5.49, 5.55, 3.93]
[path]
kind = "poses"
poses = [[0.23, 0.0, 1.5708], [0.5, 0.0, 1.5708], [0.23, 0.01, 1.5708]]
[tolerance]
position = 0.001
orientation_deg = 0.1
[solver]
method = "self_motion"
"""


@pytest.mark.parametrize("name", builtin_names())
def test_no_pose_of_a_built_in_is_refused(name: str) -> None:
    if name.startswith(("panda", "ur5")):
        pytest.importorskip("yourdfpy")
    scenario = load_scenario(name)
    reach = check_reachability(scenario)
    assert reach.ok, reach.message()
    assert reach.n_poses == scenario.n_poses
    problem = build_problem(scenario)
    numeric = np.all(np.isfinite(reach.q), axis=1)
    # the configurations it found meet their poses within tolerance, inside the limits ...
    errors = problem.task_errors(reach.q[numeric], scenario.targets[numeric])
    assert np.all(errors <= np.array(problem.task_tolerances))
    limits = problem.robot.joint_limits
    if limits is not None:
        assert np.all((reach.q[numeric] >= limits[:, 0]) & (reach.q[numeric] <= limits[:, 1]))
    # ... and the others are inside the planar arm's annulus (closed form)
    for target in scenario.targets[~numeric]:
        assert problem.reach_shortfall(target) == 0.0


def test_a_planar_pose_out_of_reach_is_named_with_its_shortfall() -> None:
    reach = check_reachability(parse_scenario(FAR_PLANAR))
    assert [p.pose for p in reach.refused] == [2]
    far = reach.refused[0]
    # wrist p - l4 (cos phi, sin phi), about (0.5, -0.05); links 1..3 reach 0.34 m
    wrist = np.array([0.5, 0.0]) - 0.05 * np.array([np.cos(1.5708), np.sin(1.5708)])
    assert far.shortfall_m == pytest.approx(np.linalg.norm(wrist) - 0.34, abs=1e-12)
    assert far.position_error_m > 0.1
    assert "pose 2: nearest" in reach.message() and "beyond the arm's reach" in reach.message()


def test_a_spatial_pose_beyond_a_joint_limit_names_the_joint() -> None:
    pytest.importorskip("yourdfpy")
    from redres.spatial.rotations import matrix_to_quaternion

    scenario = load_scenario("panda-circle")
    chain = build_problem(scenario).spatial_chain
    # leaning forward to reach below the base needs joint 2 at 1.9 rad, beyond its limit
    # 1.7628 rad (and the flipped arm would need joints 1 and 2 beyond theirs)
    q = np.array([0.0, 1.9, 0.0, -0.5, 0.0, 1.5, 0.0])
    rot, pos = chain.tip_transform(q)
    targets = scenario.targets[:3].copy()
    targets[1] = np.concatenate([pos, matrix_to_quaternion(rot)])
    reach = check_reachability(dataclasses.replace(scenario, targets=targets))
    assert [p.pose for p in reach.refused] == [2]
    assert "panda_joint2" in reach.refused[0].at_limits
    assert reach.refused[0].position_error_m > scenario.tolerance.position
    assert "panda_joint2 at its limit" in reach.message()


def test_the_run_stops_before_the_solve_with_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "far.toml"
    path.write_text(FAR_PLANAR)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: ") and "pose 2: nearest" in err[-1]
    assert "ignoring obstacles" in err[-1] and "--keep-going" in err[-1]
    assert not out.exists()  # nothing written, not even the folder
    with pytest.raises(UnreachablePoseError) as caught:
        run_scenario(parse_scenario(FAR_PLANAR))
    assert caught.value.poses == (2,)


def test_keep_going_solves_the_rest_and_names_the_unreachable_poses(tmp_path: Path) -> None:
    path = tmp_path / "far.toml"
    path.write_text(FAR_PLANAR)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--keep-going"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reachability"]["unreachable_poses"] == [2]
    assert summary["reachability"]["ignores_obstacles"] is True
    met = [row for row in (out / "steps.csv").read_text().splitlines()[1:]]
    assert len(met) == 3  # poses 1 and 3 solved, pose 2 recorded as not met


def test_the_check_can_be_turned_off_in_the_file_and_on_the_command_line(
    tmp_path: Path,
) -> None:
    text = FAR_PLANAR.replace(
        'method = "self_motion"', 'method = "self_motion"\ncheck_reachability = false'
    )
    run = run_scenario(parse_scenario(text))  # the method itself reports the pose
    assert run.result.failed_pose == 2 and "reachability" not in run.summary
    path = tmp_path / "far.toml"
    path.write_text(FAR_PLANAR)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-check-reachability"]) == 1
    assert "reachability" not in json.loads((out / "summary.json").read_text())


def test_a_bad_check_reachability_value_is_refused_at_load_time() -> None:
    from redres.errors import ScenarioError

    text = FAR_PLANAR.replace(
        'method = "self_motion"', 'method = "self_motion"\ncheck_reachability = 1'
    )
    with pytest.raises(ScenarioError, match="solver.check_reachability: must be true or false"):
        parse_scenario(text)


def test_compare_refuses_an_unreachable_pose_once_before_any_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "far.toml"
    path.write_text(FAR_PLANAR)
    out = tmp_path / "cmp"
    assert main(["compare", str(path), "--out", str(out)]) == 2
    assert "pose 2: nearest" in capsys.readouterr().err
    assert not out.exists()


@st.composite
def limited_planar_paths(draw: st.DrawFn) -> str:
    """A planar arm with joint limits around a slow joint motion that traces its path, so
    every pose is met inside the limits (as tests/test_fuzz.py draws them, limits added)."""
    n = draw(st.integers(4, 6))
    lengths = [draw(st.floats(0.05, 0.3)) for _ in range(n)]
    q0 = np.array([draw(st.floats(-math.pi, math.pi)) for _ in range(n)])
    rate = np.radians([draw(st.floats(-2.0, 2.0)) for _ in range(n)])
    path = np.array([q0 + i * rate for i in range(1, 6)])
    margin = draw(st.floats(0.01, 0.3))
    lower, upper = np.min(path, axis=0) - margin, np.max(path, axis=0) + margin
    poses = [list(fk_tip(lengths, q)) for q in path]
    return "\n".join(
        [
            'name = "limited"',
            "[robot]",
            f"link_lengths = {lengths!r}",
            f"initial_joints = {[float(v) for v in np.clip(q0, lower, upper)]!r}",
            f"joint_limits = {[[float(a), float(b)] for a, b in zip(lower, upper, strict=True)]!r}",
            "[path]",
            'kind = "poses"',
            f"poses = {poses!r}",
            "[tolerance]",
            "position = 0.001",
            "orientation_deg = 0.1",
        ]
    )


@settings(max_examples=30, deadline=None)
@given(text=limited_planar_paths())
def test_a_pose_met_inside_the_limits_is_never_refused(text: str) -> None:
    reach = check_reachability(parse_scenario(text))
    assert reach.ok, reach.message()


def test_urdf_poses_of_random_configurations_are_never_refused() -> None:
    """Poses far apart (no path to follow): the batch and the warm start miss most of them,
    the analytic branches and the seeded starts must find each."""
    pytest.importorskip("yourdfpy")
    from redres.spatial.rotations import matrix_to_quaternion

    scenario = load_scenario("panda-circle")
    chain = build_problem(scenario).spatial_chain
    rng = np.random.default_rng(3)
    q = rng.uniform(chain.limits[:, 0], chain.limits[:, 1], size=(12, chain.n_joints))
    rot, pos = chain.tip_transform(q)
    targets = np.hstack([pos, matrix_to_quaternion(rot)])
    reach = check_reachability(dataclasses.replace(scenario, targets=targets))
    assert reach.ok, reach.message()


def test_sweep_refuses_an_unreachable_pose_once_before_any_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "far.toml"
    path.write_text(FAR_PLANAR)
    out = tmp_path / "sweep"
    argv = ["sweep", str(path), "--set", "use_step_box=true,false", "--out", str(out)]
    assert main(argv) == 2
    assert "pose 2: nearest" in capsys.readouterr().err
    assert not out.exists()
