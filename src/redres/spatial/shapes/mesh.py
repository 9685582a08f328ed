r"""A mesh obstacle (fixture, workpiece) from an STL/OBJ/DAE file: ``kind = "mesh"``, keys
``file`` (relative to the scenario file) or ``package`` (``python.package:path/in/it.stl``, a
file shipped in an installed package), ``position`` [m], ``orientation`` (unit quaternion
w, x, y, z, default identity), ``scale`` (per axis, default 1), ``name``.

The file is read when the scenario is loaded (a missing file or one that is no mesh is a
one-line error naming it). For robot capsules the solver uses the mesh's convex hull, which
contains the mesh, so :math:`d_{hull} \le d_{mesh}` (conservative); the collision geometry and
the verifier choose hull or exact triangles (:meth:`MeshObstacle.coal_geometry`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from redres.core.robot import FloatArray
from redres.scenario.package_data import PackageDataError, package_file
from redres.scenario.schema import Table
from redres.spatial import broad_phase
from redres.spatial.distances import capsule_sphere_distance
from redres.spatial.meshes import MeshError, bvh_model, capsule_distances, convex_hull, load_mesh
from redres.spatial.rotations import quaternion_to_matrix
from redres.spatial.shapes.base import pose_matrix, read_name, read_point, read_quaternion
from redres.spatial.shapes.box import BoxObstacle


def mesh_path(table: Table, folder: Path) -> tuple[str, Path]:
    """The key used (``file`` or ``package``) and the mesh file it names."""
    if table.has("file") == table.has("package"):
        raise table.error("file", "give exactly one of 'file' (a path) or 'package' (a resource)")
    if table.has("file"):
        name = table.string("file")
        return "file", (Path(name) if Path(name).is_absolute() else folder / name).resolve()
    value = table.string("package")
    try:  # found without importing the package: a scenario file runs no code
        return "package", package_file(value)
    except PackageDataError as error:
        raise table.error("package", str(error), value) from None


@dataclass(frozen=True, eq=False)
class MeshObstacle:
    """A triangle mesh placed at ``position`` / ``orientation``, scaled per axis by ``scale``.

    Attributes:
        file: absolute path of the mesh file.
        vertices: scaled vertices in the mesh frame ``(v, 3)`` [m]; faces ``(f, 3)``.
    """

    file: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    scale: tuple[float, float, float]
    vertices: FloatArray = field(repr=False)
    faces: np.ndarray = field(repr=False)
    name: str = ""
    kind: ClassVar[str] = "mesh"

    @classmethod
    def parse(cls, table: Table, folder: Path) -> MeshObstacle:
        table.reject_unknown(
            ("kind", "name", "file", "package", "position", "orientation", "scale")
        )
        key, path = mesh_path(table, folder)
        name = table.string(key)
        scale = table.numbers("scale", [1.0, 1.0, 1.0], length=3, above=0.0)
        try:
            vertices, faces = load_mesh(path, np.array(scale))
        except MeshError as error:
            raise table.error(key, str(error), name) from None
        return cls(
            file=str(path),
            position=read_point(table, "position"),
            orientation=read_quaternion(table, "orientation"),
            scale=(scale[0], scale[1], scale[2]),
            vertices=vertices,
            faces=faces,
            name=read_name(table),
        )

    @property
    def pose(self) -> FloatArray:
        """Mesh frame to base frame ``(4, 4)``."""
        rotation = quaternion_to_matrix(np.array(self.orientation))
        return pose_matrix(rotation, np.array(self.position))

    def world_vertices(self) -> FloatArray:
        pose = self.pose
        return np.asarray(self.vertices @ pose[:3, :3].T + pose[:3, 3])

    def _hull(self) -> Any:
        cached = self.__dict__.get("_hull_geometry")
        if cached is None:
            cached = convex_hull(self.vertices, self.faces)
            object.__setattr__(self, "_hull_geometry", cached)
        return cached

    def coal_geometry(self, exact: bool) -> tuple[Any, FloatArray]:
        geometry = bvh_model(self.vertices, self.faces) if exact else self._hull()
        return geometry, self.pose

    def _capsule_queries(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """coal's distances of capsules ``(k, 3)`` from the hull and their witness points."""
        return capsule_distances(self._hull(), self.pose, a, b, radius)

    def capsule_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """Signed distance from the convex hull (coal GJK/EPA), one coal call per capsule."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        shape = np.broadcast_shapes(a.shape, b.shape)
        flat_a = np.broadcast_to(a, shape).reshape(-1, 3)
        flat_b = np.broadcast_to(b, shape).reshape(-1, 3)
        r = np.broadcast_to(np.asarray(radius, dtype=float), shape[:-1]).reshape(-1)
        return self._capsule_queries(flat_a, flat_b, r)[0].reshape(shape[:-1])

    def broad_phase_distance(self, a: FloatArray, b: FloatArray, radius: FloatArray) -> FloatArray:
        """A lower bound of :meth:`capsule_distance`: the larger of the distances from the
        mesh's bounding ball and from its box (both hold the hull, so both are bounds; the box
        is the tighter one for flat or ring-shaped meshes, the ball for round ones)."""
        center, ball = self.bounding_sphere()
        round_bound = capsule_sphere_distance(a, b, radius, center, ball)
        return np.maximum(round_bound, self.bounding_box().broad_phase_distance(a, b, radius))

    def bounding_primitives(self) -> tuple[tuple[int, tuple[float, ...]], ...]:
        center, ball = self.bounding_sphere()
        ends = (*center.tolist(), *center.tolist())
        return ((broad_phase.CAPSULE, (*ends, ball)), *self.bounding_box().bounding_primitives())

    def bounding_box(self) -> BoxObstacle:
        """The box of the vertices in the mesh frame, placed as the mesh is."""
        cached = self.__dict__.get("_box")
        if cached is None:
            lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
            pose = self.pose
            center = pose[:3, :3] @ (0.5 * (lo + hi)) + pose[:3, 3]
            size = np.maximum(hi - lo, 1e-12)  # a flat mesh: a box of (almost) no thickness
            cached = BoxObstacle(
                (float(center[0]), float(center[1]), float(center[2])),
                (float(size[0]), float(size[1]), float(size[2])),
                self.orientation,
                self.name,
            )
            object.__setattr__(self, "_box", cached)
        return cached

    def capsule_contact(
        self, a: FloatArray, b: FloatArray, radius: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        r""":meth:`capsule_distance` and :meth:`capsule_witness` of capsules ``(k, 3)`` from one
        coal query each where they are apart: coal's witness :math:`p_1` on the capsule's
        surface, :math:`\hat u = (p_1 - p_2)/\|p_1 - p_2\|` and the axis point
        :math:`x = p_1 + r\,\hat u`; a capsule that overlaps the hull takes the axis witness
        of a second, zero-radius query, as :meth:`capsule_witness`."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        r = np.broadcast_to(np.asarray(radius, dtype=float), (a.shape[0],))
        values, p1, p2 = self._capsule_queries(a, b, r)
        gap = p1 - p2
        norm = np.linalg.norm(gap, axis=1)
        apart = (values > 1e-9) & (norm > 1e-12)
        units = gap / np.where(apart, norm, 1.0)[:, None]
        points = p1 + r[:, None] * units
        if not np.all(apart):
            x, unit = self.capsule_witness(a[~apart], b[~apart])
            points[~apart], units[~apart] = x, unit
        return values, points, units

    def capsule_witness(self, a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
        r"""Axis point :math:`x = p_1 + r\,\hat u` and :math:`\hat u = (p_1 - p_2)/\|p_1 - p_2\|`
        from coal's witness points, with a zero-radius capsule (so p_1 lies on the axis)."""
        a = np.asarray(a, dtype=float).reshape(-1, 3)
        b = np.asarray(b, dtype=float).reshape(-1, 3)
        distance, p1, p2 = self._capsule_queries(a, b, np.zeros(a.shape[0]))
        gap = p1 - p2
        norm = np.linalg.norm(gap, axis=1)
        scale = np.where(norm > 1e-12, np.sign(distance) / np.where(norm > 1e-12, norm, 1.0), 0.0)
        return p1, gap * scale[:, None]

    def bounding_sphere(self) -> tuple[FloatArray, float]:
        cached = self.__dict__.get("_ball")
        if cached is not None:
            return cached
        world = self.world_vertices()
        lo, hi = world.min(axis=0), world.max(axis=0)
        center = 0.5 * (lo + hi)
        ball = (center, float(np.max(np.linalg.norm(world - center, axis=1))))
        object.__setattr__(self, "_ball", ball)
        return ball

    def edges(self) -> FloatArray:
        world = self.world_vertices()
        tri = world[self.faces]
        return np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
