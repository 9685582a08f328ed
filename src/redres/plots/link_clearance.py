r"""The whole-link clearance of a planar arm, whatever the run constrained.

A run that keeps only control points d0 away says nothing about the rest of each link: a link
can cross an obstacle's d0 ring between two control points. The pictures therefore show the
clearance of the whole links too, computed here from the trajectory and the scenario's
obstacles alone (code of its own, sharing nothing with the solver's clearance terms).

For the segment from joint :math:`a` to joint :math:`b` and a circle of centre :math:`c` and
radius :math:`r`, the closest point of the segment is :math:`a + t(b - a)` with
:math:`t = \mathrm{clip}((c - a)\cdot(b - a) / \|b - a\|^2, 0, 1)`, and the clearance is
:math:`\|a + t(b - a) - c\| - r` (negative inside the circle).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol, cast

import numpy as np

from redres.robots.base import FloatArray


class Circle(Protocol):
    """What the clearance needs of an obstacle: a centre [m] and a radius [m]."""

    @property
    def center(self) -> Sequence[float]: ...

    @property
    def radius(self) -> float: ...


def link_clearances(joints: FloatArray, obstacles: Sequence[Circle]) -> FloatArray:
    """Clearance [m] of every link from its nearest obstacle, ``(k + 1, n)``.

    Args:
        joints: base, joint and tool-tip positions ``(k + 1, n + 1, 2)`` [m] of every pose.
        obstacles: circles, each with ``center`` ``(x, y)`` [m] and ``radius`` [m] (the closed
            form above); any other shape by its ``segment_clearance(a, b)`` ``(...)`` [m].

    Returns:
        ``(k + 1, n)``; ``inf`` everywhere when there is no obstacle.
    """
    a, b = joints[:, :-1, :], joints[:, 1:, :]  # (k + 1, n, 2)
    best = np.full(a.shape[:2], math.inf)
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    for obstacle in obstacles:
        if not (hasattr(obstacle, "center") and hasattr(obstacle, "radius")):
            # Another shape (a polygon): its own segment clearance, the one it declares.
            best = np.minimum(best, cast(Any, obstacle).segment_clearance(a, b))
            continue
        center = np.asarray(obstacle.center, dtype=np.float64)
        t = np.clip(np.sum((center - a) * ab, axis=-1) / length2, 0.0, 1.0)
        gap = np.linalg.norm(a + t[..., None] * ab - center, axis=-1)
        best = np.minimum(best, gap - float(obstacle.radius))
    return best


def whole_link_clearance(joints: FloatArray, obstacles: Sequence[Circle]) -> FloatArray:
    """The smallest clearance [m] of any link of each pose, ``(k + 1,)`` (see module)."""
    per_link = link_clearances(joints, obstacles)
    if per_link.shape[1] == 0:
        return np.full(joints.shape[0], math.inf)
    return np.asarray(np.min(per_link, axis=1), dtype=float)
