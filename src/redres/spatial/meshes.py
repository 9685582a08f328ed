"""Triangle meshes for collision: loading STL/OBJ/DAE files and building coal objects.

The ``collision`` extra (pin, coal, trimesh) is imported lazily; a missing one raises
:class:`~redres.errors.MissingExtraError` naming the extra. A file that is missing or holds no
triangles is a :class:`MeshError` naming the file. Convex hulls come from coal
(``BVHModel.buildConvexHull``, qhull), so their distances are conservative: a hull contains its
mesh, hence ``d(hull) <= d(mesh)``.
"""

from __future__ import annotations

import os
import warnings
from typing import Any

import numpy as np

from redres.core.limits import check_cap, file_size_problem
from redres.core.robot import FloatArray
from redres.errors import MissingExtraError, RedresError


class MeshError(RedresError):
    """A mesh file cannot be read or holds no triangles."""


def import_coal() -> Any:
    """The ``coal`` module, or :class:`MissingExtraError` naming the ``collision`` extra."""
    try:
        import coal
    except ImportError:
        raise MissingExtraError("coal", "collision", "collision geometry") from None
    return coal


def import_trimesh() -> Any:
    """The ``trimesh`` module, or :class:`MissingExtraError` naming the ``collision`` extra."""
    try:
        import trimesh
    except ImportError:
        raise MissingExtraError("trimesh", "collision", "mesh files") from None
    return trimesh


def load_mesh(
    path: str | os.PathLike[str], scale: FloatArray | None = None
) -> tuple[FloatArray, np.ndarray]:
    """Vertices ``(v, 3)`` [m] (times ``scale`` per axis) and triangles ``(f, 3)`` of a file."""
    trimesh = import_trimesh()
    name = os.fspath(path)
    if not os.path.isfile(name):
        raise MeshError(f"{name}: no such mesh file")
    too_large = file_size_problem(name, "mesh file") or _binary_stl_problem(name)
    if too_large is not None:  # refused before trimesh reads it (minutes and gigabytes)
        raise MeshError(f"{name}: {too_large}")
    try:
        # process=True merges the per-triangle duplicates of STL vertices (same geometry).
        loaded = trimesh.load(name, force="mesh", process=True)
    except Exception as error:  # trimesh raises ValueError, KeyError, struct errors alike
        raise MeshError(f"{name}: not a readable mesh ({type(error).__name__}: {error})") from None
    vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=float)
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64)
    if faces.ndim != 2 or faces.shape[0] == 0 or vertices.shape[0] < 4:
        raise MeshError(f"{name}: not a mesh (no triangles)")
    too_many = check_cap("mesh triangles", int(faces.shape[0]))
    if too_many is not None:  # before the collision models are built from them
        raise MeshError(f"{name}: {too_many}")
    if not np.all(np.isfinite(vertices)):
        raise MeshError(f"{name}: not a mesh (non-finite vertex coordinates)")
    if scale is not None:
        vertices = vertices * np.asarray(scale, dtype=float)
    return vertices, faces


def _binary_stl_problem(name: str) -> str | None:
    """The triangle cap's refusal of a binary STL, from its header's triangle count (a file
    of ``84 + 50 n`` bytes whose bytes 80-83 say n), before the triangles are read."""
    if not name.lower().endswith(".stl"):
        return None
    try:
        size = os.path.getsize(name)
        with open(name, "rb") as stream:
            header = stream.read(84)
    except OSError:
        return None  # trimesh's own read reports it
    if len(header) < 84:
        return None
    count = int.from_bytes(header[80:84], "little")
    if size != 84 + 50 * count:  # an ASCII STL (or a broken one): counted after reading
        return None
    return check_cap("mesh triangles", count)


def bvh_model(vertices: FloatArray, faces: np.ndarray) -> Any:
    """A coal ``BVHModelOBBRSS`` of the exact triangles."""
    coal = import_coal()
    model = coal.BVHModelOBBRSS()
    model.beginModel(int(faces.shape[0]), int(vertices.shape[0]))
    model.addVertices(np.ascontiguousarray(vertices, dtype=float))
    model.addTriangles(np.ascontiguousarray(faces, dtype=np.int64))
    model.endModel()
    return model


