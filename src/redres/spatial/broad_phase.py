r"""Compiled broad phase of the collision model: capsule lower bounds for a batch of configurations.

Each robot element is held by a capsule ``([a, b], r)`` fixed on its chain frame
(:func:`redres.spatial.robot_geometry.bounding_capsule`). For configurations ``(B,)`` with
chain frames :math:`(R_f, p_f)`, the capsule's ends are :math:`R_f a + p_f`, :math:`R_f b + p_f`,
and a pair is at least :math:`\ell \le d` apart:

* link pair (i, j): :math:`\ell_{ij} = d([a_i, b_i], [a_j, b_j]) - r_i - r_j`
  (:func:`redres.spatial.distances.segment_segment_distance`: Ericson's closed form, the
  endpoints' distances where the segments are nearly parallel);
* element i and an obstacle: the largest bound over the obstacle's *primitives*, simple solids
  that each hold it (its ``bounding_primitives()``): a capsule or ball (segment distance minus
  both radii), a box (separating axes, as
  :meth:`~redres.spatial.shapes.box.BoxObstacle.broad_phase_distance`), a half-space
  (:math:`\min(n \cdot a, n \cdot b) - \text{offset} - r`, exact).

:func:`capsule_bounds_kernel` computes them in one compiled loop over configurations and pairs
(numba, the ``fast`` extra); the NumPy path of
:meth:`~redres.spatial.collision_model.CollisionModel.lower_bounds` (the shapes'
``broad_phase_distance``) is a few dozen array operations on ``(B, pairs, 3)`` arrays. Both give
the same values to rounding (the tests hold them within 1e-12); either is only a filter, since a
pair's clearance is :math:`\min(d, d_0 + m)` however the pairs below the cap are found.

:func:`kernels` compiles on the first call (or loads numba's cache), so importing this module
never imports numba.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.core.robot import FloatArray
from redres.spatial.distances import segment_segment_distance

if TYPE_CHECKING:  # the shapes import this module's primitive codes
    from redres.spatial.collision_pairs import CollisionPair
    from redres.spatial.shapes.base import SpatialShape

_EPS = 1e-14  # as redres.spatial.distances
_TINY = 1e-300
_NEAR_PARALLEL = 1e-6

CAPSULE, BOX, HALFSPACE = 0, 1, 2
"""Primitive codes of :func:`capsule_bounds_kernel`: a row holds a capsule's ends and radius
``(p, q, R)`` (a ball: p = q), a box's ``(c, R row-major, h)``, a half-space's ``(n, offset)``."""
ROW = 15
"""Numbers in a primitive row (a box's 3 + 9 + 3)."""

_COMPILED: dict[str, Any] = {}
USE_COMPILED = True
"""Use the compiled kernel where numba is installed (false: the NumPy code, for tests)."""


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
    r"""Distance between segments :math:`[p_1, p_1 + d_1]` and :math:`[p_2, p_2 + d_2]`, the
    scalar form of :func:`redres.spatial.distances.segment_segment_distance` (scalars, not
    arrays: no array views in the compiled loop)."""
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
    return distance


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
    r"""``out[c, k]``: the bound :math:`\ell` of pair k at configuration c (module docstring).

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


def primitive_table(
    primitives: tuple[tuple[int, tuple[float, ...]], ...],
) -> tuple[np.ndarray, FloatArray]:
    """Codes ``(M,)`` and rows ``(M, ROW)`` of ``(code, numbers)`` primitives."""
    codes = np.array([code for code, _ in primitives], dtype=np.int64)
    rows = np.zeros((len(primitives), ROW))
    for m, (_, numbers) in enumerate(primitives):
        rows[m, : len(numbers)] = numbers
    return codes, rows


def kernels() -> dict[str, Any] | None:
    """The numba-compiled kernel (compiled, or loaded from numba's cache, on the first call),
    or ``None`` without numba, under ``NUMBA_DISABLE_JIT=1`` or with :data:`USE_COMPILED`
    false: then the NumPy code runs."""
    if not USE_COMPILED:
        return None
    if not _COMPILED:
        if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
            return None
        try:
            import numba
        except ImportError:
            return None
        jit = numba.njit(cache=True)
        module = globals()
        # The helpers first: a kernel calls whatever these module names hold when it compiles.
        for name in ("_clip01", "_point_segment", "_segment_distance", "_box_bound"):
            module[name] = jit(module[name])
        module["_primitive_bound"] = jit(module["_primitive_bound"])
        _COMPILED["capsules"] = jit(capsule_bounds_kernel)
    return _COMPILED


class CapsuleBounds:
    r"""The bounds :math:`\ell` ``(B, P)`` of every pair from chain frames (module docstring):
    compiled where numba is installed, else the shapes' ``broad_phase_distance`` and the
    segment distance in array operations.

    Args:
        frames: each element's chain frame ``(E,)``.
        local_a, local_b: its bounding capsule's ends in that frame ``(E, 3)`` [m].
        radii: the capsules' radii ``(E,)`` [m].
        pairs: the checked pairs; obstacles: the scene obstacles their ``second`` indexes.
    """

    def __init__(
        self,
        frames: np.ndarray,
        local_a: FloatArray,
        local_b: FloatArray,
        radii: FloatArray,
        pairs: tuple[CollisionPair, ...],
        obstacles: tuple[SpatialShape, ...],
    ) -> None:
        self._frames = np.ascontiguousarray(frames, dtype=np.int64)
        self._local_a = np.ascontiguousarray(local_a, dtype=float).reshape(-1, 3)
        self._local_b = np.ascontiguousarray(local_b, dtype=float).reshape(-1, 3)
        self._radii = np.ascontiguousarray(radii, dtype=float)
        self._obstacles = obstacles
        self._first = np.array([p.first for p in pairs], dtype=np.int64)
        self._second = np.array([p.second for p in pairs], dtype=np.int64)
        with_obstacle = np.array([p.with_obstacle for p in pairs], dtype=bool)
        self._obstacle_pairs = np.flatnonzero(with_obstacle)
        self._self_pairs = np.flatnonzero(~with_obstacle)
        self._other = np.where(with_obstacle, -1, self._second).astype(np.int64)
        primitives: list[tuple[int, tuple[float, ...]]] = []
        ranges = []
        for obstacle in obstacles:
            own = tuple(obstacle.bounding_primitives())
            ranges.append((len(primitives), len(primitives) + len(own)))
            primitives.extend(own)
        self._codes, self._rows = primitive_table(tuple(primitives))
        self._start = np.zeros(len(pairs), dtype=np.int64)
        self._stop = np.zeros(len(pairs), dtype=np.int64)
        for k in self._obstacle_pairs.tolist():
            self._start[k], self._stop[k] = ranges[int(self._second[k])]
        bare = [o for o, (lo, hi) in enumerate(ranges) if lo == hi]
        self._bare_pairs = self._obstacle_pairs[np.isin(self._second[self._obstacle_pairs], bare)]
        self._bare = np.array(bare, dtype=np.int64)

    def __call__(self, rot: FloatArray, pos: FloatArray) -> FloatArray:
        """Bounds ``(B, P)`` [m] of chain frames ``(B, F, 3, 3)``, ``(B, F, 3)``."""
        compiled = kernels()
        if compiled is None:
            return self.numpy_bounds(rot, pos, np.arange(len(self._obstacles)))
        out = np.empty((rot.shape[0], self._first.size))
        compiled["capsules"](
            np.ascontiguousarray(rot, dtype=float),
            np.ascontiguousarray(pos, dtype=float),
            self._frames,
            self._local_a,
            self._local_b,
            self._radii,
            self._first,
            self._other,
            self._start,
            self._stop,
            self._codes,
            self._rows,
            out,
        )
        if self._bare.size:  # shapes that give no primitives: their NumPy bound
            out[:, self._bare_pairs] = self.numpy_bounds(rot, pos, self._bare)[:, self._bare_pairs]
        return out

    def numpy_bounds(self, rot: FloatArray, pos: FloatArray, obstacles: np.ndarray) -> FloatArray:
        """The bounds in array operations (pairs of obstacles not in ``obstacles``: NaN)."""
        frame_rot, frame_pos = rot[:, self._frames], pos[:, self._frames]
        a = frame_pos + np.einsum("bkij,kj->bki", frame_rot, self._local_a)
        b = frame_pos + np.einsum("bkij,kj->bki", frame_rot, self._local_b)
        bound = np.full((rot.shape[0], self._first.size), np.nan)
        if self._obstacle_pairs.size:
            per_obstacle = np.full((rot.shape[0], a.shape[1], len(self._obstacles)), np.nan)
            for o in obstacles.tolist():
                per_obstacle[..., o] = self._obstacles[o].broad_phase_distance(a, b, self._radii)
            pairs = self._obstacle_pairs
            bound[:, pairs] = per_obstacle[:, self._first[pairs], self._second[pairs]]
        if self._self_pairs.size:
            i, j = self._first[self._self_pairs], self._second[self._self_pairs]
            gap = segment_segment_distance(a[:, i], b[:, i], a[:, j], b[:, j])
            bound[:, self._self_pairs] = gap - self._radii[i] - self._radii[j]
        return bound
