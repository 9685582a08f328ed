"""The planar verifier's own distances, one pair of plain functions per obstacle shape.

Written out with :mod:`math` on tuples and sharing no code with the obstacle classes the
solvers use (:mod:`redres.planar.obstacles`): a wrong distance there cannot hide here. Each
shape registers its point and segment clearance in :data:`DISTANCES` by the name a scenario
file gives it; the functions read the obstacle's data fields only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

Point = tuple[float, float]


def _point_segment(p: Point, a: Point, b: Point) -> float:
    abx, aby = b[0] - a[0], b[1] - a[1]
    length2 = abx * abx + aby * aby
    t = 0.0 if length2 == 0 else ((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / length2
    t = min(1.0, max(0.0, t))
    return math.hypot(a[0] + t * abx - p[0], a[1] + t * aby - p[1])


def circle_point(p: Point, obstacle: Any) -> float:
    c, r = obstacle.center, obstacle.radius
    return math.hypot(p[0] - c[0], p[1] - c[1]) - r


def circle_segment(a: Point, b: Point, obstacle: Any) -> float:
    return _point_segment(obstacle.center, a, b) - obstacle.radius


def _half_planes(vertices: list[Point]) -> list[tuple[float, float, float]]:
    """``(nx, ny, h)`` per edge of a convex polygon, normals outward: inside is n.p <= h."""
    area2 = sum(
        vertices[k][0] * vertices[k - 1][1] - vertices[k - 1][0] * vertices[k][1]
        for k in range(len(vertices))
    )
    sign = 1.0 if area2 < 0 else -1.0  # the sum above is minus twice the signed area
    planes = []
    for k, (x0, y0) in enumerate(vertices):
        x1, y1 = vertices[(k + 1) % len(vertices)]
        nx, ny = sign * (y1 - y0), -sign * (x1 - x0)
        norm = math.hypot(nx, ny)
        nx, ny = nx / norm, ny / norm
        planes.append((nx, ny, nx * x0 + ny * y0))
    return planes


def _depth(p: Point, planes: list[tuple[float, float, float]]) -> float:
    """max_e (n_e . p - h_e): <= 0 inside, minus the distance to the boundary there."""
    return max(nx * p[0] + ny * p[1] - h for nx, ny, h in planes)


def polygon_point(p: Point, obstacle: Any) -> float:
    vertices = [tuple(v) for v in obstacle.vertices]
    depth = _depth(p, _half_planes(vertices))
    if depth <= 0.0:
        return depth
    return min(
        _point_segment(p, vertices[k], vertices[(k + 1) % len(vertices)])
        for k in range(len(vertices))
    )


def _segments_cross(a: Point, b: Point, c: Point, d: Point) -> bool:
    def side(p: Point, q: Point, r: Point) -> float:
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    return side(a, b, c) * side(a, b, d) <= 0 and side(c, d, a) * side(c, d, b) <= 0


def polygon_segment(a: Point, b: Point, obstacle: Any) -> float:
    """min over the segment of the signed distance: the segment-to-polygon distance when they
    are apart; else the deepest point, which for the convex piecewise-linear depth lies at an
    end of the segment or where two edges' depths are equal."""
    vertices = [tuple(v) for v in obstacle.vertices]
    planes = _half_planes(vertices)
    edges = [(vertices[k], vertices[(k + 1) % len(vertices)]) for k in range(len(vertices))]
    touches = _depth(a, planes) <= 0 or any(_segments_cross(a, b, c, d) for c, d in edges)
    if not touches:
        return min(
            min(
                _point_segment(a, c, d),
                _point_segment(b, c, d),
                _point_segment(c, a, b),
                _point_segment(d, a, b),
            )
            for c, d in edges
        )
    dx, dy = b[0] - a[0], b[1] - a[1]
    candidates = [0.0, 1.0]
    for i, (nxi, nyi, hi) in enumerate(planes):
        for nxj, nyj, hj in planes[i + 1 :]:
            slope = (nxi - nxj) * dx + (nyi - nyj) * dy
            if slope != 0.0:
                offset = (nxi - nxj) * a[0] + (nyi - nyj) * a[1] - (hi - hj)
                candidates.append(min(1.0, max(0.0, -offset / slope)))
    return min(_depth((a[0] + t * dx, a[1] + t * dy), planes) for t in candidates)


DISTANCES: dict[str, tuple[Callable[[Point, Any], float], Callable[[Point, Point, Any], float]]]
DISTANCES = {
    "circle": (circle_point, circle_segment),
    "polygon": (polygon_point, polygon_segment),
}
"""(point clearance, segment clearance) of each shape, by its scenario-file name."""
