"""A ball obstacle: ``kind = "sphere"``, keys ``center`` [m], ``radius`` [m], ``name``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from redres.core.robot import FloatArray
from redres.scenario.schema import Table
from redres.spatial import broad_phase
from redres.spatial.distances import capsule_sphere_distance
from redres.spatial.shapes.base import circle_edges, pose_matrix, read_name, read_point, unit_away


@dataclass(frozen=True)
class SphereObstacle:
    """A ball of ``radius`` [m] around ``center`` [m]."""

    center: tuple[float, float, float]
    radius: float
    name: str = ""
    kind: ClassVar[str] = "sphere"

    @classmethod
    def parse(cls, table: Table, folder: Path) -> SphereObstacle:
        table.reject_unknown(("kind", "name", "center", "radius"))
        return cls(read_point(table, "center"), table.number("radius", above=0.0), read_name(table))

    def capsule_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """:math:`d([a, b], c) - r - R`."""
        return capsule_sphere_distance(a, b, radius, np.array(self.center), self.radius)

    def broad_phase_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """A cheap lower bound of :meth:`capsule_distance`: here the exact value."""
        return self.capsule_distance(a, b, radius)

    def bounding_primitives(self) -> tuple[tuple[int, tuple[float, ...]], ...]:
        return ((broad_phase.CAPSULE, (*self.center, *self.center, self.radius)),)

    def capsule_contact(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`capsule_distance` and :meth:`capsule_witness` of capsules ``(k, 3)``."""
        x, unit = self.capsule_witness(a, b)
        return self.capsule_distance(a, b, radius), x, unit

    def capsule_witness(self, a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
        r""":math:`t^* = \mathrm{clip}((c - a)\cdot(b - a)/\|b - a\|^2, 0, 1)`, away from c."""
        ab = b - a
        length2 = np.sum(ab * ab, axis=1)
        to_center = np.array(self.center) - a
        t = np.sum(to_center * ab, axis=1) / np.where(length2 > 1e-300, length2, 1.0)
        t = np.asarray(np.clip(t, 0.0, 1.0), dtype=float)
        x = a + t[:, None] * ab
        return x, unit_away(x, np.broadcast_to(np.array(self.center), x.shape))

    def coal_geometry(self, exact: bool) -> tuple[Any, FloatArray]:
        from redres.spatial.meshes import import_coal

        coal = import_coal()
        return coal.Sphere(self.radius), pose_matrix(np.eye(3), np.array(self.center))

    def bounding_sphere(self) -> tuple[FloatArray, float]:
        return np.array(self.center), self.radius

    def edges(self) -> FloatArray:
        c, e = np.array(self.center), np.eye(3)
        rings = [circle_edges(c, e[i], e[(i + 1) % 3], self.radius) for i in range(3)]
        return np.concatenate(rings)
