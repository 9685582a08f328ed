r"""A half-space obstacle (floor, wall, table top): ``kind = "halfspace"``, keys ``normal``
(any length, normalised here), ``offset`` [m], ``name``.

Points p with :math:`n \cdot p \le \text{offset}` are inside; the signed distance of a point is
:math:`n \cdot p - \text{offset}`, of a capsule :math:`\min(n \cdot a, n \cdot b) - \text{offset}
- r` (the lower end of its axis), with gradient n at that end.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from redres.core.robot import FloatArray
from redres.scenario.schema import Table
from redres.spatial import broad_phase
from redres.spatial.shapes.base import read_name

DRAWN_HALF_WIDTH_M = 0.5
"""Half the side of the square drawn for a half-space's boundary plane [m]."""


@dataclass(frozen=True)
class HalfspaceObstacle:
    """Points p with ``normal . p <= offset`` (``normal`` a unit vector)."""

    normal: tuple[float, float, float]
    offset: float
    name: str = ""
    kind: ClassVar[str] = "halfspace"

    @classmethod
    def parse(cls, table: Table, folder: Path) -> HalfspaceObstacle:
        table.reject_unknown(("kind", "name", "normal", "offset"))
        n = np.array(table.numbers("normal", length=3))
        norm = float(np.linalg.norm(n))
        if norm < 1e-12:
            raise table.error("normal", "must not be the zero vector", list(n))
        n = n / norm
        unit = (float(n[0]), float(n[1]), float(n[2]))
        return cls(unit, table.number("offset"), read_name(table))

    def capsule_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        n = np.array(self.normal)
        lower = np.minimum(np.asarray(a) @ n, np.asarray(b) @ n)
        return np.asarray(lower - self.offset - radius)

    def broad_phase_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """A cheap lower bound of :meth:`capsule_distance`: here the exact value."""
        return self.capsule_distance(a, b, radius)

    def bounding_primitives(self) -> tuple[tuple[int, tuple[float, ...]], ...]:
        return ((broad_phase.HALFSPACE, (*self.normal, self.offset)),)

    def capsule_contact(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`capsule_distance` and :meth:`capsule_witness` of capsules ``(k, 3)``."""
        x, unit = self.capsule_witness(a, b)
        return self.capsule_distance(a, b, radius), x, unit

    def capsule_witness(self, a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
        n = np.array(self.normal)
        x = np.where(((a @ n) <= (b @ n))[:, None], a, b)
        return x, np.broadcast_to(n, x.shape).copy()

    def coal_geometry(self, exact: bool) -> tuple[Any, FloatArray]:
        from redres.spatial.meshes import import_coal

        coal = import_coal()
        return coal.Halfspace(np.array(self.normal), self.offset), np.eye(4)

    def bounding_sphere(self) -> tuple[FloatArray, float]:
        return np.zeros(3), float("inf")

    def edges(self) -> FloatArray:
        n = np.array(self.normal)
        helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        u = np.cross(n, helper)
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        c = self.offset * n
        h = DRAWN_HALF_WIDTH_M
        corners = [c + h * (su * u + sv * v) for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        return np.array([[corners[k], corners[(k + 1) % 4]] for k in range(4)])
