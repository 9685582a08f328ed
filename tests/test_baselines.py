"""Baselines: GPM's null space, the clearances' gradients, SLSQP against pattern search on a
problem with a closed-form answer, the GA's reproducibility, and every baseline on the paper."""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import redres
from redres.core.problem import Problem
from redres.errors import MissingExtraError, OptionError
from redres.methods.registry import get_method, make_options, resolve
from redres.planar.problem import PlanarProblem
from redres.planar.robot import PlanarRobot
from redres.solvers.baselines.extended_jacobian import ExtendedJacobianStepSolver, null_basis
from redres.solvers.baselines.gradient_projection import GradientProjectionStepSolver
from redres.solvers.baselines.gradients import (
    clearance_jacobian,
    null_space_projector,
    task_error,
)
from redres.solvers.baselines.potential import repulsive_potential
from redres.solvers.baselines.slsqp import SlsqpStepSolver
from redres.solvers.pattern_search import PatternSearchStepSolver

# --- GPM: the null-space term does not move the end-effector to first order -----------------


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(4, 8),
)
def test_null_space_projector_annihilates_the_task(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    robot = PlanarRobot(rng.uniform(0.05, 0.4, size=n), base=rng.normal(size=2))
    q = rng.uniform(-np.pi, np.pi, size=n)
    jac = robot.jacobian(q)
    proj = null_space_projector(jac)
    np.testing.assert_allclose(jac @ proj, 0.0, atol=1e-12)
    np.testing.assert_allclose(proj @ proj, proj, atol=1e-12)  # a projector ...
    np.testing.assert_allclose(proj, proj.T, atol=1e-12)  # ... and an orthogonal one
    assert np.isclose(np.trace(proj), n - 3)  # onto the (n - 3)-dimensional self-motion


def test_gpm_null_space_step_leaves_the_end_effector_still_to_first_order(
    paper_problem: Problem, rng: np.random.Generator
) -> None:
    solver = GradientProjectionStepSolver()
    robot = paper_problem.robot
    moved = 0
    for q in rng.uniform(-np.pi, np.pi, size=(30, 4)):
        step = paper_problem.step(1, q)
        direction = solver.null_space_step(step, q, gain=1.0)
        if np.linalg.norm(direction) < 1e-9:
            continue  # no control point within the influence distance here
        moved += 1
        unit = direction / np.linalg.norm(direction)
        np.testing.assert_allclose(robot.jacobian(q) @ unit, 0.0, atol=1e-12)
        # Second order only: halving the step divides the pose change by about four.
        big = np.linalg.norm(robot.end_effector_pose(q + 1e-3 * unit) - robot.end_effector_pose(q))
        small = np.linalg.norm(
            robot.end_effector_pose(q + 5e-4 * unit) - robot.end_effector_pose(q)
        )
        assert big < 1e-5 and 3.5 < big / small < 4.5
    assert moved > 0


# --- gradients the baselines rely on --------------------------------------------------------


def test_clearance_jacobian_matches_finite_differences(
    paper_problem: Problem, rng: np.random.Generator
) -> None:
    problem = dataclasses.replace(paper_problem, clearance_links=(2, 3, 4))
    h = 1e-7
    for q in rng.uniform(-np.pi, np.pi, size=(20, 4)):
        values, jac = clearance_jacobian(problem, q)
        np.testing.assert_array_equal(values, problem.clearances(q))
        numeric = np.column_stack(
            [
                (problem.clearances(q + h * e) - problem.clearances(q - h * e)) / (2 * h)
                for e in np.eye(4)
            ]
        )
        np.testing.assert_allclose(jac, numeric, atol=1e-6)


def test_repulsive_potential_gradient_matches_finite_differences(
    paper_problem: Problem, rng: np.random.Generator
) -> None:
    influence = 0.2  # wide, so that most random configurations feel the field

    def potential(q: np.ndarray) -> float:
        values, jac = clearance_jacobian(paper_problem, q)
        return repulsive_potential(values, jac, influence)[0]

    checked = 0
    for q in rng.uniform(-np.pi, np.pi, size=(20, 4)):
        values, jac = clearance_jacobian(paper_problem, q)
        if np.any(values <= 1e-3 * influence):
            continue  # the clamp makes the field flat there
        value, grad = repulsive_potential(values, jac, influence)
        numeric = [(potential(q + 1e-7 * e) - potential(q - 1e-7 * e)) / 2e-7 for e in np.eye(4)]
        np.testing.assert_allclose(grad, numeric, rtol=1e-5, atol=1e-6)
        checked += value > 0
    assert checked > 5


def test_task_error_wraps_the_orientation(paper_problem: Problem) -> None:
    q = paper_problem.initial_joints
    target = paper_problem.robot.end_effector_pose(q) + np.array([0.0, 0.0, 4 * np.pi + 0.01])
    np.testing.assert_allclose(task_error(paper_problem, q, target), [0.0, 0.0, 0.01], atol=1e-12)


def test_ejm_null_basis_is_orthonormal_and_aligned(rng: np.random.Generator) -> None:
    robot = PlanarRobot(np.array([0.3, 0.25, 0.2, 0.15, 0.1, 0.05]))
    q = rng.uniform(-np.pi, np.pi, size=6)
    jac = robot.jacobian(q)
    basis = null_basis(jac)
    assert basis.shape == (6, 3)
    np.testing.assert_allclose(basis.T @ basis, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(jac @ basis, 0.0, atol=1e-12)
    nearby = null_basis(robot.jacobian(q + 1e-6), basis)
    assert np.max(np.abs(nearby - basis)) < 1e-4  # no sign flip or rotation of the basis


def test_ejm_falls_back_to_damped_least_squares_when_singular() -> None:
    solver = ExtendedJacobianStepSolver()
    singular = np.array([[1.0, 0.0], [1.0, 0.0]])
    delta, damped = solver.newton_step(singular, np.array([1.0, 1.0]))
    assert damped and np.all(np.isfinite(delta))
    delta, damped = solver.newton_step(np.eye(2), np.array([1.0, 2.0]))
    assert not damped and np.allclose(delta, [1.0, 2.0])


# --- SLSQP against pattern search on a problem whose answer is known --------------------------


@dataclasses.dataclass(frozen=True)
class LinearRobot:
    """A test double of the Robot interface with an affine task map f(q) = A q + b."""

    a: np.ndarray
    b: np.ndarray

    @property
    def n_joints(self) -> int:
        return int(self.a.shape[1])

    @property
    def task_dimension(self) -> int:
        return 3

    @property
    def joint_limits(self) -> None:
        return None

    def end_effector_pose(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(q) @ self.a.T + self.b

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.a, np.shape(q)[:-1] + self.a.shape).copy()


def linear_problem(a: np.ndarray, norm: redres.scenario.model.Norm) -> PlanarProblem:
    return PlanarProblem(
        robot=LinearRobot(a, np.array([0.1, -0.2, 0.05])),  # type: ignore[arg-type]
        targets=np.array([[0.3, 0.1, 0.2]]),
        initial_joints=np.zeros(4),
        tolerance=np.array([0.01, 0.01, 0.02]),
        min_distance=0.0,
        control_points=np.zeros((0, 2)),
        clearance_links=(),
        obstacles=(),
        norm=norm,
        step_bounds=np.full(4, 1.0),
    )


def closed_form_step(problem: Problem) -> np.ndarray:
    r"""The answer for orthonormal rows of A: clip :math:`A q_{prev}` into the tolerance box.

    With :math:`A A^\top = I` the task box is a box in :math:`y = A q`, and
    :math:`\|q - q_{prev}\|_2^2 = \|A(q - q_{prev})\|^2 + \|N(q - q_{prev})\|^2`, so the nearest
    point keeps the null-space part and clips y; for A = [I 0] the 1-norm answer is the same.
    """
    robot = problem.robot
    assert isinstance(robot, LinearRobot)
    q_prev = problem.initial_joints
    goal = problem.targets[0] - robot.b
    y = robot.a @ q_prev
    clipped = np.clip(y, goal - problem.tolerance, goal + problem.tolerance)
    return q_prev + robot.a.T @ (clipped - y)


@pytest.mark.parametrize("norm", [1, 2, "inf"])
def test_slsqp_and_pattern_search_agree_on_the_closed_form_step(
    norm: redres.scenario.model.Norm,
) -> None:
    problem = linear_problem(np.eye(4)[:3], norm)  # the task fixes joints 1-3, joint 4 is free
    step = problem.step(1, problem.initial_joints)
    expected = closed_form_step(problem)
    best = float(step.objective(expected))
    slsqp = SlsqpStepSolver().solve_step(step)
    pattern = PatternSearchStepSolver().solve_step(step)
    assert step.is_feasible(slsqp.q) and step.is_feasible(pattern.q)
    slsqp_cost, pattern_cost = float(step.objective(slsqp.q)), float(step.objective(pattern.q))
    # SLSQP: the optimum up to its constraint margin (1e-6 per constraint).
    assert best - 1e-9 <= slsqp_cost <= best + 1e-5
    if norm != "inf":  # the ∞-norm minimiser is not unique
        np.testing.assert_allclose(slsqp.q, expected, atol=1e-5)
    # Pattern search stops within a few percent of the optimum (its augmented-Lagrangian
    # subproblems keep the iterate off the constraint boundary: 2.1 % above it for p = 2).
    assert best - 1e-9 <= pattern_cost <= 1.03 * best
    assert slsqp_cost <= pattern_cost + 1e-6


def test_slsqp_finds_the_closed_form_step_of_a_rotated_task() -> None:
    rotation = np.linalg.qr(np.random.default_rng(3).normal(size=(4, 4)))[0]
    problem = linear_problem(rotation[:3], 2)
    step = problem.step(1, problem.initial_joints)
    outcome = SlsqpStepSolver().solve_step(step)
    assert step.is_feasible(outcome.q)
    np.testing.assert_allclose(outcome.q, closed_form_step(problem), atol=1e-5)


# --- the GA: reproducible from its seed; a clear error without pymoo ------------------------


def _short(problem: Problem, poses: int = 2) -> Problem:
    return dataclasses.replace(problem, targets=problem.targets[:poses])


def test_genetic_is_reproducible_with_a_seed(paper_problem: Problem) -> None:
    pytest.importorskip("pymoo", reason="the genetic method needs the 'ga' extra (pymoo)")
    problem = _short(paper_problem)
    options = {"population_size": 30, "generations": 15}
    first = resolve(problem, "genetic", options, seed=7, keep_going=True)
    again = resolve(problem, "genetic", options, seed=7, keep_going=True)
    other = resolve(problem, "genetic", options, seed=8, keep_going=True)
    np.testing.assert_array_equal(first.trajectory, again.trajectory)
    assert first.function_evaluations == again.function_evaluations > 0
    assert not np.array_equal(first.trajectory, other.trajectory)


def test_genetic_without_pymoo_names_the_extra(
    paper_problem: Problem, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in [m for m in sys.modules if m == "pymoo" or m.startswith("pymoo.")] + ["pymoo"]:
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(MissingExtraError, match=r"redres\[ga\]"):
        resolve(_short(paper_problem), "genetic")


# --- options ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "method,bad",
    [
        ("gradient_projection", {"influence_distance": 0.0}),
        ("gradient_projection", {"safeguard_factor": 0.5}),
        ("extended_jacobian", {"max_step": 0.0}),
        ("slsqp", {"max_iterations": 0}),
        ("genetic", {"population_size": 1}),
    ],
)
def test_bad_options_are_errors(method: str, bad: dict[str, float]) -> None:
    with pytest.raises(OptionError):
        make_options(method, bad)


# --- every fast baseline on the paper's case study ----------------------------------------


@pytest.mark.parametrize("method", ["gradient_projection", "extended_jacobian", "slsqp"])
def test_baseline_solves_paper_circle_with_defaults(
    method: str, paper_scenario: redres.Scenario, paper_problem: Problem
) -> None:
    result = resolve(paper_problem, method)
    assert result.success, result.message
    check = redres.verify_trajectory(
        paper_scenario, result.trajectory, check_box=get_method(method).default_imposes_step_box
    )
    assert check.ok, check.failures
    assert check.min_clearance_m >= paper_scenario.clearance.min_distance
    # Every baseline moves at least as much as the 1-norm lower bound of the notes (~12.97).
    assert result.total_displacement_l1 > 12.9


def test_slsqp_says_each_reason_once() -> None:
    """A restart that fails like the first run does not repeat scipy's reason."""
    from redres.solvers.baselines.slsqp import failure_message

    assert failure_message(["A"]) == "SLSQP: A"
    assert failure_message(["A", "A"]) == "SLSQP: A, also after a restart"
    assert failure_message(["A", "B"]) == "SLSQP: A; after a restart: B"
    assert failure_message(["A", "A", "A"]) == "SLSQP: A, also after 2 restarts"
    assert failure_message(["A", "B", "A", "B"]) == "SLSQP: A; after restarts: B"
    # A target 0.29 m away with a per-step box of 0.01 rad: every run fails the same way (a
    # planar arm: the Gauss-Newton point and the tracked start, no analytic branches).
    problem = dataclasses.replace(linear_problem(np.eye(4)[:3], 1), step_bounds=np.full(4, 0.01))
    outcome = SlsqpStepSolver().solve_step(problem.step(1, problem.initial_joints))
    assert outcome.message.startswith("SLSQP: ")
    assert outcome.message.endswith(", also after 2 restarts"), outcome.message
    reason = outcome.message.removeprefix("SLSQP: ").removesuffix(", also after 2 restarts")
    assert reason and ";" not in reason
    result = resolve(problem, "slsqp")
    assert result.message.endswith(f"deg (SLSQP: {reason}, also after 2 restarts)")
