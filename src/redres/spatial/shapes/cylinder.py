r"""A solid cylinder obstacle: ``kind = "cylinder"``, keys ``center`` [m], ``radius`` [m],
``length`` [m] (along the cylinder's z-axis), ``orientation`` (unit quaternion w, x, y, z from
the cylinder frame to the base frame; default identity, axis along z), ``name``.

In its own frame the cylinder is :math:`\rho = \sqrt{x^2 + y^2} \le R`, :math:`|z| \le h`
(:math:`h` half the length); its signed distance function is
:math:`\mathrm{sdf}(x) = \|(\max(\rho - R, 0), \max(|z| - h, 0))\|
+ \min(\max(\rho - R, |z| - h), 0)`,
convex, so along a capsule axis :math:`\min_t \mathrm{sdf}(a + t(b - a)) - r` is found by a
bracketing grid and golden-section search (:mod:`.contact`: compiled with numba, NumPy
without), which also gives the witness; the nearest point of the solid clamps
:math:`\rho` to R and z to [-h, h].
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from redres.core.robot import FloatArray
from redres.scenario.schema import Table
from redres.spatial import broad_phase
from redres.spatial.distances import capsule_capsule_distance, to_box_frame
from redres.spatial.rotations import quaternion_to_matrix
from redres.spatial.shapes import contact
from redres.spatial.shapes.base import (
    circle_edges,
    golden_axis_parameter,
    pose_matrix,
    read_name,
    read_point,
    read_quaternion,
)


@dataclass(frozen=True)
class CylinderObstacle:
    """A solid cylinder of ``radius`` and ``length`` [m] centred at ``center`` (docstring)."""

    center: tuple[float, float, float]
    radius: float
    length: float
    orientation: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    name: str = ""
    kind: ClassVar[str] = "cylinder"

    @classmethod
    def parse(cls, table: Table, folder: Path) -> CylinderObstacle:
        table.reject_unknown(("kind", "name", "center", "radius", "length", "orientation"))
        return cls(
            read_point(table, "center"),
            table.number("radius", above=0.0),
            table.number("length", above=0.0),
            read_quaternion(table, "orientation"),
            read_name(table),
        )

    @cached_property
    def rotation(self) -> FloatArray:
        """Shape frame to base frame ``(3, 3)`` (computed once: every distance needs it)."""
        return quaternion_to_matrix(np.array(self.orientation))

    def sdf(self, x: FloatArray) -> FloatArray:
        """Signed distance ``(...,)`` [m] of world points ``x (..., 3)`` (module docstring)."""
        return self.local_sdf(to_box_frame(x, np.array(self.center), self.rotation))

    def nearest_core_points(self, x: FloatArray) -> FloatArray:
        """Nearest points ``(k, 3)`` of the solid cylinder to points x (x itself inside)."""
        rot, center = self.rotation, np.array(self.center)
        local = (x - center) @ rot
        rho = np.hypot(local[:, 0], local[:, 1])
        shrink = np.where(rho > self.radius, self.radius / np.where(rho > 0, rho, 1.0), 1.0)
        half = 0.5 * self.length
        clamped = np.stack(
            [local[:, 0] * shrink, local[:, 1] * shrink, np.clip(local[:, 2], -half, half)], axis=1
        )
        return np.asarray(center + clamped @ rot.T)

    def capsule_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        r""":math:`\min_t \mathrm{sdf}(a + t(b - a)) - r` per capsule, any leading dimensions."""
        value, _, _, lead = self._contact(a, b, radius)
        return value.reshape(lead)

    def capsule_contact(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Distances ``(k,)`` [m], axis witnesses ``(k, 3)`` and unit sdf gradients ``(k, 3)``
        of capsules ``a, b (k, 3)`` from one search (:mod:`.contact`)."""
        value, point, unit, _ = self._contact(a, b, radius)
        return value, point, unit

    def _contact(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, tuple[int, ...]]:
        flat_a, flat_b, r, lead = contact.flat_capsules(a, b, radius)
        center, rot = np.array(self.center), self.rotation
        compiled = contact.kernels()
        if compiled is not None:
            m = flat_a.shape[0]
            value, point, unit = np.empty(m), np.empty((m, 3)), np.empty((m, 3))
            compiled["cylinder"](
                flat_a, flat_b, center, rot, self.radius, 0.5 * self.length, r, value, point, unit
            )
            return value, point, unit, lead
        local_a = contact.to_frame(flat_a, center, rot)
        d = contact.to_frame(flat_b, center, rot) - local_a

        def sdf_at(t: FloatArray) -> FloatArray:
            return self.local_sdf(local_a + t[:, None] * d)

        t = golden_axis_parameter(sdf_at, flat_a)
        searched, start, end = sdf_at(t), sdf_at(np.zeros(t.size)), sdf_at(np.ones(t.size))
        at_end = np.minimum(start, end) < searched
        t = np.where(at_end, np.where(start <= end, 0.0, 1.0), t)
        best = np.minimum(searched, np.minimum(start, end))
        gradient = self.local_sdf_gradient(local_a + t[:, None] * d)
        point = flat_a + t[:, None] * (flat_b - flat_a)
        return best - r, point, contact.from_frame(gradient, rot), lead

    def local_sdf(self, local: FloatArray) -> FloatArray:
        """Signed distance ``(...,)`` [m] of points ``(..., 3)`` in the cylinder's frame."""
        dr = np.hypot(local[..., 0], local[..., 1]) - self.radius
        dz = np.abs(local[..., 2]) - 0.5 * self.length
        outside = np.hypot(np.maximum(dr, 0.0), np.maximum(dz, 0.0))
        return np.asarray(outside + np.minimum(np.maximum(dr, dz), 0.0))

    def local_sdf_gradient(self, local: FloatArray) -> FloatArray:
        """Unit gradient ``(k, 3)`` of the sdf at points ``(k, 3)`` of the cylinder's frame:
        outside, away from the nearest point of the solid; inside, radial (nearer the mantle)
        or axial (nearer an end disc)."""
        rho = np.hypot(local[:, 0], local[:, 1])
        dr = rho - self.radius
        dz = np.abs(local[:, 2]) - 0.5 * self.length
        safe = np.where(rho > 0.0, rho, 1.0)
        radial_x = np.where(rho > 0.0, local[:, 0] / safe, 1.0)
        radial_y = np.where(rho > 0.0, local[:, 1] / safe, 0.0)
        axial = np.where(local[:, 2] < 0.0, -1.0, 1.0)
        pr, pz = np.maximum(dr, 0.0), np.maximum(dz, 0.0)
        outside = (dr > 0.0) | (dz > 0.0)
        n = np.where(outside, np.hypot(pr, pz), 1.0)
        wr = np.where(outside, pr / n, (dr > dz).astype(float))
        wz = np.where(outside, pz / n, (dr <= dz).astype(float))
        return np.stack([wr * radial_x, wr * radial_y, wz * axial], axis=1)

    def broad_phase_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """A lower bound of :meth:`capsule_distance`: the distance from the capsule around the
        axis (radius R, same length), which holds the cylinder."""
        axis = 0.5 * self.length * self.rotation[:, 2]
        c = np.array(self.center)
        return capsule_capsule_distance(a, b, radius, c - axis, c + axis, self.radius)

    def bounding_primitives(self) -> tuple[tuple[int, tuple[float, ...]], ...]:
        axis = 0.5 * self.length * self.rotation[:, 2]
        c = np.array(self.center)
        ends = (*(c - axis).tolist(), *(c + axis).tolist())
        return ((broad_phase.CAPSULE, (*ends, self.radius)),)

    def capsule_witness(self, a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
        _, point, unit = self.capsule_contact(a, b, np.zeros(np.shape(a)[0]))
        return point, unit

    def coal_geometry(self, exact: bool) -> tuple[Any, FloatArray]:
        from redres.spatial.meshes import import_coal

        coal = import_coal()
        geometry = coal.Cylinder(self.radius, self.length)
        return geometry, pose_matrix(self.rotation, np.array(self.center))

    def bounding_sphere(self) -> tuple[FloatArray, float]:
        return np.array(self.center), float(np.hypot(self.radius, 0.5 * self.length))

    def edges(self) -> FloatArray:
        rot, c = self.rotation, np.array(self.center)
        axis = 0.5 * self.length * rot[:, 2]
        rings = [circle_edges(c + s * axis, rot[:, 0], rot[:, 1], self.radius) for s in (-1, 1)]
        angle = np.linspace(0.0, 2.0 * np.pi, 5)[:-1]
        spokes = c + self.radius * (
            np.cos(angle)[:, None] * rot[:, 0] + np.sin(angle)[:, None] * rot[:, 1]
        )
        sides = np.stack([spokes - axis, spokes + axis], axis=1)
        return np.concatenate(rings + [sides])
