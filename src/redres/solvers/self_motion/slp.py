r"""Whole-path refinement by sequential linear programming (1- and ∞-norm step costs).

With each pose's elbow branch fixed, the path is a function of the redundant parameters
:math:`s_i \in \mathbb{R}^r`, and :math:`q_i(s_i)` is exact (closed form). Around the current
path, :math:`q_i(s_i + \delta_i) \approx q_i + T_i \delta_i` with the self-motion tangent
:math:`T_i = \partial q_i / \partial s_i` and clearances
:math:`d_{ik}(s_i + \delta_i) \approx d_{ik} + G_{ik} \delta_i` (both by central differences
along the self-motion, so every clearance the problem defines is covered). The model

.. math::

    \min_{\delta} \sum_i \|D_i + T_i \delta_i - T_{i-1} \delta_{i-1}\|_p
    \quad\text{s.t.}\quad d_{ik} + G_{ik}\delta_i \ge d_0,\;
    q_{lo} \le q_i + T_i\delta_i \le q_{hi},\; |\delta_i| \le \Delta

(:math:`D_i` the current wrapped steps, :math:`\delta_0 = 0`, the per-step box when imposed)
is the linear programme of :mod:`~redres.solvers.refine.trust_region` with M built from the
tangents. A pose whose new configuration violates a constraint bisects its own step until it
is feasible, so every accepted path is feasible. Vertices of the LP put joints
exactly at rest, which is where the 1-norm optimum lies and which a grid can only approximate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import sparse

from redres.core.robot import FloatArray
from redres.solvers.global_path.graph import StepCost
from redres.solvers.refine.trust_region import (
    Stop,
    solve_step_lp,
    tangent_step_operator,
    trust_region,
)

_FD_STEP = 1e-6
"""Central-difference step along the self-motion [rad]: truncation ~1e-12, rounding ~1e-10."""


@dataclass(frozen=True)
class PathModel:
    """What the refinement needs of a path with fixed branches.

    Attributes:
        evaluate: ``evaluate(s)`` for ``s`` ``(N, P, r)``: configurations ``(N, P, n)``,
            clearances ``(N, P, c)`` [m], feasibility ``(N, P)`` and reachability ``(N, P)``
            (the configuration exists, whatever the constraints).
        start: ``(n,)`` configuration before pose 1.
        cost: the step cost (norm 1 or ``"inf"``, wrapping joints, optional box).
        min_distance: d0 [m].
        lower, upper: ``(n,)`` joint bounds [rad].
    """

    evaluate: Callable[[FloatArray], tuple[FloatArray, FloatArray, np.ndarray, np.ndarray]]
    start: FloatArray
    cost: StepCost
    min_distance: float
    lower: FloatArray
    upper: FloatArray

    def total(self, q: FloatArray) -> float:
        previous = np.concatenate([self.start[None, :], q[:-1]], axis=0)
        return float(np.sum(self.cost(q, previous)))


_Path = tuple[FloatArray, FloatArray]
"""The loop's state: parameters ``(N, r)`` and configurations ``(N, n)``."""


@dataclass(frozen=True)
class Refined:
    """Refined parameters ``(N, r)``, configurations ``(N, n)``, total, iterations, evaluations."""

    s: FloatArray
    q: FloatArray
    total: float
    iterations: int
    evaluations: int


def refine_path(
    model: PathModel,
    s: FloatArray,
    q_start: FloatArray,
    radius: float,
    tolerance: float,
    max_iterations: int = 200,
) -> Refined:
    """Trust-region SLP from a feasible path (module docstring).

    Args:
        model: the path model.
        s: ``(N, r)`` starting parameters.
        q_start: ``(N, n)`` the feasible configurations they stand for. A pose whose
            configuration recomputed from ``s`` is not feasible (a rounding flip at a constraint
            boundary) keeps ``q_start`` and is not moved.
        radius: initial trust radius Δ [rad] (about the grid spacing).
        tolerance: stop once Δ falls below it [rad].
        max_iterations: most LPs solved.
    """
    n_poses, r = s.shape
    q, _, feasible, _ = model.evaluate(s[:, None, :])
    frozen = ~feasible[:, 0]
    q = np.where(frozen[:, None], q_start, q[:, 0])
    evaluations = n_poses

    def linear_model(state: _Path, trust: float) -> tuple[FloatArray, float] | None:
        nonlocal evaluations
        tangent, clear, grad, usable = _linearise(model, state[0])
        evaluations += n_poses * (2 * r + 1)
        found = _solve_model(model, state[1], tangent, clear, grad, usable & ~frozen, trust)
        return None if found is None else (found[0].reshape(n_poses, r), found[1])

    def feasible_move(state: _Path, delta: FloatArray) -> tuple[_Path, float]:
        nonlocal evaluations
        trial_s, trial_q, count = _feasible_step(model, state[0], delta)
        trial_q = np.where(frozen[:, None], state[1], trial_q)
        evaluations += count
        return (trial_s, trial_q), model.total(trial_q)

    stop = Stop(radius, tolerance, max_iterations)
    end = trust_region((s, q), model.total(q), linear_model, feasible_move, stop)
    return Refined(end.state[0], end.state[1], end.total, end.programs, evaluations)


