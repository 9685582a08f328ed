"""A capsule obstacle: ``kind = "capsule"``, keys ``start``, ``end``, ``radius`` [m], ``name``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from redres.core.robot import FloatArray
from redres.scenario.schema import Table
from redres.spatial import broad_phase
from redres.spatial.distances import capsule_capsule_distance, segment_segment_closest
from redres.spatial.shapes.base import (
    circle_edges,
    pose_matrix,
    read_name,
    read_point,
    unit_away,
    z_to,
)


@dataclass(frozen=True)
class CapsuleObstacle:
    """Points within ``radius`` [m] of the segment ``start``–``end`` [m]."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float
    name: str = ""
    kind: ClassVar[str] = "capsule"

    @classmethod
    def parse(cls, table: Table, folder: Path) -> CapsuleObstacle:
        table.reject_unknown(("kind", "name", "start", "end", "radius"))
        return cls(
            read_point(table, "start"),
            read_point(table, "end"),
            table.number("radius", above=0.0),
            read_name(table),
        )

    def capsule_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """:math:`d([a, b], [s, e]) - r - R`."""
        return capsule_capsule_distance(
            a, b, radius, np.array(self.start), np.array(self.end), self.radius
        )

    def capsule_contact(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Distances ``(k,)`` [m], axis witnesses ``(k, 3)`` and unit gradients ``(k, 3)`` of
        capsules ``a, b (k, 3)``: the value of :meth:`capsule_distance`, the closest points of
        the two axes (closed form), the gradient from the obstacle's axis point to the robot's
        (zero where they meet)."""
        s, e = np.array(self.start), np.array(self.end)
        s_robot, t_obstacle = segment_segment_closest(a, b, s, e)
        x = a + s_robot[:, None] * (b - a)
        y = s + t_obstacle[:, None] * (e - s)
        return self.capsule_distance(a, b, radius), x, unit_away(x, y)

    def broad_phase_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """A cheap lower bound of :meth:`capsule_distance`: here the exact value."""
        return self.capsule_distance(a, b, radius)

    def bounding_primitives(self) -> tuple[tuple[int, tuple[float, ...]], ...]:
        return ((broad_phase.CAPSULE, (*self.start, *self.end, self.radius)),)

    def capsule_witness(self, a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
        _, point, unit = self.capsule_contact(a, b, np.zeros(np.shape(a)[0]))
        return point, unit

    def coal_geometry(self, exact: bool) -> tuple[Any, FloatArray]:
        from redres.spatial.meshes import import_coal

        coal = import_coal()
        s, e = np.array(self.start), np.array(self.end)
        geometry = coal.Capsule(self.radius, float(np.linalg.norm(e - s)))
        return geometry, pose_matrix(z_to(e - s), 0.5 * (s + e))

    def bounding_sphere(self) -> tuple[FloatArray, float]:
        s, e = np.array(self.start), np.array(self.end)
        return 0.5 * (s + e), 0.5 * float(np.linalg.norm(e - s)) + self.radius

    def edges(self) -> FloatArray:
        s, e = np.array(self.start), np.array(self.end)
        rot = z_to(e - s)
        rings = [circle_edges(p, rot[:, 0], rot[:, 1], self.radius) for p in (s, e)]
        return np.concatenate(rings + [np.array([[s, e]])])
