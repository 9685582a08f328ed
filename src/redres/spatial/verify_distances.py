r"""The verifier's own distances between capsules and obstacles, written out on plain floats.

Part of the independent spatial verifier (:mod:`redres.spatial.verify`), sharing nothing with
the solvers' distance kernels: capsule–sphere and capsule–capsule from the closest points of
segments, capsule–box from the closest features (or the deepest point of the segment inside),
a half-space from the lower end of the axis, and coal (capsule against the shape's exact
geometry) for every other shape. A pose's clearance, :class:`CapsuleClearance`, is the
smallest of these over its capsules and the obstacles; a box whose lower bound (below)
cannot beat the smallest value found so far is not measured, which leaves that minimum as it
is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from redres.spatial.obstacles import BoxObstacle, CapsuleObstacle, Obstacle, SphereObstacle
from redres.spatial.shapes.halfspace import HalfspaceObstacle

Vec = tuple[float, float, float]


def _sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a: Vec) -> float:
    return math.sqrt(_dot(a, a))


def lerp(a: Vec, b: Vec, t: float) -> Vec:
    """The point :math:`a + t (b - a)`."""
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]))


def _point_segment(p: Vec, a: Vec, b: Vec) -> float:
    ab = _sub(b, a)
    length2 = _dot(ab, ab)
    t = 0.0 if length2 == 0.0 else min(1.0, max(0.0, _dot(_sub(p, a), ab) / length2))
    return _norm(_sub(p, lerp(a, b, t)))


def _segment_segment(a: Vec, b: Vec, c: Vec, d: Vec) -> float:
    """Minimum over the square: the interior stationary point if inside (the squared distance
    is a convex quadratic, so that is the minimum), else the smallest of the 4 edges."""
    u, v, w = _sub(b, a), _sub(d, c), _sub(a, c)
    uu, uv, vv, uw, vw = _dot(u, u), _dot(u, v), _dot(v, v), _dot(u, w), _dot(v, w)
    det = uu * vv - uv * uv
    if det > 1e-18 * max(uu * vv, 1e-300):
        s = (uv * vw - vv * uw) / det
        t = (uu * vw - uv * uw) / det
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            return _norm(_sub(lerp(a, b, s), lerp(c, d, t)))
    return min(
        _point_segment(a, c, d),
        _point_segment(b, c, d),
        _point_segment(c, a, b),
        _point_segment(d, a, b),
    )


def _box_signed(x: Vec, half: Vec) -> float:
    e0, e1, e2 = abs(x[0]) - half[0], abs(x[1]) - half[1], abs(x[2]) - half[2]
    p0, p1, p2 = max(e0, 0.0), max(e1, 0.0), max(e2, 0.0)
    return math.sqrt(p0 * p0 + p1 * p1 + p2 * p2) + min(max(e0, e1, e2), 0.0)


_BOX_EDGES = tuple(
    (axis, s1, s2) for axis in range(3) for s1 in (-1.0, 1.0) for s2 in (-1.0, 1.0)
)  # an edge runs along ``axis`` at signs (s1, s2) of the two other axes


_REGION_MARGIN = 1e-9
"""[m] Slack of :func:`_reaches_edge_region`: a segment this near an edge's region counts as
reaching it (a superset of the edges is exact; only a missed one would not be)."""


def _reaches_edge_region(
    la: Vec, lb: Vec, half: Vec, others: list[int], signs: tuple[float, float]
) -> bool:
    r"""Whether the segment may reach the region of the box's exterior whose nearest box points
    are on the edge along the axis not in ``others`` at ``signs``: :math:`s_1 x_i \ge h_i` and
    :math:`s_2 x_j \ge h_j`, each tested on its own over the segment (a superset). The nearest
    box point of the segment's nearest point is the clamped point, so an edge's distance is the
    minimum only if the segment reaches its region (or its boundary, where a face region ends):
    the other edges can be skipped."""
    i, j = others
    return (
        max(signs[0] * la[i], signs[0] * lb[i]) >= half[i] - _REGION_MARGIN
        and max(signs[1] * la[j], signs[1] * lb[j]) >= half[j] - _REGION_MARGIN
    )


def _segment_box_local(la: Vec, lb: Vec, half: Vec) -> float:
    r"""Signed distance between a segment and the box :math:`|x_i| \le h_i` (its frame).

    Apart, the closest points of a segment and a box lie on a pair of features: an end of the
    segment against the solid (the point's signed distance), or the segment against one of
    the 12 edges (two segments); a face's interior is never needed, as along a face the
    distance is linear or constant, so its minimum falls on the face's edges or on an end.
    When the segment enters the box (Liang–Barsky clipping to ``[t_in, t_out]``) the value
    is the depth of its deepest point: :math:`\max_i (|x_i(t)| - h_i)` is convex and
    piecewise linear, so its minimum over ``[t_in, t_out]`` is at an end of that interval or
    where two of its six lines cross.
    """
    d = _sub(lb, la)
    t_in, t_out = 0.0, 1.0
    for i in range(3):
        if d[i] == 0.0:
            if abs(la[i]) > half[i]:
                t_in, t_out = 1.0, 0.0
                break
            continue
        t1, t2 = (-half[i] - la[i]) / d[i], (half[i] - la[i]) / d[i]
        t_in, t_out = max(t_in, min(t1, t2)), min(t_out, max(t1, t2))
    if t_in > t_out:  # apart: features
        best = min(_box_signed(la, half), _box_signed(lb, half))
        for axis, s1, s2 in _BOX_EDGES:
            others = [k for k in range(3) if k != axis]
            if not _reaches_edge_region(la, lb, half, others, (s1, s2)):
                continue
            p, q = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
            p[others[0]] = q[others[0]] = s1 * half[others[0]]
            p[others[1]] = q[others[1]] = s2 * half[others[1]]
            p[axis], q[axis] = -half[axis], half[axis]
            best = min(best, _segment_segment(la, lb, (p[0], p[1], p[2]), (q[0], q[1], q[2])))
        return best
    lines = [(la[i] - half[i], d[i]) for i in range(3)]
    lines += [(-la[i] - half[i], -d[i]) for i in range(3)]
    ts = [t_in, t_out]
    for k in range(6):
        for m in range(k + 1, 6):
            slope = lines[k][1] - lines[m][1]
            if slope != 0.0:
                t = (lines[m][0] - lines[k][0]) / slope
                if t_in < t < t_out:
                    ts.append(t)
    return min(max(c + s * t for c, s in lines) for t in ts)


_PRUNE_MARGIN = 1e-9
"""[m] A box is skipped only when its lower bound beats the smallest value by this much more
than rounding could ever explain (the bound and the distance are both exact to ~1e-16 m)."""


@dataclass(frozen=True)
class _BoxFrame:
    r"""An oriented box as the verifier measures it: centre [m], rotation ``R`` (rows), half
    sizes [m]; a point's coordinates in the box's frame are :math:`R^\top (p - c)`."""

    center: Vec
    rotation: tuple[Vec, Vec, Vec]
    half: Vec

    @classmethod
    def of(cls, obstacle: BoxObstacle) -> _BoxFrame:
        w, x, y, z = obstacle.orientation
        s = 1.0 / (w * w + x * x + y * y + z * z)
        rotation = np.array(
            [
                [1 - 2 * s * (y * y + z * z), 2 * s * (x * y - w * z), 2 * s * (x * z + w * y)],
                [2 * s * (x * y + w * z), 1 - 2 * s * (x * x + z * z), 2 * s * (y * z - w * x)],
                [2 * s * (x * z - w * y), 2 * s * (y * z + w * x), 1 - 2 * s * (x * x + y * y)],
            ]
        )
        r0, r1, r2 = ((float(v[0]), float(v[1]), float(v[2])) for v in rotation)
        half = (obstacle.size[0] / 2, obstacle.size[1] / 2, obstacle.size[2] / 2)
        return cls(obstacle.center, (r0, r1, r2), half)

    def local(self, p: Vec) -> Vec:
        x = _sub(p, self.center)
        r = self.rotation
        return (
            r[0][0] * x[0] + r[1][0] * x[1] + r[2][0] * x[2],
            r[0][1] * x[0] + r[1][1] * x[1] + r[2][1] * x[2],
            r[0][2] * x[0] + r[1][2] * x[1] + r[2][2] * x[2],
        )

    def distance(self, a: Vec, b: Vec) -> float:
        """Signed distance [m] of the segment ``ab`` from the box, in the box's frame."""
        return _segment_box_local(self.local(a), self.local(b), self.half)

    def lower_bound(self, a: Vec, b: Vec) -> float:
        r"""A lower bound of :meth:`distance` [m]: the box's signed distance function is
        1-Lipschitz and every point of the segment lies within :math:`|b - a| / 2` of its
        middle :math:`m`, so :math:`\min_{x \in ab} \mathrm{sdf}(x) \ge \mathrm{sdf}(m) -
        |b - a| / 2`."""
        middle = lerp(a, b, 0.5)
        return _box_signed(self.local(middle), self.half) - 0.5 * _norm(_sub(b, a))


def _distance(a: Vec, b: Vec, radius: float, obstacle: Obstacle) -> float:
    """Closed forms for spheres, capsules, boxes and half-spaces; coal (capsule against the
    shape's exact geometry) for every other one, which the solver reaches through the shape's
    own code."""
    if isinstance(obstacle, HalfspaceObstacle):  # the lower end of the axis
        n = obstacle.normal
        return min(_dot(n, a), _dot(n, b)) - obstacle.offset - radius
    if not isinstance(obstacle, (SphereObstacle, CapsuleObstacle, BoxObstacle)):
        return _coal_capsule(a, b, radius, obstacle)
    if isinstance(obstacle, SphereObstacle):
        return _point_segment(obstacle.center, a, b) - radius - obstacle.radius
    if isinstance(obstacle, CapsuleObstacle):
        return _segment_segment(a, b, obstacle.start, obstacle.end) - radius - obstacle.radius
    assert isinstance(obstacle, BoxObstacle)
    return _BoxFrame.of(obstacle).distance(a, b) - radius


def _coal_capsule(a: Vec, b: Vec, radius: float, obstacle: Obstacle) -> float:
    from redres.spatial.meshes import import_coal, signed_distance

    coal = import_coal()
    axis = np.subtract(b, a)
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 0.0 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    pose[:3, 3] = 0.5 * (np.asarray(a) + np.asarray(b))
    geometry, placement = obstacle.coal_geometry(True)
    return signed_distance(coal.Capsule(radius, length), pose, geometry, placement)[0]


Segment = tuple[Vec, Vec, float]
"""A capsule: the ends of its axis [m] and its radius [m] (a point: equal ends, radius 0)."""


class CapsuleClearance:
    r"""The smallest signed distance [m] of a pose's capsules from the obstacles.

    The value is :math:`\min_{o, s} d(s, o)` over every obstacle and capsule, each distance as
    :func:`_distance` gives it. Boxes come last, and a box whose :meth:`_BoxFrame.lower_bound`
    (less the capsule's radius) exceeds the smallest value so far by :data:`_PRUNE_MARGIN` is
    not measured: its distance is at least that bound, so it could not be the minimum.
    """

    def __init__(self, obstacles: Sequence[Obstacle]) -> None:
        self._others: list[Obstacle] = []
        self._boxes: list[_BoxFrame] = []
        for obstacle in obstacles:
            if isinstance(obstacle, BoxObstacle):
                self._boxes.append(_BoxFrame.of(obstacle))
            else:
                self._others.append(obstacle)

    def smallest(self, segments: Sequence[Segment]) -> float:
        """The pose's clearance [m]; ``inf`` with no obstacle or no capsule."""
        clear = math.inf
        for obstacle in self._others:
            for a, b, radius in segments:
                clear = min(clear, _distance(a, b, radius, obstacle))
        for box in self._boxes:
            for a, b, radius in segments:
                if box.lower_bound(a, b) - radius > clear + _PRUNE_MARGIN:
                    continue
                clear = min(clear, box.distance(a, b) - radius)
        return clear