def _linearise(
    model: PathModel, s: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, np.ndarray]:
    """Tangents ``(N, n, r)``, clearances ``(N, c)``, their gradients ``(N, c, r)``, and which
    poses have every difference point reachable (the others, at the wrist's full reach, are
    frozen this iteration)."""
    r = s.shape[1]
    steps = _FD_STEP * np.concatenate([np.zeros((1, r)), np.eye(r), -np.eye(r)], axis=0)
    q, clearance, _, reachable = model.evaluate(s[:, None, :] + steps[None, :, :])
    plus, minus = q[:, 1 : r + 1], q[:, r + 1 :]
    diff = model.cost.difference(plus, minus)  # (N, r, n): wrapped, continuous
    tangent = np.swapaxes(diff, 1, 2) / (2.0 * _FD_STEP)
    grad = np.swapaxes(clearance[:, 1 : r + 1] - clearance[:, r + 1 :], 1, 2) / (2.0 * _FD_STEP)
    return tangent, clearance[:, 0], grad, np.all(reachable, axis=1)


def _solve_model(
    model: PathModel,
    q: FloatArray,
    tangent: FloatArray,
    clear: FloatArray,
    grad: FloatArray,
    usable: np.ndarray,
    radius: float,
) -> tuple[FloatArray, float] | None:
    """Solve the LP model: the step ``(N r,)`` and the model's total."""
    n_poses, n, r = tangent.shape
    previous = np.concatenate([model.start[None, :], q[:-1]], axis=0)
    steps = model.cost.difference(q, previous)  # (N, n)
    n_delta = n_poses * r
    rows: list[tuple[Any, FloatArray]] = []
    if clear.shape[1]:
        c = clear.shape[1]
        g_rows = np.repeat(np.arange(n_poses * c), r)
        g_cols = (np.arange(n_poses)[:, None, None] * r + np.arange(r)).repeat(c, axis=1).ravel()
        gmat = sparse.csr_matrix((-grad.ravel(), (g_rows, g_cols)), shape=(n_poses * c, n_delta))
        rows.append((gmat, (clear - model.min_distance).ravel()))
    finite = np.isfinite(model.lower) | np.isfinite(model.upper)
    if np.any(finite):
        tmat = sparse.block_diag(list(tangent), format="csr")  # (N n, N r)
        upper = np.where(np.isfinite(model.upper), model.upper, 1e9)
        lower = np.where(np.isfinite(model.lower), model.lower, -1e9)
        rows += [(tmat, (upper - q).ravel()), (-tmat, (q - lower).ravel())]
    half = np.where(np.repeat(usable, r), radius, 0.0)
    motion = tangent_step_operator(tangent)
    cost = model.cost
    return solve_step_lp(
        motion, steps.ravel(), (n_poses, n), cost.norm, cost.box, rows, -half, half
    )


def _feasible_step(
    model: PathModel, s: FloatArray, delta: FloatArray, bisections: int = 24
) -> tuple[FloatArray, FloatArray, int]:
    """``s + t·δ`` with t = 1 where feasible and, for the other poses, the largest feasible t
    found by bisection (the linearised clearance is slightly optimistic where it curves)."""
    q, _, feasible, _ = model.evaluate((s + delta)[:, None, :])
    evaluations = s.shape[0]
    if np.all(feasible):
        return s + delta, q[:, 0], evaluations
    ok = feasible[:, 0]
    low = np.where(ok, 1.0, 0.0)  # feasible fraction
    high = np.ones(s.shape[0])  # infeasible fraction (unused where ok)
    for _ in range(bisections):
        middle = np.where(ok, 1.0, 0.5 * (low + high))
        trial_ok = model.evaluate((s + middle[:, None] * delta)[:, None, :])[2][:, 0]
        evaluations += s.shape[0]
        low = np.where(trial_ok & ~ok, middle, low)
        high = np.where(~trial_ok & ~ok, middle, high)
    trial = s + low[:, None] * delta
    q = model.evaluate(trial[:, None, :])[0]
    return trial, q[:, 0], evaluations + s.shape[0]
