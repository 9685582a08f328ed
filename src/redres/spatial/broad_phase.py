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

:func:`~redres.spatial.broad_phase_kernels.capsule_bounds_kernel` computes them in one
compiled loop over configurations and pairs (numba, the ``fast`` extra); the NumPy path of
:meth:`~redres.spatial.collision_model.CollisionModel.lower_bounds` (the shapes'
``broad_phase_distance``) is a few dozen array operations on ``(B, pairs, 3)`` arrays. Both give
the same values to rounding (the tests hold them within 1e-12); either is only a filter, since a
pair's clearance is :math:`\min(d, d_0 + m)` however the pairs below the cap are found.

The pairs the capsules leave open get a second bound from the points whose hull holds each
element (:meth:`CapsuleBounds.tighter`,
:func:`~redres.spatial.broad_phase_kernels.point_bounds_kernel`). :func:`kernels` compiles on
the first call (or loads numba's cache), so importing this module never imports numba.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from redres.core import compiled
from redres.core.robot import FloatArray
from redres.spatial import broad_phase_kernels
from redres.spatial.broad_phase_kernels import BOX, CAPSULE, HALFSPACE, ROW
from redres.spatial.distances import segment_segment_distance

if TYPE_CHECKING:  # the shapes import this module's primitive codes
    from redres.spatial.collision_pairs import CollisionPair
    from redres.spatial.shapes.base import SpatialShape

__all__ = ["BOX", "CAPSULE", "HALFSPACE", "ROW", "CapsuleBounds", "hull_points", "kernels"]

_COMPILED: dict[str, Any] = {}
USE_COMPILED = True
"""Use the compiled kernels where numba is installed (false: the NumPy code, for tests)."""


def primitive_table(
    primitives: tuple[tuple[int, tuple[float, ...]], ...],
) -> tuple[np.ndarray, FloatArray]:
    """Codes ``(M,)`` and rows ``(M, ROW)`` of ``(code, numbers)`` primitives."""
    codes = np.array([code for code, _ in primitives], dtype=np.int64)
    rows = np.zeros((len(primitives), ROW))
    for m, (_, numbers) in enumerate(primitives):
        rows[m, : len(numbers)] = numbers
    return codes, rows


def hull_points(points: FloatArray) -> FloatArray:
    """The vertices of the convex hull of ``points`` ``(m, 3)`` (all of them when qhull
    cannot build one: flat or too few points): the same support, fewer points to scan."""
    from scipy.spatial import ConvexHull, QhullError

    points = np.asarray(points, dtype=float).reshape(-1, 3)
    try:
        return np.asarray(points[ConvexHull(points).vertices])
    except (QhullError, ValueError):
        return points


def kernels() -> dict[str, Any] | None:
    """The numba-compiled kernel (compiled, or loaded from numba's cache, on the first call),
    or ``None`` without numba, under ``NUMBA_DISABLE_JIT=1`` or with :data:`USE_COMPILED`
    false: then the NumPy code runs."""
    if not USE_COMPILED:
        return None
    if not _COMPILED:
        if not compiled.COMPILED:
            return None
        helpers = (
            "_clip01",
            "_point_segment",
            "_segment_closest",
            "_segment_distance",
            "_box_bound",
            "_support",
            "_primitive_support_bound",
            "_primitive_bound",
        )
        kernel_names = {"capsules": "capsule_bounds_kernel", "points": "point_bounds_kernel"}
        namespace = vars(broad_phase_kernels)
        _COMPILED.update(compiled.compile_in_namespace(namespace, helpers, kernel_names))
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
            # A shape of another package may have none: its pairs take its NumPy bound.
            give = getattr(obstacle, "bounding_primitives", None)
            own = tuple(give()) if give is not None else ()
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

    def hold_points(self, points: tuple[FloatArray, ...]) -> None:
        """Give each element points ``(m_e, 3)`` in its chain frame whose hull holds it (its
        hull's vertices), for :meth:`tighter`."""
        if not points:
            return
        counts = np.array([len(p) for p in points], dtype=np.int64)
        self._point_stop = np.cumsum(counts)
        self._point_start = self._point_stop - counts
        self._points = np.ascontiguousarray(np.concatenate(points).reshape(-1, 3), dtype=float)

    def tighter(
        self, rot: FloatArray, pos: FloatArray, configurations: np.ndarray, pairs: np.ndarray
    ) -> FloatArray:
        r"""Second bounds ``(m,)`` [m] of the pairs ``pairs`` at configurations
        ``configurations`` (indices into the frames ``rot``, ``pos``), from the points that
        hold the elements (:meth:`hold_points`): for any unit u the sets A, B are at least
        :math:`\min_B u \cdot x - \max_A u \cdot x` apart, and u is taken along the line
        joining the elements' capsule axes (a box's axes, a half-space's normal), where the
        capsules are loosest. Bounds where positive (caps are); without numba, or without
        points, ``-inf`` (no pair is dropped)."""
        compiled = kernels()
        out = np.full(len(pairs), -np.inf)
        if compiled is None or not hasattr(self, "_points") or not len(pairs):
            return out
        compiled["points"](
            np.ascontiguousarray(rot, dtype=float),
            np.ascontiguousarray(pos, dtype=float),
            self._frames,
            self._local_a,
            self._local_b,
            self._first,
            self._other,
            self._start,
            self._stop,
            self._codes,
            self._rows,
            self._point_start,
            self._point_stop,
            self._points,
            np.ascontiguousarray(configurations, dtype=np.int64),
            np.ascontiguousarray(pairs, dtype=np.int64),
            out,
        )
        return out
