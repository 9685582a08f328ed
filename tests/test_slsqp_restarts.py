"""slsqp's restarts: a pose its first runs miss is met from the previous configuration carried
onto the pose, or from the analytic IK branches nearest it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from redres.scenario.file import parse_scenario
from redres.solvers.baselines.slsqp import (
    SlsqpOptions,
    SlsqpStepSolver,
    branch_starts,
    tracked_start,
)
from redres.spatial.problem import SpatialProblem, build_spatial_problem

UR10 = Path(__file__).parent / "data" / "ur10_robot.urdf"
TEXT = f"""
name = "ur10-far-start"
[robot]
kind = "urdf"
file = "{UR10}"
base_link = "base_link"
tip_link = "tool0"
initial_joints = [0.0, -1.2, 1.4, -1.8, -1.57, 0.0]
[path]
kind = "line"
start = [0.7, -0.1, 0.3, 0.0, 1.0, 0.0, 0.0]
end = [0.7, 0.1, 0.3, 0.0, 1.0, 0.0, 0.0]
steps = 1
[tolerance]
position = 0.001
orientation_deg = 0.5
free_axis = true
"""
# Starts far from pose 1 (seeded draws of a 20-case search), no step box: from the first one
# SLSQP and its Gauss-Newton restart end off the pose and the IK branches meet it; from the
# second the Gauss-Newton steps carried to convergence already do.
BRANCH_CASE = [0.8606, -1.4465, -2.8841, -3.0377, 1.9683, 2.5934]
TRACKED_CASE = [-0.5997, -1.8943, -2.5714, 0.5047, -1.2648, 1.0807]


@pytest.fixture(scope="module")
def problem() -> SpatialProblem:
    return build_spatial_problem(parse_scenario(TEXT, "ur10-far-start.toml"))


def _met(problem: SpatialProblem, q: np.ndarray) -> bool:
    """Pose 1 within tolerance, by the problem's own pose errors (not SLSQP's constraints)."""
    position, angle = problem.pose_errors(q, problem.targets[0])
    return bool(position <= problem.position_tolerance and angle <= problem.orientation_tolerance)


@pytest.mark.parametrize("start", [BRANCH_CASE, TRACKED_CASE])
def test_a_pose_the_first_runs_miss_is_met_after_the_restarts(
    problem: SpatialProblem, start: list[float]
) -> None:
    pytest.importorskip("eaik")
    step = problem.step(1, np.array(start), use_box=False)
    without = SlsqpStepSolver(SlsqpOptions(restart=False)).solve_step(step)
    assert without.message and not step.is_feasible(without.q)
    assert not _met(problem, without.q)
    found = SlsqpStepSolver().solve_step(step)
    assert found.message == ""
    assert step.is_feasible(found.q) and _met(problem, found.q)


def test_which_restart_meets_each_case(problem: SpatialProblem) -> None:
    pytest.importorskip("eaik")
    branch = problem.step(1, np.array(BRANCH_CASE), use_box=False)
    tracked = problem.step(1, np.array(TRACKED_CASE), use_box=False)
    assert _met(problem, tracked_start(tracked))
    assert not _met(problem, tracked_start(branch))
    nearest = branch_starts(branch, 3)
    assert len(nearest) == 3
    costs = [float(branch.objective(q)) for q in nearest]
    assert costs == sorted(costs)
    assert all(branch.is_feasible(q) and _met(problem, q) for q in nearest)


def test_no_branch_starts_for_a_planar_arm() -> None:
    from redres.scenario.file import load_scenario

    scenario = load_scenario("paper-circle")
    from redres.core.kinds import kind_of

    planar = kind_of(scenario).build_problem(scenario)
    step = planar.step(1, np.asarray(planar.initial_joints, float))
    assert branch_starts(step, 3) == []
