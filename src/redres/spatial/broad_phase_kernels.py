r"""The scalar loops of :mod:`redres.spatial.broad_phase`, compiled there on the first call
(its ``kernels()``, by :func:`redres.core.compiled.compile_now`): capsule ends from chain
frames, segment distances, the bounds of capsules against primitives, and the support of point
sets along an axis. Plain Python functions here, so importing this module never imports numba."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from redres.core.robot import FloatArray

_EPS = 1e-14  # as redres.spatial.distances
_TINY = 1e-300
_NEAR_PARALLEL = 1e-6

CAPSULE, BOX, HALFSPACE = 0, 1, 2
"""Primitive codes of :func:`capsule_bounds_kernel`: a row holds a capsule's ends and radius
``(p, q, R)`` (a ball: p = q), a box's ``(c, R row-major, h)``, a half-space's ``(n, offset)``."""
ROW = 15
"""Numbers in a primitive row (a box's 3 + 9 + 3)."""


def _clip01(x: float) -> float:
    return min(max(x, 0.0), 1.0)


def _point_segment(
    px: float,
    py: float,
    pz: float,
    ax: float,
    ay: float,
    az: float,
    ux: float,
    uy: float,
    uz: float,
) -> float:
    """Distance from p to the segment ``[a, a + u]``."""
    length2 = ux * ux + uy * uy + uz * uz
    t = 0.0
    if length2 > _TINY:
        t = _clip01(((px - ax) * ux + (py - ay) * uy + (pz - az) * uz) / length2)
    gx, gy, gz = px - ax - t * ux, py - ay - t * uy, pz - az - t * uz
    return math.sqrt(gx * gx + gy * gy + gz * gz)


def _segment_closest(
    p1x: float,
    p1y: float,
    p1z: float,
    d1x: float,
    d1y: float,
    d1z: float,
    p2x: float,
    p2y: float,
    p2z: float,
    d2x: float,
    d2y: float,
    d2z: float,
) -> tuple[float, float, float]:
    r"""Distance between segments :math:`[p_1, p_1 + d_1]` and :math:`[p_2, p_2 + d_2]` and
    the parameters (s, t) of the closest points the closed form finds, the scalar form of
    :func:`redres.spatial.distances.segment_segment_distance` (scalars, not arrays: no array
    views in the compiled loop)."""
    rx, ry, rz = p1x - p2x, p1y - p2y, p1z - p2z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    c = d1x * rx + d1y * ry + d1z * rz
    b = d1x * d2x + d1y * d2y + d1z * d2z
    denom = a * e - b * b
    a_ok, e_ok = a > _TINY, e > _TINY
    s, t = 0.0, 0.0
    if a_ok and e_ok:
        if denom > _EPS * a * e:
            s = _clip01((b * f - c * e) / denom)
        t = (b * s + f) / e
        if t < 0.0 or t > 1.0:
            t = _clip01(t)
            s = _clip01((b * t - c) / a)
    elif a_ok:  # the second segment is a point
        s = _clip01(-c / a)
    elif e_ok:  # the first segment is a point
        t = _clip01(f / e)
    gx = rx + s * d1x - t * d2x
    gy = ry + s * d1y - t * d2y
    gz = rz + s * d1z - t * d2z
    distance = math.sqrt(gx * gx + gy * gy + gz * gz)
    if denom <= _NEAR_PARALLEL * a * e:
        # (Nearly) parallel: the least endpoint-to-segment distance is the minimum there.
        q1x, q1y, q1z = p1x + d1x, p1y + d1y, p1z + d1z
        q2x, q2y, q2z = p2x + d2x, p2y + d2y, p2z + d2z
        ends = min(
            _point_segment(p1x, p1y, p1z, p2x, p2y, p2z, d2x, d2y, d2z),
            _point_segment(q1x, q1y, q1z, p2x, p2y, p2z, d2x, d2y, d2z),
            _point_segment(p2x, p2y, p2z, p1x, p1y, p1z, d1x, d1y, d1z),
            _point_segment(q2x, q2y, q2z, p1x, p1y, p1z, d1x, d1y, d1z),
        )
        distance = min(distance, ends)
    return distance, s, t


def _segment_distance(
    p1x: float,
    p1y: float,
    p1z: float,
    d1x: float,
    d1y: float,
    d1z: float,
    p2x: float,
    p2y: float,
    p2z: float,
    d2x: float,
    d2y: float,
    d2z: float,
) -> float:
    """The distance of :func:`_segment_closest`."""
    return _segment_closest(p1x, p1y, p1z, d1x, d1y, d1z, p2x, p2y, p2z, d2x, d2y, d2z)[0]


def _box_bound(ends: Any, k: int, radius: float, rows: Any, m: int) -> float:
    """Separating-axes bound of capsule k of ``ends`` and the box ``rows[m] = (c, R
    row-major, h)``, the scalar form of
    :meth:`redres.spatial.shapes.box.BoxObstacle.broad_phase_distance`."""
    gap = -math.inf
    smallest = math.inf
    for i in range(3):
        pa = (ends[k, 0] - rows[m, 0]) * rows[m, 3 + i] + (ends[k, 1] - rows[m, 1]) * rows[m, 6 + i]
        pa += (ends[k, 2] - rows[m, 2]) * rows[m, 9 + i]
        pb = (ends[k, 3] - rows[m, 0]) * rows[m, 3 + i] + (ends[k, 4] - rows[m, 1]) * rows[m, 6 + i]
        pb += (ends[k, 5] - rows[m, 2]) * rows[m, 9 + i]
        half = rows[m, 12 + i]
        gap = max(gap, max(min(pa, pb) - half, -max(pa, pb) - half))
        smallest = min(smallest, half)
    return max(gap, -smallest) - radius


def _primitive_bound(ends: Any, k: int, radius: float, code: int, rows: Any, m: int) -> float:
    """Lower bound of the distance from capsule k of ``ends`` to primitive ``rows[m]``."""
    if code == CAPSULE:
        gap = _segment_distance(
            ends[k, 0],
            ends[k, 1],
            ends[k, 2],
            ends[k, 3] - ends[k, 0],
            ends[k, 4] - ends[k, 1],
            ends[k, 5] - ends[k, 2],
            rows[m, 0],
            rows[m, 1],
            rows[m, 2],
            rows[m, 3] - rows[m, 0],
            rows[m, 4] - rows[m, 1],
            rows[m, 5] - rows[m, 2],
        )
        return gap - radius - rows[m, 6]
    if code == BOX:
        return _box_bound(ends, k, radius, rows, m)
    lower = min(
        ends[k, 0] * rows[m, 0] + ends[k, 1] * rows[m, 1] + ends[k, 2] * rows[m, 2],
        ends[k, 3] * rows[m, 0] + ends[k, 4] * rows[m, 1] + ends[k, 5] * rows[m, 2],
    )
    return lower - rows[m, 3] - radius  # HALFSPACE


def capsule_bounds_kernel(
    frame_rot: FloatArray,
    frame_pos: FloatArray,
    frames: Any,
    local_a: FloatArray,
    local_b: FloatArray,
    radii: FloatArray,
    first: Any,
    second: Any,
    start: Any,
    stop: Any,
    codes: Any,
    rows: FloatArray,
    out: FloatArray,
) -> None:
    r"""``out[c, k]``: the bound :math:`\ell` of pair k at configuration c
    (:mod:`redres.spatial.broad_phase`).

    Args:
        frame_rot, frame_pos: chain frames ``(B, F, 3, 3)``, ``(B, F, 3)``.
        frames: each element's chain frame ``(E,)``; local_a, local_b: its capsule's ends in
            that frame ``(E, 3)``; radii ``(E,)``.
        first: each pair's robot element ``(P,)``; second: the other element of a link pair,
            -1 for an obstacle pair.
        start, stop: an obstacle pair's primitives ``codes[start:stop]``, ``rows[...]``: the
            bound is the largest of theirs (each holds the obstacle); ``start == stop``: left
            as it is in ``out`` (a shape without primitives).
    """
    n_elements = frames.shape[0]
    ends = np.empty((n_elements, 6))  # each capsule's a and b in the base frame
    for c in range(frame_rot.shape[0]):
        for k in range(n_elements):
            f = frames[k]
            for i in range(3):
                sa = frame_pos[c, f, i]
                sb = frame_pos[c, f, i]
                for j in range(3):
                    sa += frame_rot[c, f, i, j] * local_a[k, j]
                    sb += frame_rot[c, f, i, j] * local_b[k, j]
                ends[k, i] = sa
                ends[k, 3 + i] = sb
        for k in range(first.shape[0]):
            i, j = first[k], second[k]
            if j >= 0:
                gap = _segment_distance(
                    ends[i, 0],
                    ends[i, 1],
                    ends[i, 2],
                    ends[i, 3] - ends[i, 0],
                    ends[i, 4] - ends[i, 1],
                    ends[i, 5] - ends[i, 2],
                    ends[j, 0],
                    ends[j, 1],
                    ends[j, 2],
                    ends[j, 3] - ends[j, 0],
                    ends[j, 4] - ends[j, 1],
                    ends[j, 5] - ends[j, 2],
                )
                out[c, k] = gap - radii[i] - radii[j]
            elif stop[k] > start[k]:
                bound = -math.inf
                for m in range(start[k], stop[k]):
                    bound = max(bound, _primitive_bound(ends, i, radii[i], codes[m], rows, m))
                out[c, k] = bound


def _support(
    points: Any, lo: int, hi: int, rot: Any, pos: Any, ux: float, uy: float, uz: float
) -> tuple[float, float]:
    r"""Smallest and largest :math:`u \cdot (R x + p)` over ``points[lo:hi]``."""
    # u . (R x + p) = (R^T u) . x + u . p
    wx = rot[0, 0] * ux + rot[1, 0] * uy + rot[2, 0] * uz
    wy = rot[0, 1] * ux + rot[1, 1] * uy + rot[2, 1] * uz
    wz = rot[0, 2] * ux + rot[1, 2] * uy + rot[2, 2] * uz
    shift = pos[0] * ux + pos[1] * uy + pos[2] * uz
    low, high = math.inf, -math.inf
    for v in range(lo, hi):
        value = wx * points[v, 0] + wy * points[v, 1] + wz * points[v, 2]
        low = min(low, value)
        high = max(high, value)
    return low + shift, high + shift


def _primitive_support_bound(
    points: Any, lo: int, hi: int, rot: Any, pos: Any, ends: Any, code: int, row: Any
) -> float:
    """Separation along one or three axes of the points ``[lo, hi)`` (placed by rot, pos) and
    a primitive ``row``: a half-space's exactly, a box's along its axes, a capsule's along the
    line from its axis to the element capsule's (``ends``: that capsule's a and b)."""
    if code == HALFSPACE:
        return _support(points, lo, hi, rot, pos, row[0], row[1], row[2])[0] - row[3]
    if code == BOX:
        gap = -math.inf
        for i in range(3):
            ux, uy, uz = row[3 + i], row[6 + i], row[9 + i]  # the box's axis i
            low, high = _support(points, lo, hi, rot, pos, ux, uy, uz)
            centre = row[0] * ux + row[1] * uy + row[2] * uz
            gap = max(gap, low - (centre + row[12 + i]), (centre - row[12 + i]) - high)
        return gap
    _, s, t = _segment_closest(
        ends[0],
        ends[1],
        ends[2],
        ends[3] - ends[0],
        ends[4] - ends[1],
        ends[5] - ends[2],
        row[0],
        row[1],
        row[2],
        row[3] - row[0],
        row[4] - row[1],
        row[5] - row[2],
    )
    ux = ends[0] + s * (ends[3] - ends[0]) - (row[0] + t * (row[3] - row[0]))
    uy = ends[1] + s * (ends[4] - ends[1]) - (row[1] + t * (row[4] - row[1]))
    uz = ends[2] + s * (ends[5] - ends[2]) - (row[2] + t * (row[5] - row[2]))
    norm = math.sqrt(ux * ux + uy * uy + uz * uz)
    if norm < 1e-12:
        return -math.inf
    ux, uy, uz = ux / norm, uy / norm, uz / norm  # from the primitive to the element
    low = _support(points, lo, hi, rot, pos, ux, uy, uz)[0]
    top = max(row[0] * ux + row[1] * uy + row[2] * uz, row[3] * ux + row[4] * uy + row[5] * uz)
    return low - top - row[6]


def point_bounds_kernel(
    frame_rot: FloatArray,
    frame_pos: FloatArray,
    frames: Any,
    local_a: FloatArray,
    local_b: FloatArray,
    first: Any,
    second: Any,
    start: Any,
    stop: Any,
    codes: Any,
    rows: FloatArray,
    point_start: Any,
    point_stop: Any,
    points: FloatArray,
    configurations: Any,
    pairs: Any,
    out: FloatArray,
) -> None:
    r"""``out[m]``: a bound of pair ``pairs[m]`` at configuration ``configurations[m]`` from
    the points that hold each element (``points[point_start[e]:point_stop[e]]``, chain frame):
    the separation of two point sets, or of a point set and the obstacle's primitives, along
    an axis (the one joining the elements' capsule axes; a primitive's own), each a lower
    bound of the distance where it is positive
    (:meth:`redres.spatial.broad_phase.CapsuleBounds.tighter`)."""
    ends = np.empty(6)
    other = np.empty(6)
    for m in range(pairs.shape[0]):
        c, k = configurations[m], pairs[m]
        i, j = first[k], second[k]
        fi = frames[i]
        rot_i, pos_i = frame_rot[c, fi], frame_pos[c, fi]
        for r in range(3):
            ends[r] = pos_i[r]
            ends[3 + r] = pos_i[r]
            for q in range(3):
                ends[r] += rot_i[r, q] * local_a[i, q]
                ends[3 + r] += rot_i[r, q] * local_b[i, q]
        lo, hi = point_start[i], point_stop[i]
        bound = -math.inf
        if j >= 0:
            fj = frames[j]
            rot_j, pos_j = frame_rot[c, fj], frame_pos[c, fj]
            for r in range(3):
                other[r] = pos_j[r]
                other[3 + r] = pos_j[r]
                for q in range(3):
                    other[r] += rot_j[r, q] * local_a[j, q]
                    other[3 + r] += rot_j[r, q] * local_b[j, q]
            # The axis from i's capsule axis to j's, as for a capsule primitive of radius 0.
            _, s, t = _segment_closest(
                ends[0],
                ends[1],
                ends[2],
                ends[3] - ends[0],
                ends[4] - ends[1],
                ends[5] - ends[2],
                other[0],
                other[1],
                other[2],
                other[3] - other[0],
                other[4] - other[1],
                other[5] - other[2],
            )
            ux = other[0] + t * (other[3] - other[0]) - (ends[0] + s * (ends[3] - ends[0]))
            uy = other[1] + t * (other[4] - other[1]) - (ends[1] + s * (ends[4] - ends[1]))
            uz = other[2] + t * (other[5] - other[2]) - (ends[2] + s * (ends[5] - ends[2]))
            norm = math.sqrt(ux * ux + uy * uy + uz * uz)
            if norm >= 1e-12:
                ux, uy, uz = ux / norm, uy / norm, uz / norm
                high = _support(points, lo, hi, rot_i, pos_i, ux, uy, uz)[1]
                low = _support(points, point_start[j], point_stop[j], rot_j, pos_j, ux, uy, uz)[0]
                bound = low - high
        else:
            for p in range(start[k], stop[k]):
                value = _primitive_support_bound(
                    points, lo, hi, rot_i, pos_i, ends, codes[p], rows[p]
                )
                bound = max(bound, value)
        out[m] = bound
