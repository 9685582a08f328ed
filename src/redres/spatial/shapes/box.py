"""An oriented box obstacle: ``kind = "box"``, keys ``center``, ``size`` [m], ``orientation``
(unit quaternion w, x, y, z; default identity), ``name``."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from redres.core.robot import FloatArray
from redres.scenario.schema import Table
from redres.spatial import broad_phase
from redres.spatial.distances import box_sdf_gradient, segment_box_contact
from redres.spatial.rotations import quaternion_to_matrix
from redres.spatial.shapes import contact
from redres.spatial.shapes.base import (
    box_edges,
    pose_matrix,
    read_name,
    read_point,
    read_quaternion,
)


@dataclass(frozen=True)
class BoxObstacle:
    """A box of edge lengths ``size`` [m] centred at ``center``, turned by ``orientation``.

    ``orientation`` is a unit quaternion ``(w, x, y, z)`` from the box frame to the world;
    the identity gives an axis-aligned box.
    """

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    orientation: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    name: str = ""
    kind: ClassVar[str] = "box"

    @classmethod
    def parse(cls, table: Table, folder: Path) -> BoxObstacle:
        table.reject_unknown(("kind", "name", "center", "size", "orientation"))
        center = read_point(table, "center")
        size = table.numbers("size", length=3, above=0.0)
        orientation = read_quaternion(table, "orientation")
        return cls(center, (size[0], size[1], size[2]), orientation, read_name(table))

    @cached_property
    def rotation(self) -> FloatArray:
        """Shape frame to base frame ``(3, 3)`` (computed once: every distance needs it)."""
        return quaternion_to_matrix(np.array(self.orientation))

    @cached_property
    def _center_half(self) -> tuple[FloatArray, FloatArray]:
        return np.array(self.center), 0.5 * np.array(self.size)

    def capsule_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """Smallest box signed distance along the segment minus r (exact, see distances)."""
        value, _, _, lead = self._contact(a, b, radius)
        return value.reshape(lead)

    def capsule_contact(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Distances ``(k,)`` [m], axis witnesses ``(k, 3)`` and unit gradients ``(k, 3)`` of
        capsules ``a, b (k, 3)`` from one evaluation (:mod:`.contact`)."""
        value, point, unit, _ = self._contact(a, b, radius)
        return value, point, unit

    def _contact(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, tuple[int, ...]]:
        flat_a, flat_b, r, lead = contact.flat_capsules(a, b, radius)
        center, half = self._center_half
        compiled = contact.kernels()
        if compiled is not None:
            m = flat_a.shape[0]
            value, point, unit = np.empty(m), np.empty((m, 3)), np.empty((m, 3))
            compiled["box"](flat_a, flat_b, center, self.rotation, half, r, value, point, unit)
            return value, point, unit, lead
        local_a = contact.to_frame(flat_a, center, self.rotation)
        local_b = contact.to_frame(flat_b, center, self.rotation)
        sdf, t = segment_box_contact(local_a, local_b, half)
        gradient = box_sdf_gradient(local_a + t[:, None] * (local_b - local_a), half)
        point = flat_a + t[:, None] * (flat_b - flat_a)
        return sdf - r, point, contact.from_frame(gradient, self.rotation), lead

    def nearest_core_points(self, x: FloatArray) -> FloatArray:
        """Nearest points ``(k, 3)`` of the solid box to points x (x itself inside)."""
        rot, center = self.rotation, np.array(self.center)
        local = (x - center) @ rot
        half = 0.5 * np.array(self.size)
        return center + np.clip(local, -half, half) @ rot.T

    def broad_phase_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        r"""A cheap lower bound of :meth:`capsule_distance` (separating axes): along each box
        axis :math:`e_i` the segment's interval :math:`[\min, \max](e_i \cdot (x - c))` and the
        box's :math:`[-h_i, h_i]` are at least their gap apart, so
        :math:`d \ge \max_i \mathrm{gap}_i - r` (and :math:`-\min_i h_i - r` inside)."""
        rot, center = self.rotation, np.array(self.center)
        half = 0.5 * np.array(self.size)
        pa = (np.asarray(a) - center) @ rot
        pb = (np.asarray(b) - center) @ rot
        gap = np.maximum(np.minimum(pa, pb) - half, -np.maximum(pa, pb) - half)
        bound = np.maximum(np.max(gap, axis=-1), -float(np.min(half)))
        return np.asarray(bound - radius)

    def bounding_primitives(self) -> tuple[tuple[int, tuple[float, ...]], ...]:
        center, half = self._center_half
        numbers = (*center.tolist(), *self.rotation.reshape(-1).tolist(), *half.tolist())
        return ((broad_phase.BOX, numbers),)

    def capsule_witness(self, a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
        _, point, unit = self.capsule_contact(a, b, np.zeros(np.shape(a)[0]))
        return point, unit

    def coal_geometry(self, exact: bool) -> tuple[Any, FloatArray]:
        from redres.spatial.meshes import import_coal

        coal = import_coal()
        geometry = coal.Box(*(float(s) for s in self.size))
        return geometry, pose_matrix(self.rotation, np.array(self.center))

    def bounding_sphere(self) -> tuple[FloatArray, float]:
        return np.array(self.center), 0.5 * float(np.linalg.norm(self.size))

    def edges(self) -> FloatArray:
        return box_edges(np.array(self.center), self.rotation, 0.5 * np.array(self.size))