def convex_hull(vertices: FloatArray, faces: np.ndarray) -> Any:
    """The coal ``Convex`` hull of a mesh (conservative: it contains the mesh)."""
    model = bvh_model(vertices, faces)
    model.buildConvexHull(True, "Qt")
    return model.convex


def transform(pose: FloatArray) -> Any:
    """A coal ``Transform3s`` of a 4x4 homogeneous transform."""
    coal = import_coal()
    pose = np.asarray(pose, dtype=float)
    return coal.Transform3s(np.ascontiguousarray(pose[:3, :3]), np.ascontiguousarray(pose[:3, 3]))


GJK_TOLERANCE = 1e-9
"""coal's GJK/EPA convergence tolerance [m] (its default, 1e-6, is the size of the errors
we test for)."""


def tighten(request: Any) -> None:
    """Ask a coal ``DistanceRequest`` for signed distances to :data:`GJK_TOLERANCE`."""
    request.enable_signed_distance = True
    request.gjk_tolerance = GJK_TOLERANCE
    request.epa_tolerance = GJK_TOLERANCE
    # Start GJK afresh each time: a guess cached from the previous call would make a
    # distance depend on what was computed before (same input, same bytes).
    # (coal 3 marks the flag deprecated, but setting gjk_initial_guess alone keeps the cache.)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        request.enable_cached_gjk_guess = False


def signed_distance(
    g1: Any, pose1: FloatArray, g2: Any, pose2: FloatArray
) -> tuple[float, FloatArray, FloatArray]:
    """coal's signed distance [m] between two placed geometries and its witness points."""
    coal = import_coal()
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    tighten(request)
    distance = coal.distance(g1, transform(pose1), g2, transform(pose2), request, result)
    return float(distance), np.array(result.getNearestPoint1()), np.array(result.getNearestPoint2())


def _z_frames(axis: FloatArray, length: FloatArray) -> FloatArray:
    """Rotations ``(k, 3, 3)`` taking the z-axis along each row of ``axis`` (lengths
    ``length``): :func:`redres.spatial.shapes.base.z_to` of many directions at once."""
    z = np.where(
        (length > 1e-300)[:, None], axis / np.where(length > 1e-300, length, 1.0)[:, None], 0.0
    )
    z[length <= 1e-300] = (0.0, 0.0, 1.0)
    helper = np.where((np.abs(z[:, 0]) < 0.9)[:, None], (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    x = np.cross(helper, z)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    return np.ascontiguousarray(np.stack([x, np.cross(z, x), z], axis=2))


def capsule_distances(
    geometry: Any, pose: FloatArray, a: FloatArray, b: FloatArray, radius: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """coal's signed distances ``(k,)`` [m] of capsules ``([a_k, b_k], r_k)`` (base frame,
    ``(k, 3)``) from a geometry placed at ``pose``, and the witness points ``(k, 3)`` on the
    capsules and on the geometry.

    One tightened request and one placement of the geometry serve every capsule, and the
    capsules' frames (z along b - a, centred) come from array operations, so what is left per
    capsule is coal's own call."""
    coal = import_coal()
    a = np.asarray(a, dtype=float).reshape(-1, 3)
    b = np.asarray(b, dtype=float).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radius, dtype=float), (a.shape[0],)).tolist()
    axis = b - a
    length = np.sqrt(np.sum(axis * axis, axis=1))
    rotations = _z_frames(axis, length)
    centres = 0.5 * (a + b)
    request = coal.DistanceRequest()
    tighten(request)
    placed = transform(pose)
    values = np.empty(a.shape[0])
    on_capsule, on_geometry = np.empty_like(a), np.empty_like(a)
    for k, (rk, lk) in enumerate(zip(r, length.tolist(), strict=True)):
        result = coal.DistanceResult()
        capsule_pose = coal.Transform3s(rotations[k], centres[k])
        capsule = coal.Capsule(rk, lk)
        values[k] = coal.distance(capsule, capsule_pose, geometry, placed, request, result)
        on_capsule[k] = result.getNearestPoint1()
        on_geometry[k] = result.getNearestPoint2()
    return values, on_capsule, on_geometry
