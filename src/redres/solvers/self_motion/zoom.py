r"""Grid zoom: refining many brackets of a scalar parameter at once, feasibility kept.

Each bracket :math:`[x - h, x + h]` is sampled at P equally spaced points (P odd, so the centre
is among them); the best feasible point becomes the new centre and the half-width shrinks to the
spacing :math:`2h / (P - 1)`. If the cost is unimodal on the bracket (feasible part), its
minimiser stays within one spacing of the best point, so after L levels it is located to
:math:`h (2/(P-1))^L`. A minimum on a feasibility boundary (clearance = d0, the wrist at full
reach, a bound) is approached the same way: infeasible points cost ``inf`` and the best feasible
point converges to the boundary from the feasible side, so the answer is always feasible.

Unlike golden-section search this costs a few vectorised evaluations instead of ~50 scalar ones,
and it does not need the cost to be smooth (the 1-norm step cost has kinks exactly where the
optimum tends to be, where a joint stops moving).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from redres.core.compiled import COMPILED as HAVE_NUMBA
from redres.core.robot import FloatArray
from redres.solvers.self_motion.kernel import keep_best

CostFn = Callable[[FloatArray, np.ndarray], tuple[FloatArray, FloatArray]]
"""``cost(x, rows)`` for points ``x`` ``(b, P)`` of brackets ``rows`` ``(b,)``: their costs
``(b, P)`` (inf if infeasible) and what they stand for, ``(b, P, ...)`` (configurations)."""


def zoom_minimize(
    cost: CostFn,
    centers: FloatArray,
    values: FloatArray,
    payload: FloatArray,
    half_width: float,
    tolerance: float,
    points: int = 33,
) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
    """Refine the brackets ``centers ± half_width`` of a scalar parameter.

    Args:
        cost: vectorised cost (``CostFn``); ``inf`` marks infeasible points.
        centers: ``(b,)`` bracket centres, each feasible.
        values: ``(b,)`` their (finite) costs, already known from the scan.
        payload: ``(b, ...)`` what they stand for (returned for the points kept).
        half_width: initial half-width h (typically one grid spacing).
        tolerance: stop once the half-width is below it (the parameter's tolerance).
        points: P, rounded up to odd; at least 5 are used, since a level narrows the bracket
            by (P - 1)/2 and 3 points would keep it as wide (the loop would never end).

    Returns:
        The best points ``(b,)``, their costs ``(b,)`` and payloads, the number of cost
        evaluations (points) and the number of levels.
    """
    points = max(5, points | 1)
    rows = np.arange(centers.shape[0])
    x = np.asarray(centers, dtype=float).copy()
    best = np.asarray(values, dtype=float).copy()
    kept = np.asarray(payload).copy()
    grid = _unit_grid(points)
    h = float(half_width)
    evaluations = levels = 0
    compiled = HAVE_NUMBA and kept.dtype == np.float64
    while h > tolerance and x.size:
        trial = x[:, None] + h * grid
        found, stands_for = cost(trial, rows)
        evaluations += found.size
        if compiled:  # the same choices in one call instead of a dozen small NumPy ones
            stands_for = np.asarray(stands_for, dtype=np.float64)
            flat = stands_for.reshape(stands_for.shape[:2] + (-1,))
            keep_best(trial, found, flat, x, best, kept.reshape(kept.shape[0], -1))
        else:
            pick = np.argmin(found, axis=1)
            value = found[rows, pick]
            better = value < best
            x = np.where(better, trial[rows, pick], x)
            kept = np.where(
                better.reshape((-1,) + (1,) * (kept.ndim - 1)), stands_for[rows, pick], kept
            )
            best = np.where(better, value, best)
        h *= 2.0 / (points - 1)
        levels += 1
    return x, best, kept, evaluations, levels


@functools.lru_cache(maxsize=8)
def _unit_grid(points: int) -> FloatArray:
    """``linspace(-1, 1, points)``, read-only (np.linspace costs more than a zoom level)."""
    grid = np.linspace(-1.0, 1.0, points)
    grid.flags.writeable = False
    return grid
