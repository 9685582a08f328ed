r"""Circular obstacles and the clearance of points and link segments from them.

Clearance is measured to the obstacle's *surface*: for a point p and a circle (c, r) it is
:math:`\|p - c\| - r`, negative inside the circle. For a link segment [a, b] it is the distance
from the circle's centre to the closest point of the segment, minus r.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from redres.robots.base import FloatArray


@dataclass(frozen=True)
class CircleObstacle:
    """A disc of ``radius`` [m] centred at ``center`` [m]."""

    center: tuple[float, float]
    radius: float


def obstacle_arrays(obstacles: tuple[CircleObstacle, ...]) -> tuple[FloatArray, FloatArray]:
    """Centres ``(o, 2)`` and radii ``(o,)`` of a tuple of obstacles, for vectorised distances."""
    centers = np.array([o.center for o in obstacles], dtype=float).reshape(-1, 2)
    radii = np.array([o.radius for o in obstacles], dtype=float)
    return centers, radii


def point_clearance(points: FloatArray, centers: FloatArray, radii: FloatArray) -> FloatArray:
    """Clearance of points ``(..., k, 2)`` from circles: shape ``(..., k, o)`` [m]."""
    diff = points[..., :, None, :] - centers
    return np.sqrt(np.sum(diff * diff, axis=-1)) - radii


def segment_clearance(
    start: FloatArray, end: FloatArray, centers: FloatArray, radii: FloatArray
) -> FloatArray:
    r"""Clearance of segments ``[start, end]`` (each ``(..., k, 2)``) from circles: ``(..., k, o)``.

    The closest point is :math:`a + t(b - a)` with
    :math:`t = \mathrm{clip}((c - a)\cdot(b - a) / \|b - a\|^2, 0, 1)`.
    """
    a = start[..., :, None, :]
    ab = (end - start)[..., :, None, :]
    ac = centers - a
    length2 = np.sum(ab * ab, axis=-1)
    t = np.clip(np.sum(ac * ab, axis=-1) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    closest = a + t[..., None] * ab
    diff = closest - centers
    return np.sqrt(np.sum(diff * diff, axis=-1)) - radii
