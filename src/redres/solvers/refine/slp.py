r"""Whole-path refinement inside the pose tolerance: sequential linear programming.

Every pose at once, the start :math:`q_0` fixed, by moves δ in joint space: with the steps
:math:`D_i = q_i - q_{i-1}` of the current path, the model (:mod:`~.trust_region`, T the
identity) is

.. math::

    \min_{\delta} \sum_{i=1}^N \|D_i + \delta_i - \delta_{i-1}\|_p
    \quad\text{s.t.}\quad A_i \delta_i \le b_i,\;
    q_{lo} \le q_i + \delta_i \le q_{hi},\; |\delta_i| \le \Delta\;
    [,\ |D_i + \delta_i - \delta_{i-1}| \le \Delta\theta]

with :math:`A_i\delta \le b_i` each pose's linear model of its constraints (pose tolerance,
clearance; :mod:`~redres.solvers.refine.models`, an inner approximation where the true set is
round), :math:`\delta_0 = 0`. A pose that fails its true constraints after a move halves its
own :math:`\delta_i` (4 times at most, then keeps its configuration), and the move is accepted
only if the box holds and the true total decreases. So the result is never worse than the
start and never infeasible; a start that is not feasible is returned unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, cast

import numpy as np
from scipy import sparse

from redres.core.problem import Norm, step_norm
from redres.core.robot import FloatArray
from redres.solvers.refine.trust_region import (
    Stop,
    joint_step_operator,
    solve_step_lp,
    trust_region,
)

_RADIUS0 = 0.05
"""First trust radius [rad]."""
_MIN_RADIUS = 1e-9
_HALVINGS = 4
_CONVERGED = 1e-4
_WINDOW = 4
"""The refinement stops once its last ``_WINDOW`` accepted steps gained less than ``_CONVERGED``
[rad] together: the tail of a trust-region SLP creeps, each LP costing ~0.1-1 s on 90 poses."""


class PoseModel(Protocol):
    """What the refinement needs of each pose of a problem.

    A model may also have ``all_rows(path)`` (every pose's :meth:`rows`, ``(N, m, n)`` and
    ``(N, m)``, rows ``0 δ <= ∞`` padding the shorter), ``all_feasible(q, poses)`` and
    ``all_correct(poses, q, delta)`` (:meth:`feasible` and :meth:`correct` of configurations
    ``(k, n)`` at poses ``(k,)``): the same answers for many poses at once
    (:class:`~redres.solvers.refine.models.PlanarPoseModel`); else the poses are asked one by
    one.
    """

    def rows(self, index: int, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(A, b)``: :math:`A\\delta \\le b` models pose ``index`` (0-based) at q + δ."""
        ...

    def feasible(self, index: int, q: FloatArray) -> bool:
        """The pose's true constraints (tolerance, clearance, limits), strictly."""
        ...

    def correct(self, index: int, q: FloatArray, delta: FloatArray) -> FloatArray:
        """A configuration near ``q + delta`` whose task residual is the one the linear model
        predicted (second-order correction)."""
        ...


@dataclass(frozen=True)
class Refinement:
    """The refined path ``(N, n)`` and how it was found."""

    trajectory: FloatArray
    start_total: float
    total: float
    linear_programs: int
    accepted: int
    message: str

    def summary(self) -> dict[str, Any]:
        return {
            "start_total": self.start_total,
            "total": self.total,
            "gain": self.start_total - self.total,
            "linear_programs": self.linear_programs,
            "accepted_steps": self.accepted,
            "stopped": self.message,
        }


def path_total(start: FloatArray, path: FloatArray, norm: Norm) -> float:
    full = np.vstack([start, path])
    return float(np.sum(step_norm(np.diff(full, axis=0), norm)))


def refine_path(
    model: PoseModel,
    start: FloatArray,
    path: FloatArray,
    norm: Norm,
    lower: FloatArray,
    upper: FloatArray,
    box: FloatArray | None,
    iterations: int,
) -> Refinement:
    """The SLP of the module docstring from ``path`` ``(N, n)`` after ``start`` ``(n,)``."""
    path = np.array(path, dtype=float)
    n_poses, n = path.shape
    total = path_total(start, path, norm)
    if norm not in (1, "inf"):
        return Refinement(path, total, total, 0, 0, "2-norm: no linear model, not refined")
    if not np.all(_all_feasible(model, path, np.arange(n_poses))) or not _box_ok(start, path, box):
        return Refinement(path, total, total, 0, 0, "start not feasible: returned unchanged")
    motion = joint_step_operator(n_poses, n)

    def linear_model(current: FloatArray, radius: float) -> tuple[FloatArray, float] | None:
        return _solve_model(model, motion, start, current, norm, lower, upper, box, radius)

    def feasible_move(current: FloatArray, delta: FloatArray) -> tuple[FloatArray, float]:
        candidate = _feasible_move(model, current, delta)
        ok = _box_ok(start, candidate, box)
        return candidate, path_total(start, candidate, norm) if ok else np.inf

    stop = Stop(_RADIUS0, _MIN_RADIUS, iterations, window=_WINDOW, converged=_CONVERGED)
    end = trust_region(path, total, linear_model, feasible_move, stop)
    return Refinement(end.state, total, end.total, end.programs, end.accepted, end.message)


