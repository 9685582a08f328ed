"""The trust-region SLP loop and its linear programme on problems with known optima."""

from __future__ import annotations

import numpy as np
import pytest

from redres.core.robot import FloatArray
from redres.solvers.refine.slp import path_total, refine_path
from redres.solvers.refine.trust_region import (
    Stop,
    joint_step_operator,
    solve_step_lp,
    tangent_step_operator,
    trust_region,
)


class _Bands:
    """Pose i is met anywhere in ``centre[i] ± width`` (per joint): a box tolerance."""

    def __init__(self, centre: FloatArray, width: float) -> None:
        self.centre, self.width = centre, width

    def rows(self, index: int, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        n = q.size
        a = np.vstack([np.eye(n), -np.eye(n)])
        hi = self.centre[index] + self.width - q
        lo = q - (self.centre[index] - self.width)
        return a, np.concatenate([hi, lo])

    def feasible(self, index: int, q: FloatArray) -> bool:
        return bool(np.all(np.abs(q - self.centre[index]) <= self.width))

    def correct(self, index: int, q: FloatArray, delta: FloatArray) -> FloatArray:
        return q + delta


@pytest.mark.parametrize("norm", [1, "inf"])
def test_refinement_reaches_the_band_edge_nearest_the_start(norm: object) -> None:
    # Every pose's band is [0.75, 1.25] per joint from a start at 0: the least motion moves once
    # to 0.75 and stays, a total of 0.75 per joint (1-norm) or 0.75 (inf-norm).
    n_poses, n = 5, 2
    centre = np.ones((n_poses, n))
    model = _Bands(centre, 0.25)
    start = np.zeros(n)
    lower, upper = np.full(n, -10.0), np.full(n, 10.0)
    found = refine_path(model, start, centre, norm, lower, upper, None, 60)  # type: ignore[arg-type]
    expected = 0.75 * n if norm == 1 else 0.75
    assert found.start_total == pytest.approx(path_total(start, centre, norm))  # type: ignore[arg-type]
    assert found.total == pytest.approx(expected, abs=1e-8)
    assert all(model.feasible(i, found.trajectory[i]) for i in range(n_poses))
    assert found.total == pytest.approx(path_total(start, found.trajectory, norm))  # type: ignore[arg-type]


def test_the_iteration_cap_stops_the_loop_and_keeps_the_best_state() -> None:
    centre = np.ones((3, 1))
    found = refine_path(
        _Bands(centre, 0.25), np.zeros(1), centre, 1, -np.ones(1) * 9, np.ones(1) * 9, None, 1
    )
    assert found.linear_programs == 1
    assert found.message == "1 linear programmes"
    assert found.total <= found.start_total


def test_a_move_that_does_not_lower_the_true_total_is_rejected() -> None:
    # The model predicts a decrease of 1 for any move; the true total never falls: nothing is
    # accepted, the radius collapses by quarters and the loop stops on it.
    def model(state: float, radius: float) -> tuple[float, float]:
        return radius, state - 1.0

    def move(state: float, delta: float) -> tuple[float, float]:
        return state - delta, state + 1.0

    end = trust_region(2.0, 2.0, model, move, Stop(radius=1.0, min_radius=1e-3, programs=100))
    assert end.state == 2.0 and end.total == 2.0 and end.accepted == 0
    assert end.message == "trust radius below 0.001 rad"
    assert end.programs == 5  # 1, 1/4, 1/16, 1/64, 1/256, then 1/1024 < 1e-3


def test_the_window_rule_stops_after_small_gains() -> None:
    # Each accepted move gains 1e-6 (the model predicts exactly that): with a window of 3 and
    # converged 1e-4 the loop stops after three accepted moves.
    def model(state: float, radius: float) -> tuple[float, float]:
        return 1e-6, state - 1e-6

    def move(state: float, delta: float) -> tuple[float, float]:
        return state - delta, state - delta

    stop = Stop(radius=1.0, min_radius=1e-9, programs=50, window=3, converged=1e-4)
    end = trust_region(1.0, 1.0, model, move, stop)
    assert end.accepted == 3 and end.programs == 3
    assert end.message.startswith("converged")


def test_tangent_operator_with_identity_tangents_is_the_joint_operator() -> None:
    n_poses, n = 4, 3
    tangent = np.broadcast_to(np.eye(n), (n_poses, n, n)).copy()
    joint = joint_step_operator(n_poses, n).toarray()
    assert np.array_equal(tangent_step_operator(tangent).toarray(), joint)
    rng = np.random.default_rng(0)
    delta = rng.normal(size=(n_poses, n))
    expected = np.diff(np.vstack([np.zeros(n), delta]), axis=0).reshape(-1)
    assert np.allclose(joint @ delta.reshape(-1), expected)


@pytest.mark.parametrize(("box", "feasible"), [(0.8, True), (0.5, False)])
def test_step_lp_keeps_every_step_within_the_box(box: float, feasible: bool) -> None:
    # One joint from 0 through q = 1, 2 (steps D = [1, 1]), moves within ±0.6: the least total
    # is 1.4 (pose 2 back by 0.6, pose 1 anywhere in [0.4, 1.4] - 1). A box of 0.8 on every
    # step leaves d1 in [-0.4, -0.2]; a box of 0.5 leaves none: no solution.
    motion = joint_step_operator(2, 1)
    steps = np.array([1.0, 1.0])
    bounds = np.full(2, 0.6)
    found = solve_step_lp(motion, steps, (2, 1), 1, np.array([box]), [], -bounds, bounds)
    assert (found is not None) == feasible
    if found is not None:
        delta, model_total = found
        assert model_total == pytest.approx(1.4)
        assert delta[1] == pytest.approx(-0.6)
        assert np.all(np.abs(steps + motion @ delta) <= box + 1e-9)
