"""Proven lower bounds on the least joint motion: enclosures, box graph, soundness of bounds."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import redres
from redres.bounds import intervals as iv
from redres.bounds import lower_bound_info, planar_branch_and_bound
from redres.bounds.boxes import Layer, box_paths
from redres.bounds.displacement import displacement_bound, planar_steps, spatial_steps
from redres.bounds.planar import enclose, wrapping
from redres.core.kinds import kind_of
from redres.planar.problem import PlanarProblem
from redres.planar.robot import PlanarRobot
from redres.planar.self_motion import SelfMotion, wrap_to_pi
from redres.scenario.file import load_scenario, parse_scenario
from redres.solvers.global_path.graph import StepCost, shortest_path
from tests.helpers import paper_text

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _inside(value: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return (value >= lo - 1e-12) & (value <= hi + 1e-12)


@SETTINGS
@given(st.integers(0, 2**32 - 1))
def test_interval_functions_enclose_every_sampled_value(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-10.0, 10.0, 50)
    hi = lo + rng.exponential(1.0, 50)
    x = lo + (hi - lo) * rng.uniform(0.0, 1.0, (200, 50))
    for function, exact in ((iv.cos, np.cos), (iv.sin, np.sin), (iv.square, np.square)):
        bottom, top = function((lo, hi))
        assert np.all(_inside(exact(x), bottom, top))
    other_lo = rng.uniform(-3.0, 3.0, 50)
    other_hi = other_lo + rng.exponential(1.0, 50)
    y = other_lo + (other_hi - other_lo) * rng.uniform(0.0, 1.0, (200, 50))
    bottom, top = iv.mul((lo, hi), (other_lo, other_hi))
    assert np.all(_inside(x * y, bottom, top))
    positive = (np.abs(other_lo) + 0.01, np.abs(other_lo) + 0.01 + np.abs(other_hi))
    z = positive[0] + (positive[1] - positive[0]) * rng.uniform(0.0, 1.0, (200, 50))
    bottom, top = iv.reciprocal_positive(positive)
    assert np.all(_inside(1.0 / z, bottom, top))
    c_lo = rng.uniform(-1.2, 1.0, 50)
    c_hi = np.minimum(c_lo + rng.exponential(0.3, 50), 1.2)
    c = np.clip(c_lo + (c_hi - c_lo) * rng.uniform(0.0, 1.0, (200, 50)), -1.0, 1.0)
    bottom, top = iv.acos((c_lo, c_hi))
    assert np.all(_inside(np.arccos(c), bottom, top))
    ylo, xlo = lo / 5.0, rng.uniform(-2.0, 2.0, 50)
    yhi, xhi = ylo + rng.exponential(0.5, 50), xlo + rng.exponential(0.5, 50)
    y = ylo + (yhi - ylo) * rng.uniform(0.0, 1.0, (200, 50))
    xs = xlo + (xhi - xlo) * rng.uniform(0.0, 1.0, (200, 50))
    bottom, top = iv.atan2((ylo, yhi), (xlo, xhi))
    angle = np.arctan2(y, xs)
    centre = 0.5 * (bottom + top)
    # an angle is in the interval up to whole turns
    assert np.all(np.abs(wrap_to_pi(angle - centre)) <= 0.5 * (top - bottom) + 1e-12)


def _random_arm(rng: np.random.Generator) -> PlanarRobot:
    n = int(rng.integers(4, 6))
    return PlanarRobot(rng.uniform(0.05, 0.2, n))


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.booleans(), st.booleans())
def test_planar_enclosure_holds_every_configuration_of_its_cell(
    seed: int, tolerant: bool, mean_value: bool
) -> None:
    """Closed-form configurations at random points of a cell lie in the cell's enclosure
    (natural interval form, and the mean-value form where it is narrower)."""
    rng = np.random.default_rng(seed)
    robot = _random_arm(rng)
    motion = SelfMotion(robot)
    r = robot.n_joints - 3
    pose = robot.end_effector_pose(rng.uniform(-np.pi, np.pi, robot.n_joints))
    half = np.array([0.002, 0.002, 0.01]) if tolerant else np.zeros(3)
    k = 40
    s_lo = rng.uniform(-np.pi, np.pi, (k, r))
    s_hi = s_lo + rng.exponential(0.05, (k, r))
    branch = rng.integers(0, 2, k)
    wraps = wrapping(robot)
    poses = (np.broadcast_to(pose - half, (k, 3)), np.broadcast_to(pose + half, (k, 3)))
    box = enclose(robot, branch, (s_lo, s_hi), poses, wraps, mean_value=mean_value)
    for _ in range(30):
        s = s_lo + (s_hi - s_lo) * rng.uniform(0.0, 1.0, (k, r))
        p = pose + half * rng.uniform(-1.0, 1.0, (k, 3))
        q, reachable = motion.branch(p, s, np.where(branch == 0, 1.0, -1.0))
        distance = np.abs(wrap_to_pi(q - box.centre))
        ok = distance <= box.radius + 1e-9
        assert np.all(ok[reachable])
        assert np.all(box.possible[reachable])  # a cell with a configuration is never dropped


def test_box_paths_of_points_is_the_shortest_path() -> None:
    """With zero widths the box graph is the sampled Viterbi graph: the same optimum."""
    rng = np.random.default_rng(3)
    q = rng.uniform(-np.pi, np.pi, (5, 7, 4))
    start = rng.uniform(-np.pi, np.pi, 4)
    wraps = np.ones(4, dtype=bool)
    layers = [Layer(q[i], np.zeros((7, 4))) for i in range(5)]
    expected = shortest_path(start, q, np.ones((5, 7), bool), StepCost(1, wraps)).total
    paths = box_paths(start, layers, wraps)
    assert paths.bound == pytest.approx(expected, abs=1e-12)
    assert min(np.min(t) for t in paths.through) == pytest.approx(expected, abs=1e-12)
    # widening the boxes can only lower the bound
    wide = box_paths(start, [Layer(c.centre, np.full((7, 4), 0.05)) for c in layers], wraps)
    assert wide.bound <= paths.bound


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.5), st.floats(0.0, 0.05))
def test_phase_coupled_box_distance_is_below_every_step_between_the_boxes(
    seed: int, width: float, phase_width: float
) -> None:
    """Boxes drawn round configurations a, b (φ = Σq inside each box's phase interval): the
    coupled edge weight is at most every step between configurations of the two boxes that
    keep Σq in the phase intervals, and at least the plain box distance."""
    rng = np.random.default_rng(seed)
    n, k = 4, 30
    wraps = rng.uniform(size=n) < 0.8
    q_a = rng.uniform(-np.pi, np.pi, (k, n))
    q_b = q_a + rng.normal(0.0, rng.choice([0.05, 0.5, 2.0]), (k, n))

    def box(q: np.ndarray) -> Layer:
        radius = width * rng.uniform(size=q.shape)
        centre = q + radius * rng.uniform(-1.0, 1.0, q.shape)
        half = phase_width * rng.uniform(size=k)
        phase = np.sum(q, axis=1) + half * rng.uniform(-1.0, 1.0, k)
        return Layer(centre, radius, np.stack([phase, half], axis=1))

    prev, nxt = box(q_a), box(q_b)
    for b in range(k):  # a one-box previous layer: the edge weight alone, to every next box
        one = Layer(prev.centre[b : b + 1], prev.radius[b : b + 1], prev.phase[b : b + 1])
        coupled = _edges(one, nxt, wraps)
        plain = _edges(Layer(one.centre, one.radius), Layer(nxt.centre, nxt.radius), wraps)
        step = q_b - q_a[b]
        step = np.where(wraps, wrap_to_pi(step), step)
        assert np.all(coupled >= plain - 1e-12)
        assert coupled[b] <= np.sum(np.abs(step[b])) + 1e-12


def _edges(prev: Layer, nxt: Layer, wraps: np.ndarray) -> np.ndarray:
    """The edge weights from a one-box layer to every box of ``nxt``."""
    from redres.bounds.boxes import _relax

    return _relax(np.zeros(1), prev, nxt, wraps)[0]


def _planar(text: str) -> PlanarProblem:
    scenario = parse_scenario(text)
    problem = kind_of(scenario).build_problem(scenario)
    assert isinstance(problem, PlanarProblem)
    return problem


def _grid_optimum(problem: PlanarProblem, samples: int) -> float:
    """Brute force: the exact-tracking optimum over a fine grid of joint 1 (both branches,
    clearance kept).

    Every grid path is a feasible exact-tracking trajectory, so its optimum is at least the
    true one, which is at least the tolerance problem's: a bound above it is wrong.
    """
    motion = SelfMotion(problem.robot)
    start = np.asarray(problem.initial_joints, dtype=float)
    s = start[0] + np.linspace(-np.pi, np.pi, samples, endpoint=False)[:, None]
    q, ok = motion.configurations(problem.targets[:, None, :], s[None])
    n = problem.n_joints
    q = q.reshape(problem.n_poses, -1, n)
    ok = ok.reshape(problem.n_poses, -1)
    ok &= np.all(problem.clearances(q) >= problem.min_distance, axis=-1)
    return shortest_path(start, q, ok, StepCost(1, np.ones(n, dtype=bool))).total


@settings(max_examples=3, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 4), st.sampled_from([1, 2]))
def test_planar_bound_is_below_the_brute_force_optimum(seed: int, poses: int, stride: int) -> None:
    rng = np.random.default_rng(seed)
    text = paper_text(poses).replace("step_deg = 3.0", f"step_deg = {rng.uniform(2.0, 20.0):.3f}")
    problem = _planar(text)
    brute = _grid_optimum(problem, 4000)
    for exact in (True, False):
        block = planar_branch_and_bound(problem, brute, exact, 0.001, 1.0, stride, 256)
        assert block["lower_bound_l1"] <= brute + 1e-9
        # with a far upper bound nothing caps the box graph's own bound at the brute force's
        far = planar_branch_and_bound(problem, 1e3, exact, 0.0, np.inf, stride, 256, 2e6)
        assert 0.0 < far["lower_bound_l1"] <= brute + 1e-9
    # the exact-tracking bound is not a trivial one on these tiny paths
    exact_block = planar_branch_and_bound(problem, brute, True, 0.001, 2.0, 1, 512)
    assert exact_block["lower_bound_l1"] >= 0.5 * brute


@settings(max_examples=6, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 8), st.sampled_from([1, 2]))
def test_tolerance_bound_is_below_a_known_feasible_trajectory(
    seed: int, poses: int, stride: int
) -> None:
    """A random arm and joint path; the targets are its poses moved by random offsets inside
    the tolerance box, so the path meets them all: its motion is a feasible total of the
    tolerance problem (no obstacle), and the bound must not exceed it."""
    rng = np.random.default_rng(seed)
    robot = _random_arm(rng)
    n = robot.n_joints
    q = np.cumsum(rng.normal(0.0, rng.choice([0.02, 0.2]), (poses + 1, n)), axis=0)
    tolerance = np.array([rng.uniform(0.0005, 0.005)] * 2 + [rng.uniform(0.001, 0.02)])
    offsets = tolerance * rng.uniform(-1.0, 1.0, (poses, 3))
    base = _planar(paper_text(poses))
    problem = dataclasses.replace(
        base,
        robot=robot,
        targets=robot.end_effector_pose(q[1:]) + offsets,
        initial_joints=q[0],
        tolerance=tolerance,
        obstacles=(),
        control_points=np.zeros((0, 2)),
        clearance_links=(),
        step_bounds=None,
    )
    motion = float(np.sum(np.abs(wrap_to_pi(np.diff(q, axis=0)))))
    info = lower_bound_info(problem, motion, 0.0, float("inf"), stride=stride, work=3e6)
    assert info["displacement_bound_l1"] <= motion + 1e-9
    # A far upper bound: the bound is then the box graph's own, never capped by the total.
    block = planar_branch_and_bound(problem, 1e3, False, 0.0, float("inf"), stride, 256, 3e6)
    assert 0.0 < block["lower_bound_l1"] <= motion + 1e-9


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 12))
def test_displacement_bound_is_below_any_step_between_poses(seed: int, poses: int) -> None:
    """Targets made of a random trajectory's own poses: every step costs at least its bound,
    and the whole trajectory at least the chain of windows."""
    rng = np.random.default_rng(seed)
    problem = _planar(paper_text(poses))
    q = np.cumsum(rng.normal(0.0, rng.choice([0.03, 0.3]), (poses + 1, 4)), axis=0)
    targets = problem.robot.end_effector_pose(q[1:])
    moved = dataclasses.replace(problem, targets=targets, initial_joints=q[0])
    steps = planar_steps(moved)
    motion = np.sum(np.abs(wrap_to_pi(np.diff(q, axis=0))), axis=1)
    assert np.all(steps <= motion + 1e-12)
    # the chain of windows: at most the whole motion, at least the steps' sum
    assert np.sum(steps) - 1e-12 <= displacement_bound(moved) <= np.sum(motion) + 1e-12


@pytest.mark.parametrize("name", ["ur5-seam", "panda-circle"])
def test_spatial_displacement_bound_is_below_any_step_between_poses(name: str) -> None:
    from redres.spatial.problem import SpatialProblem
    from redres.spatial.rotations import matrix_to_quaternion

    scenario = load_scenario(name)
    problem = kind_of(scenario).build_problem(scenario)
    assert isinstance(problem, SpatialProblem)
    rng = np.random.default_rng(5)
    chain = problem.spatial_chain
    for _ in range(20):
        steps_q = rng.normal(0.0, rng.choice([0.01, 0.2]), (9, chain.n_joints))
        q = np.asarray(problem.initial_joints) + np.cumsum(steps_q, axis=0)
        rot, pos = chain.tip_transform(q[1:])
        targets = np.concatenate([pos, matrix_to_quaternion(rot)], axis=1)
        moved = dataclasses.replace(problem, targets=targets, initial_joints=q[0])
        steps = spatial_steps(moved)
        motion = np.sum(np.abs(np.diff(q, axis=0)), axis=1)
        assert np.all(steps <= motion + 1e-12)
        assert np.sum(steps) - 1e-12 <= displacement_bound(moved) <= np.sum(motion) + 1e-12


@pytest.mark.parametrize("method", ["self_motion", "dynamic_programming", "pattern_search"])
def test_bound_is_below_every_methods_verified_total(method: str) -> None:
    scenario = parse_scenario(paper_text(12))
    problem = kind_of(scenario).build_problem(scenario)
    run = redres.run_scenario(scenario, method=method)
    assert run.verification.ok
    total = run.summary["total_displacement_l1"]
    info = lower_bound_info(problem, total, 0.01, 2.0, exact_total=total)
    assert 0.0 < info["lower_bound_l1"] <= total
    assert "left out" in info["relaxation"]
    if method == "dynamic_programming":
        assert run.summary["lower_bound_l1"] <= total and 0.0 <= run.summary["gap"] < 1.0
    else:
        assert run.summary["lower_bound_l1"] is None and run.summary["gap"] is None
        assert "no lower bound" in run.summary["lower_bound"]["reason"]


def test_bound_of_four_turns_is_below_the_verified_total_and_above_the_displacement() -> None:
    """paper-circle run four times (480 poses): the branch-and-bound's layers keep their
    spacing, so its bound is proven below the dynamic programme's verified total and well
    above the displacement bound (which a graph of 7 layers 69 poses apart falls below)."""
    scenario = parse_scenario(paper_text(480))
    # two rounds' work (one per problem): the test checks the bound, not its budget
    run = redres.run_scenario(scenario, "dynamic_programming", {"bound_work_per_pose": 2e5})
    assert run.verification.ok
    total, block = run.summary["total_displacement_l1"], run.summary["lower_bound"]
    tolerant = block["branch_and_bound"]
    assert tolerant["layers"] == 27 and block["exact_tracking"]["layers"] == 40
    assert run.summary["lower_bound_l1"] == tolerant["lower_bound_l1"] <= total
    assert run.summary["lower_bound_l1"] > 1.5 * block["displacement_bound_l1"]
    assert "note" not in block


def test_layers_keep_their_spacing_so_a_rounds_work_grows_with_the_poses() -> None:
    """One round of the tolerance bound on one, two and four turns of paper-circle: the
    layers (7, 14, 27) and the round's work grow in proportion to the poses, not faster."""
    rounds = {}
    for steps in (120, 240, 480):
        problem = _planar(paper_text(steps))
        rounds[steps] = planar_branch_and_bound(problem, 1e3, False, 0.0, np.inf, work=1.0)
    assert [rounds[s]["layers"] for s in (120, 240, 480)] == [7, 14, 27]
    per_pose = [rounds[s]["work"] / s for s in (120, 240, 480)]
    assert max(per_pose) <= 1.3 * min(per_pose)


def test_a_bound_below_the_displacement_bound_says_so() -> None:
    """A graph whose layers lie far apart (69 poses of a four-turn circle) ends below the
    displacement bound: the displacement bound is reported, and a note says why."""
    scenario = parse_scenario(paper_text(480))
    problem = kind_of(scenario).build_problem(scenario)
    info = lower_bound_info(problem, 59.7, 0.01, np.inf, stride=69, work=1.0)
    assert info["branch_and_bound"]["lower_bound_l1"] <= info["displacement_bound_l1"]
    assert info["lower_bound_l1"] == info["displacement_bound_l1"]
    assert info["method"].startswith("tool displacement")
    assert "not above the displacement bound" in info["note"]
    from redres.cli.run import bound_line

    summary = {"lower_bound_l1": info["lower_bound_l1"], "gap": 0.5, "lower_bound": info}
    assert info["note"] in bound_line(summary)


def test_work_budget_gives_the_same_bound_on_every_run() -> None:
    """The work budget stops at a count of box distances, not a time: the same round, the
    same bound, whatever the machine's load (a time budget would not repeat)."""
    problem = _planar(paper_text(12))
    runs = [
        planar_branch_and_bound(problem, 100.0, False, 0.0, float("inf"), 0, 256, 2e6)
        for _ in range(2)
    ]
    assert runs[0]["stopped"] == "work budget" and runs[0]["work"] >= 2e6
    keys = ("lower_bound_l1", "rounds", "cells", "work")
    assert [runs[0][k] for k in keys] == [runs[1][k] for k in keys]


def test_ctrl_c_in_the_bound_keeps_the_complete_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C while the branch-and-bound runs: the solved path is kept whole, with the
    displacement bound, and the run says it was interrupted (exit 130)."""
    import redres.bounds
    from redres.cli import main

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(redres.bounds, "planar_branch_and_bound", interrupted)
    scenario, out = tmp_path / "p.toml", tmp_path / "res"
    scenario.write_text(paper_text(12))
    argv = ["run", str(scenario), "--method", "dynamic_programming", "--out", str(out)]
    assert main(argv) == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["verified"]
    assert "during the lower bound" in summary["message"]
    assert "(12 of 12 poses)" in summary["message"]
    block = summary["lower_bound"]
    assert block["lower_bound_l1"] == block["displacement_bound_l1"] > 0.0
    assert summary["lower_bound_l1"] <= summary["total_displacement_l1"]
