"""The refinement's pose models over a whole path at once: the same numbers as pose by pose."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import redres
from redres.core.problem import Problem
from redres.solvers.refine.models import PlanarPoseModel
from redres.solvers.refine.slp import _pose_rows


@pytest.mark.parametrize("links", [(), (2, 3, 4)])
def test_all_rows_are_every_pose_s_rows_bit_for_bit(
    paper_problem: Problem, rng: np.random.Generator, links: tuple[int, ...]
) -> None:
    problem = dataclasses.replace(paper_problem, clearance_links=links)
    model = PlanarPoseModel(problem)
    path = np.asarray(problem.initial_joints) + rng.normal(0.0, 0.5, (problem.n_poses, 4))
    a, b = model.all_rows(path)
    for i, q in enumerate(path):
        a_i, b_i = model.rows(i, q)
        np.testing.assert_array_equal(a[i], a_i)
        np.testing.assert_array_equal(b[i], b_i)


def test_clearance_jacobians_are_every_configuration_s(
    paper_problem: Problem, rng: np.random.Generator
) -> None:
    q = rng.uniform(-np.pi, np.pi, size=(30, 4))
    values, grads = paper_problem.clearance_jacobians(q)  # type: ignore[attr-defined]
    for k in range(q.shape[0]):
        one, jac = paper_problem.clearance_jacobian(q[k])
        np.testing.assert_array_equal(values[k], one)
        np.testing.assert_array_equal(grads[k], jac)


def test_all_feasible_agrees_with_feasible_near_the_boundary(paper_problem: Problem) -> None:
    model = PlanarPoseModel(paper_problem)
    solved = redres.resolve(paper_problem, "self_motion").trajectory[1:]
    # Small moves off the sequential optimum, whose clearances sit on d0: some poses stay
    # feasible and some do not, so both answers are exercised.
    moves = np.random.default_rng(7).normal(0.0, 1e-4, solved.shape)
    path = solved + moves
    batch = model.all_feasible(path, np.arange(path.shape[0]))
    one_by_one = [model.feasible(i, q) for i, q in enumerate(path)]
    assert batch.tolist() == one_by_one
    assert 0 < batch.sum() < batch.size


def test_pose_rows_keep_the_pose_order_and_their_columns() -> None:
    a = np.arange(2 * 3 * 2, dtype=float).reshape(2, 3, 2) + 1.0
    keep = np.array([[True, False, True], [False, True, False]])
    block = _pose_rows(a, keep).toarray()
    expected = np.array(
        [
            [1.0, 2.0, 0.0, 0.0],
            [5.0, 6.0, 0.0, 0.0],
            [0.0, 0.0, 9.0, 10.0],
        ]
    )
    np.testing.assert_array_equal(block, expected)


def test_all_correct_is_every_pose_s_correction_bit_for_bit(
    paper_problem: Problem, rng: np.random.Generator
) -> None:
    model = PlanarPoseModel(paper_problem)
    poses = np.array([0, 3, 7, 50, 119])
    q = np.asarray(paper_problem.initial_joints) + rng.normal(0.0, 0.5, (poses.size, 4))
    delta = rng.normal(0.0, 1e-2, q.shape)
    batch = model.all_correct(poses, q, delta)
    for k, i in enumerate(poses):
        np.testing.assert_array_equal(batch[k], model.correct(int(i), q[k], delta[k]))