def _all_rows(model: PoseModel, path: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Every pose's rows (the model's ``all_rows`` if it has one; :class:`PoseModel`)."""
    batched = getattr(model, "all_rows", None)
    if batched is not None:
        return cast(tuple[FloatArray, FloatArray], batched(path))
    return stack_rows([model.rows(i, q) for i, q in enumerate(path)])


def _all_feasible(model: PoseModel, q: FloatArray, poses: np.ndarray) -> np.ndarray:
    """Feasibility of ``q`` ``(k, n)`` at ``poses`` (the model's ``all_feasible`` if it has
    one)."""
    batched = getattr(model, "all_feasible", None)
    if batched is not None:
        return np.asarray(batched(q, poses), dtype=bool)
    return np.array([model.feasible(int(i), c) for i, c in zip(poses, q, strict=True)], dtype=bool)


def _all_correct(model: PoseModel, poses: np.ndarray, q: FloatArray, d: FloatArray) -> FloatArray:
    """The correction of ``q`` ``(k, n)`` moved by ``d`` at ``poses`` (the model's
    ``all_correct`` if it has one)."""
    batched = getattr(model, "all_correct", None)
    if batched is not None:
        return np.asarray(batched(poses, q, d), dtype=float)
    return np.array([model.correct(int(i), c, m) for i, c, m in zip(poses, q, d, strict=True)])


def stack_rows(rows: list[tuple[FloatArray, FloatArray]]) -> tuple[FloatArray, FloatArray]:
    """Per-pose ``(A_i, b_i)`` as ``(N, m, n)`` and ``(N, m)``, m the most rows of a pose;
    a pose with fewer is padded with rows ``0 δ <= ∞``, which the LP drops as always held."""
    m = max(a.shape[0] for a, _ in rows)
    n = rows[0][0].shape[1]
    a_all = np.zeros((len(rows), m, n))
    b_all = np.full((len(rows), m), np.inf)
    for i, (a, b) in enumerate(rows):
        a_all[i, : a.shape[0]] = a
        b_all[i, : b.shape[0]] = b
    return a_all, b_all


def _box_ok(start: FloatArray, path: FloatArray, box: FloatArray | None) -> bool:
    if box is None:
        return True
    steps = np.diff(np.vstack([start, path]), axis=0)
    return bool(np.all(np.abs(steps) <= box))


def _feasible_move(model: PoseModel, path: FloatArray, delta: FloatArray) -> FloatArray:
    """``path + delta``; a pose that fails its true constraints tries the second-order
    correction, then halves its own move. Each pose on its own, but round by round: every
    pending pose's try at once."""
    out = path.copy()
    d = np.array(delta, dtype=float)
    pending = np.flatnonzero(np.any(d, axis=1))
    for _ in range(_HALVINGS + 1):
        if not pending.size:
            break
        moved = path[pending] + d[pending]
        ok = _all_feasible(model, moved, pending)
        out[pending[ok]] = moved[ok]
        rest = pending[~ok]
        if rest.size:
            corrected = _all_correct(model, rest, path[rest], d[rest])
            fixed = _all_feasible(model, corrected, rest)
            out[rest[fixed]] = corrected[fixed]
            rest = rest[~fixed]
        d[rest] = d[rest] / 2.0
        pending = rest[np.any(d[rest], axis=1)]
    return out


def _solve_model(
    model: PoseModel,
    motion: Any,
    start: FloatArray,
    path: FloatArray,
    norm: Norm,
    lower: FloatArray,
    upper: FloatArray,
    box: FloatArray | None,
    radius: float,
) -> tuple[FloatArray, float] | None:
    """The LP of the module docstring: the move ``(N, n)`` and the model's total."""
    n_poses, n = path.shape
    steps = np.diff(np.vstack([start, path]), axis=0).reshape(-1)  # D, (N*n,)
    a, b = _all_rows(model, path)
    # A row with b > ||a||_1 * radius holds for every move in the trust box: drop it.
    keep = b <= np.sum(np.abs(a), axis=2) * radius
    flat = path.reshape(-1)
    lo = np.maximum(-radius, np.tile(lower, n_poses) - flat)
    hi = np.minimum(radius, np.tile(upper, n_poses) - flat)
    lo, hi = np.minimum(lo, 0.0), np.maximum(hi, 0.0)
    rows = [(_pose_rows(a, keep), b[keep])]
    # Interior point (with HiGHS's crossover to a vertex), presolve off: on ur5-seam's first LP
    # (12,661 rows, 1,080 columns) 0.87 s against 1.7-2.7 s for the simplex variants.
    found = solve_step_lp(motion, steps, (n_poses, n), norm, box, rows, lo, hi, interior_point=True)
    if found is None:
        return None
    return found[0].reshape(n_poses, n), found[1]


def _pose_rows(a: FloatArray, keep: np.ndarray) -> Any:
    """The kept rows of every pose's ``a`` ``(N, m, n)`` as one sparse block ``(kept, N n)``,
    pose by pose (pose i on columns i*n..), every entry of each kept row stored."""
    n_poses, _, n = a.shape
    pose, row = np.nonzero(keep)  # row-major: pose by pose, rows in order
    cols = pose[:, None] * n + np.arange(n)
    lines = np.repeat(np.arange(pose.size), n)
    return sparse.csr_matrix(
        (a[pose, row].reshape(-1), (lines, cols.reshape(-1))), shape=(pose.size, n_poses * n)
    )
