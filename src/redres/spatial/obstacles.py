"""3-D obstacles (spheres, capsules, oriented boxes) and the clearance of capsules from them.

The robot's links are modelled as capsules (a segment and a radius); a control point is a
capsule of zero length and radius. :func:`capsule_clearances` returns the signed distance of
every robot capsule from every obstacle, in the obstacles' order, from the exact closed forms
of :mod:`redres.spatial.distances`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from redres.robots.base import FloatArray
from redres.spatial.distances import (
    capsule_box_distance,
    capsule_capsule_distance,
    capsule_sphere_distance,
)
from redres.spatial.rotations import quaternion_to_matrix


@dataclass(frozen=True)
class SphereObstacle:
    """A ball of ``radius`` [m] around ``center`` [m]."""

    center: tuple[float, float, float]
    radius: float
    kind: str = field(default="sphere", init=False)


@dataclass(frozen=True)
class CapsuleObstacle:
    """Points within ``radius`` [m] of the segment ``start``–``end`` [m]."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float
    kind: str = field(default="capsule", init=False)


@dataclass(frozen=True)
class BoxObstacle:
    """A box of edge lengths ``size`` [m] centred at ``center``, turned by ``orientation``.

    ``orientation`` is a unit quaternion ``(w, x, y, z)`` from the box frame to the world;
    the identity gives an axis-aligned box.
    """

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    orientation: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    kind: str = field(default="box", init=False)

    @property
    def rotation(self) -> FloatArray:
        return quaternion_to_matrix(np.array(self.orientation))


Obstacle = SphereObstacle | CapsuleObstacle | BoxObstacle


def capsule_clearances(
    starts: FloatArray, ends: FloatArray, radii: FloatArray, obstacles: tuple[Obstacle, ...]
) -> FloatArray:
    """Signed distances ``(..., k, o)`` [m] of robot capsules from obstacles.

    Args:
        starts, ends: capsule segment ends ``(..., k, 3)`` [m] (world).
        radii: capsule radii ``(k,)`` [m].
        obstacles: the obstacles, in the order of the last output axis.
    """
    columns = []
    a = starts
    b = ends
    r = np.asarray(radii, dtype=float)
    for obstacle in obstacles:
        if isinstance(obstacle, SphereObstacle):
            columns.append(
                capsule_sphere_distance(a, b, r, np.array(obstacle.center), obstacle.radius)
            )
        elif isinstance(obstacle, CapsuleObstacle):
            columns.append(
                capsule_capsule_distance(
                    a, b, r, np.array(obstacle.start), np.array(obstacle.end), obstacle.radius
                )
            )
        else:
            columns.append(
                capsule_box_distance(
                    a,
                    b,
                    r,
                    np.array(obstacle.center),
                    obstacle.rotation,
                    0.5 * np.array(obstacle.size),
                )
            )
    if not columns:
        return np.zeros(np.shape(starts)[:-1] + (0,))
    return np.stack(columns, axis=-1)
