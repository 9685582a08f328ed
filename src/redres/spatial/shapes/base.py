r"""What a spatial obstacle shape provides, and helpers every shape shares.

Each shape is one module (:mod:`.sphere`, :mod:`.capsule`, :mod:`.box`, :mod:`.cylinder`,
:mod:`.halfspace`, :mod:`.mesh`) with one frozen dataclass that owns

* its scenario keys (:meth:`SpatialShape.parse`, one-line errors naming file, key and value);
* the signed distance of robot capsules ``([a, b], r)`` from it
  (:meth:`SpatialShape.capsule_distance`, batched numpy) and the witness needed for the
  clearance gradient (:meth:`SpatialShape.capsule_witness`: the point
  :math:`x = a + t^*(b - a)` of the capsule axis closest to the shape's core and the unit
  gradient :math:`\hat u` of the core's distance at x, so that
  :math:`\partial d / \partial q = \hat u^\top J(x)` by the envelope theorem), and both at
  once from one evaluation (:meth:`SpatialShape.capsule_contact`, what the solvers' clearance
  Jacobian asks for; compiled for boxes and cylinders, :mod:`.contact`);
* a coal collision object and its placement (:meth:`SpatialShape.coal_geometry`) for the
  collision-geometry clearance and for the verifier;
* a cheap lower bound of the capsule distance (:meth:`SpatialShape.broad_phase_distance`, and
  the same as primitives for the compiled broad phase, :meth:`SpatialShape.bounding_primitives`),
  a bounding sphere, and edges for drawing.

The assemblers (:func:`redres.spatial.obstacles.capsule_clearances`,
:class:`redres.spatial.problem.SpatialProblem`, the collision model) loop over shapes they
know nothing about; the registry is :data:`redres.spatial.shapes.SHAPES`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np

from redres.core.robot import FloatArray
from redres.scenario.schema import Table

AXIS_SAMPLES = 65
GOLDEN_STEPS = 40
"""Golden-section steps: the bracket of width 2/64 shrinks by 0.618^40, below 1e-9."""


class SpatialShape(Protocol):
    """The interface of a 3-D obstacle (module docstring)."""

    kind: ClassVar[str]
    name: str

    @classmethod
    def parse(cls, table: Table, folder: Path) -> SpatialShape:
        """The shape from its ``[[obstacles]]`` table (keys relative to ``folder``)."""
        ...

    def capsule_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """Signed distances ``(..., k)`` [m] of capsules ``a, b (..., k, 3)``, radii ``(k,)``."""
        ...

    def broad_phase_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """A cheap lower bound ``(..., k)`` [m] of :meth:`capsule_distance` (broad phase)."""
        ...

    def bounding_primitives(self) -> tuple[tuple[int, tuple[float, ...]], ...]:
        """The same bound as primitives that each hold the shape, ``(code, numbers)`` of
        :mod:`redres.spatial.broad_phase` (its compiled kernel takes the largest bound)."""
        ...

    def capsule_witness(self, a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Axis points ``x (k, 3)`` closest to the core and unit gradients ``(k, 3)`` there."""
        ...

    def capsule_contact(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`capsule_distance` ``(k,)`` and :meth:`capsule_witness` of capsules
        ``a, b (k, 3)``, radii ``(k,)``, from one evaluation where the shape can share it."""
        ...

    def coal_geometry(self, exact: bool) -> tuple[Any, FloatArray]:
        """A coal collision geometry and its placement ``(4, 4)`` in the base frame."""
        ...

    def bounding_sphere(self) -> tuple[FloatArray, float]:
        """Centre ``(3,)`` and radius [m] of a ball holding the shape (``inf`` if unbounded)."""
        ...

    def edges(self) -> FloatArray:
        """Line segments ``(m, 2, 3)`` [m] that outline the shape, for pictures."""
        ...


def z_to(direction: FloatArray) -> FloatArray:
    """A rotation ``(3, 3)`` taking the z-axis to the unit vector along ``direction``."""
    z = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(z))
    z = np.array([0.0, 0.0, 1.0]) if norm < 1e-300 else z / norm
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def unit_away(x: FloatArray, nearest: FloatArray) -> FloatArray:
    """Unit vectors ``(k, 3)`` from ``nearest`` to ``x`` (zero where they coincide)."""
    direction = x - nearest
    norm = np.linalg.norm(direction, axis=1, keepdims=True)
    return np.where(norm > 0.0, direction / np.where(norm > 0, norm, 1.0), 0.0)


def golden_axis_parameter(gap: Any, a: FloatArray) -> FloatArray:
    """Minimiser ``t* (k,)`` over [0, 1] of a convex ``gap(t (k,)) -> (k,)`` along segments.

    Bracketed on a 65-point grid, then refined by golden-section search (width below 1e-9).
    """
    grid = np.linspace(0.0, 1.0, AXIS_SAMPLES)
    coarse = np.stack([gap(np.full(a.shape[0], g)) for g in grid], axis=1)
    best = np.argmin(coarse, axis=1)
    lo = grid[np.maximum(best - 1, 0)]
    hi = grid[np.minimum(best + 1, grid.size - 1)]
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(GOLDEN_STEPS):
        x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        left = gap(x1) <= gap(x2)
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
    return np.asarray(0.5 * (lo + hi), dtype=float)


def pose_matrix(rotation: FloatArray, position: FloatArray) -> FloatArray:
    """The 4x4 homogeneous transform of a rotation ``(3, 3)`` and a position ``(3,)``."""
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = position
    return pose


def read_name(table: Table) -> str:
    """The obstacle's ``name`` (default: its key, e.g. ``obstacles[2]``)."""
    return table.string("name", default=table.prefix)


def read_quaternion(table: Table, name: str) -> tuple[float, float, float, float]:
    """A unit quaternion ``(w, x, y, z)`` (default identity), normalised."""
    if not table.has(name):
        return (1.0, 0.0, 0.0, 0.0)
    quat = np.array(table.numbers(name, length=4))
    norm = float(np.linalg.norm(quat))
    if norm < 1e-9:
        raise table.error(name, "quaternion (w, x, y, z) must not be zero", list(quat))
    w, x, y, z = (float(v) for v in quat / norm)
    return (w, x, y, z)


def read_point(table: Table, name: str) -> tuple[float, float, float]:
    v = table.numbers(name, length=3)
    return (v[0], v[1], v[2])


def box_edges(center: FloatArray, rotation: FloatArray, half: FloatArray) -> FloatArray:
    """The 12 edges ``(12, 2, 3)`` of an oriented box."""
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    corners = center + (signs * half) @ rotation.T
    pairs = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    return np.array([[corners[i], corners[j]] for i, j in pairs])


def circle_edges(center: FloatArray, u: FloatArray, v: FloatArray, radius: float) -> FloatArray:
    """A circle of 24 segments ``(24, 2, 3)`` in the plane spanned by unit u, v."""
    angle = np.linspace(0.0, 2.0 * np.pi, 25)
    ring = center + radius * (np.cos(angle)[:, None] * u + np.sin(angle)[:, None] * v)
    return np.stack([ring[:-1], ring[1:]], axis=1)
