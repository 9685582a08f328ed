r"""The trust-region loop of sequential linear programming, and its linear programme.

Every SLP of the package lowers a path's total step cost :math:`\sum_i \|D_i\|_p` (p = 1 or ∞)
by moves δ of its variables, the steps after a move linear in δ: :math:`D + M\delta` with the
step-change operator M, :math:`T_i\delta_i - T_{i-1}\delta_{i-1}` (:math:`\delta_0 = 0`) for
tangents :math:`T_i = \partial q_i/\partial s_i` of a parametrised path, :math:`\delta_i -
\delta_{i-1}` in joint space (T the identity). :func:`solve_step_lp` solves (HiGHS)

.. math::

    \min_{\delta, u} \sum u \quad\text{s.t.}\quad \pm(D + M\delta) \le u,\;
    [\pm(D + M\delta) \le \Delta\theta,]\; A\delta \le b,\; lo \le \delta \le hi

with one bound :math:`u_{ij}` per joint and step for p = 1, one :math:`u_i` per step for ∞,
the per-step box Δθ when imposed, the caller's linear constraints :math:`A\delta \le b` and its
bounds with the trust box :math:`|\delta| \le \Delta`. In :func:`trust_region` the model's
optimum m predicts the decrease t - m of the true total t; the caller's rule makes the move
feasible (halving or bisecting a pose's move) and gives its true total; the move is accepted
only if that decreases, and Δ doubles when actual / predicted > 0.75, halves below 0.25, and
is quartered after a rejected move or an infeasible model. The loop stops on a predicted
decrease below ``stationary``, Δ below ``min_radius``, ``programs`` linear programmes, or
(optional) the last ``window`` accepted moves gaining less than ``converged`` together.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np
from scipy import sparse
from scipy.optimize import linprog

from redres.core.problem import Norm
from redres.core.robot import FloatArray

State = TypeVar("State")

_TOLERANCES = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


@dataclass(frozen=True)
class Stop:
    """When :func:`trust_region` stops (module docstring): the first trust radius Δ and the
    tests, all [rad] but ``programs`` and ``window`` (``None``: no window test)."""

    radius: float
    min_radius: float
    programs: int
    stationary: float = 1e-9  # the LP's feasibility tolerances are 1e-10 over ~10³ rows
    window: int | None = None
    converged: float = 0.0


@dataclass(frozen=True)
class Descent(Generic[State]):
    """Where :func:`trust_region` ended: the last accepted state, its true total, the linear
    programmes solved, the moves accepted, and why it stopped."""

    state: State
    total: float
    programs: int
    accepted: int
    message: str


def trust_region(
    state: State,
    total: float,
    model: Callable[[State, float], tuple[Any, float] | None],
    move: Callable[[State, Any], tuple[State, float]],
    stop: Stop,
) -> Descent[State]:
    """The loop of the module docstring from ``state`` of true total ``total`` [rad].

    Args:
        model: ``model(state, radius)``: the LP's move within the trust radius and the model's
            optimum (the predicted total), or ``None`` when the LP has no solution.
        move: ``move(state, delta)``: the state after the move made feasible by the caller's
            rule, and its true total (``inf`` when it breaks a constraint the rule cannot).
    """
    radius, programs, accepted = stop.radius, 0, 0
    history = [total]
    message = f"{stop.programs} linear programmes"
    while programs < stop.programs:
        window = stop.window
        if (
            window is not None
            and len(history) > window
            and history[-window - 1] - total < stop.converged
        ):
            message = f"converged (less than {stop.converged:g} rad over {window} accepted steps)"
            break
        if radius < stop.min_radius:
            message = f"trust radius below {_short(stop.min_radius)} rad"
            break
        found = model(state, radius)
        programs += 1
        if found is None:
            radius /= 4.0
            continue
        delta, predicted = found
        decrease = total - predicted
        if decrease < stop.stationary:
            message = f"stationary (predicted decrease below {_short(stop.stationary)} rad)"
            break
        candidate, new_total = move(state, delta)
        if new_total < total:
            ratio = (total - new_total) / decrease
            state, total = candidate, new_total
            accepted += 1
            history.append(total)
            radius = radius * 2.0 if ratio > 0.75 else radius / 2.0 if ratio < 0.25 else radius
        else:
            radius /= 4.0
    return Descent(state, total, programs, accepted, message)


def _short(value: float) -> str:
    """``1e-9`` for 1e-9 (``:g`` writes ``1e-09``)."""
    return f"{value:g}".replace("e-0", "e-")


def joint_step_operator(n_poses: int, n: int) -> Any:
    r"""M of the module docstring for moves in joint space, :math:`\delta_i - \delta_{i-1}`
    (:math:`\delta_0 = 0`), sparse ``(N n, N n)``."""
    nd = n_poses * n
    eye = sparse.identity(nd, format="csr")
    shift = sparse.eye(nd, nd, k=-n, format="csr")
    return (eye - shift).tocsr()


def tangent_step_operator(tangent: FloatArray) -> Any:
    r"""M of the module docstring along tangents ``(N, n, r)``, :math:`T_i\delta_i -
    T_{i-1}\delta_{i-1}` (:math:`\delta_0 = 0`), sparse ``(N n, N r)``."""
    n_poses, n, r = tangent.shape
    row = np.arange(n_poses * n).reshape(n_poses, n)
    rows = [np.repeat(row[..., None], r, axis=2).ravel()]
    cols = [(np.arange(n_poses)[:, None, None] * r + np.arange(r)).repeat(n, axis=1).ravel()]
    vals = [tangent.ravel()]
    if n_poses > 1:
        rows.append(np.repeat(row[1:, :, None], r, axis=2).ravel())
        cols.append(
            ((np.arange(n_poses - 1)[:, None, None]) * r + np.arange(r)).repeat(n, axis=1).ravel()
        )
        vals.append(-tangent[:-1].ravel())
    return sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(n_poses * n, n_poses * r),
    )


def solve_step_lp(
    motion: Any,
    steps: FloatArray,
    shape: tuple[int, int],
    norm: Norm,
    box: FloatArray | None,
    constraints: list[tuple[Any, FloatArray]],
    lower: FloatArray,
    upper: FloatArray,
    interior_point: bool = False,
) -> tuple[FloatArray, float] | None:
    r"""The linear programme of the module docstring.

    Args:
        motion: M ``(N n, m)`` (:func:`joint_step_operator`, :func:`tangent_step_operator`).
        steps: D ``(N n,)`` [rad] of a path of ``shape`` ``(N, n)``.
        box: per-step box half-widths ``(n,)`` [rad], or ``None``.
        constraints: rows ``(A, b)``, A sparse ``(k, m)``: :math:`A\delta \le b`.
        lower, upper: ``(m,)`` bounds of δ [rad].
        interior_point: HiGHS's interior point (with crossover, presolve off) instead of the
            solver HiGHS picks.

    Returns:
        The move δ ``(m,)`` and the model's optimum :math:`\sum u` [rad], or ``None`` when the
        programme has no solution.
    """
    n_poses, n = shape
    nd, m = motion.shape
    if norm == 1:  # one u per joint and step
        nu = nd
        aux = sparse.identity(nd, format="csr")
    else:  # one u per step
        nu = n_poses
        aux = sparse.csr_matrix(
            (np.ones(nd), (np.arange(nd), np.repeat(np.arange(n_poses), n))), shape=(nd, nu)
        )
    blocks: list[list[Any]] = [[motion, -aux], [-motion, -aux]]
    rhs = [-steps, steps]
    if box is not None:
        limit = np.tile(box, n_poses)
        zeros = sparse.csr_matrix((nd, nu))
        blocks += [[motion, zeros], [-motion, zeros]]
        rhs += [limit - steps, limit + steps]
    for a, b in constraints:
        blocks.append([a, sparse.csr_matrix((a.shape[0], nu))])
        rhs.append(b)
    bounds = np.column_stack(
        [np.concatenate([lower, np.zeros(nu)]), np.concatenate([upper, np.full(nu, np.inf)])]
    )
    objective = np.concatenate([np.zeros(m), np.ones(nu)])
    method, options = "highs", dict(_TOLERANCES)
    if interior_point:
        method, options = "highs-ipm", {**_TOLERANCES, "presolve": False}
    found = linprog(
        objective,
        A_ub=sparse.bmat(blocks, format="csr"),
        b_ub=np.concatenate(rhs),
        bounds=bounds,
        method=method,
        options=options,
    )
    if found.status != 0:
        return None
    return np.asarray(found.x[:m]), float(found.fun)
