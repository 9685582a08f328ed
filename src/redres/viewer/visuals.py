"""A URDF's ``<visual>`` shapes as parts of the viewer's scene, placed in the chain's frames.

Each link of the URDF is rigidly attached to one frame of the chain: walking the joints from
the base link down to it, frame ``j`` starts at the chain's j-th moving joint (its child link
moves with it) and every other joint on the way (fixed ones, or moving joints outside the
chain such as a gripper's fingers, taken at zero) adds its origin:
:math:`T_{link} = T^{o}_{a} T^{o}_{b} \\cdots` after the last chain joint. A visual's part is
then placed at :math:`T_{link} T_{visual}` in that frame.

Boxes, cylinders and spheres become the viewer's primitives; mesh files (STL, OBJ, DAE: what
trimesh reads) are embedded as triangle lists, their vertices as little-endian float32 and
faces as uint32, both base64, so the page draws the real shape and stays deterministic.
``package://name/rest`` is looked up as ``rest`` or ``name/rest`` in the URDF's folder and
its parents. Meshes that cannot be read are left out and counted.
"""

from __future__ import annotations

import base64
import os
from pathlib import Path
from typing import Any

import numpy as np

from redres.core.robot import FloatArray

MAX_FACES = 200_000
"""More triangles than this in all visuals: the page would be slow; capsules are drawn."""
DIGITS = 5


def _resolve(filename: str, urdf_dir: Path) -> Path | None:
    """The file a URDF mesh ``filename`` names, or ``None`` if none is found."""
    filename = filename.removeprefix("file://")
    candidates: list[Path] = []
    if filename.startswith("package://"):
        package, _, inner = filename.removeprefix("package://").partition("/")
        for folder in (urdf_dir, *urdf_dir.parents):
            candidates += [folder / inner, folder / package / inner]
    else:
        path = Path(filename)
        candidates.append(path if path.is_absolute() else urdf_dir / path)
    return next((c for c in candidates if c.is_file()), None)


def link_frames(model: Any, chain: Any) -> dict[str, tuple[int, FloatArray]]:
    """For every link below the base: the chain frame it moves with and its fixed offset."""
    by_child = {joint.child: joint for joint in model.robot.joints}
    moving = {name: k + 1 for k, name in enumerate(chain.joint_names)}
    placed: dict[str, tuple[int, FloatArray]] = {chain.base_link: (0, np.eye(4))}

    def place(link: str, depth: int = 0) -> tuple[int, FloatArray] | None:
        if link in placed:
            return placed[link]
        joint = by_child.get(link)
        if joint is None or depth > 1000:  # above the base, or a loop
            return None
        parent = place(joint.parent, depth + 1)
        if parent is None:
            return None
        if joint.name in moving:  # the child link's frame is the chain's frame
            found = (moving[joint.name], np.eye(4))
        else:
            origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
            found = (parent[0], parent[1] @ origin)
        placed[link] = found
        return found

    for link in model.robot.links:
        place(link.name)
    return placed


def _mesh_part(path: Path, scale: Any) -> dict[str, Any] | None:
    from redres.core.limits import file_size_problem

    if file_size_problem(path, "mesh file") is not None:  # left out, and counted
        return None
    try:
        import trimesh

        mesh: Any = trimesh.load(os.fspath(path), force="mesh")
        vertices: FloatArray = np.asarray(mesh.vertices, dtype=np.float64)
        faces = np.asarray(mesh.faces, dtype=np.uint32)
    except Exception:  # noqa: BLE001  (any unreadable file: left out, and counted)
        return None
    if vertices.size == 0 or faces.size == 0:
        return None
    if scale is not None:
        vertices = vertices * np.asarray(scale, dtype=np.float64)
    packed = np.round(vertices, DIGITS).astype("<f4")
    return {
        "shape": "mesh",
        "vertices": base64.b64encode(packed.tobytes()).decode("ascii"),
        "faces": base64.b64encode(faces.astype("<u4").tobytes()).decode("ascii"),
        "n_faces": int(faces.shape[0]),
    }


def _shape(geometry: Any, urdf_dir: Path) -> dict[str, Any] | None:
    """The viewer's shape of a URDF ``<geometry>`` (``None`` if it cannot be drawn)."""
    if geometry.box is not None:
        return {"shape": "box", "size": [float(v) for v in geometry.box.size]}
    if geometry.cylinder is not None:
        c = geometry.cylinder
        return {"shape": "cylinder", "radius": float(c.radius), "height": float(c.length)}
    if geometry.sphere is not None:
        return {"shape": "sphere", "radius": float(geometry.sphere.radius)}
    if geometry.mesh is not None:
        path = _resolve(str(geometry.mesh.filename), urdf_dir)
        return None if path is None else _mesh_part(path, geometry.mesh.scale)
    return None


def visual_parts(
    urdf_path: str, chain: Any, color: tuple[float, ...]
) -> tuple[list[dict[str, Any]], int]:
    """The URDF's visuals as scene parts (group ``robot``) and how many could not be drawn.

    Returns ``([], 0)`` when the URDF has no visual at all (the built-in Panda's are stripped).
    """
    from redres.spatial.urdf import load_urdf_model

    model = load_urdf_model(urdf_path)
    frames = link_frames(model, chain)
    urdf_dir = Path(urdf_path).parent
    parts: list[dict[str, Any]] = []
    missed = 0
    for link in model.robot.links:
        if link.name not in frames:
            continue
        frame, offset = frames[link.name]
        for visual in link.visuals or ():
            shape = None if visual.geometry is None else _shape(visual.geometry, urdf_dir)
            if shape is None:
                missed += 1
                continue
            origin = np.eye(4) if visual.origin is None else np.asarray(visual.origin, float)
            local = np.round(offset @ origin, DIGITS) + 0.0
            shape |= {"frame": frame, "local": local.reshape(-1).tolist()}
            parts.append(shape | {"color": list(color), "group": "robot"})
    if sum(p.get("n_faces", 0) for p in parts) > MAX_FACES:
        return [], missed + len(parts)
    return parts, missed
