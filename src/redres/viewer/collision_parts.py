r"""The robot's own ``<collision>`` elements (``geometry = "collision"``) as viewer parts.

Each element of the scenario's pair set rides on a chain frame; its part is placed at
:math:`T_{link} T_{element}` in that frame, :math:`T_{link}` the fixed offset of its URDF link
from the frame (the same walk as the visuals, :func:`redres.viewer.visuals.link_frames`).
Boxes, cylinders and spheres are the viewer's primitives; a mesh is drawn as the body the
clearance was computed on: its convex hull with ``mesh_as = "convex_hull"``, its own triangles
with ``mesh_as = "mesh"``. All in the ``collision`` group (the page's collision toggle).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from redres.viewer.parts import hull, mesh_part, part, rounded


def collision_parts(
    urdf_path: str, chain: Any, pair_set: Any, exact_meshes: bool, color: tuple[float, ...]
) -> tuple[list[dict[str, Any]], int]:
    """The elements' parts, and how many elements could not be placed (their link is not
    reached walking down from the chain's base)."""
    from redres.spatial.urdf import load_urdf_model
    from redres.viewer.visuals import link_frames

    frames = link_frames(load_urdf_model(urdf_path), chain)
    parts: list[dict[str, Any]] = []
    missed = 0
    for element in pair_set.elements:
        if element.link not in frames:
            missed += 1
            continue
        frame, offset = frames[element.link]
        local = list(rounded((offset @ element.origin).reshape(-1)))
        if element.kind == "mesh":
            vertices, faces = element.vertices, element.faces
            if not exact_meshes:
                vertices, faces = hull(vertices)
            parts.append(mesh_part(vertices, faces, frame, local, color, "collision"))
        elif element.kind == "box":
            size = np.array(element.size)
            parts.append(part("box", frame, local, color, "collision", size=size))
        elif element.kind == "cylinder":
            radius, height = element.size
            parts.append(
                part("cylinder", frame, local, color, "collision", radius=radius, height=height)
            )
        else:
            parts.append(part("sphere", frame, local, color, "collision", radius=element.size[0]))
    return parts, missed
