r"""The verifier's own clearance for collision geometry: exact meshes, coal called directly.

Shares nothing with :mod:`redres.spatial.collision_model` but the scenario's input (the
elements read from the URDF, the obstacles, the pairs): placements come from the verifier's
forward kinematics (:mod:`redres.spatial.verify_kinematics`), every mesh is its exact
triangle set (a BVH built here, never the solver's hull), there is no broad phase, and a mesh
against a half-space is the lowest vertex, :math:`\min_v n \cdot v - \text{offset}` (exact
for a polytope). Since a hull contains its mesh, a trajectory the solver cleared on hulls
clears here too (conservative solver geometry is accepted).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from redres.core.robot import FloatArray
from redres.spatial.collision_pairs import PairSet
from redres.spatial.meshes import bvh_model, import_coal, signed_distance
from redres.spatial.robot_geometry import LinkGeometry
from redres.spatial.shapes.base import SpatialShape
from redres.spatial.shapes.halfspace import HalfspaceObstacle


def _element_geometry(coal: Any, element: LinkGeometry) -> Any:
    if element.kind == "mesh":
        return bvh_model(element.vertices, element.faces)
    if element.kind == "box":
        return coal.Box(*element.size)
    if element.kind == "cylinder":
        return coal.Cylinder(element.size[0], element.size[1])
    if element.kind == "capsule":
        return coal.Capsule(element.size[0], element.size[1])
    return coal.Sphere(element.size[0])


class ExactClearance:
    """Per-pair clearances [m] of one placement of the links (module docstring)."""

    def __init__(self, pair_set: PairSet, obstacles: tuple[SpatialShape, ...]) -> None:
        coal = import_coal()
        self.pair_set = pair_set
        self.obstacles = obstacles
        self._elements = [_element_geometry(coal, e) for e in pair_set.elements]
        self._obstacles = [o.coal_geometry(True) for o in obstacles]

    def pairs(self, link_pose: Callable[[str], FloatArray]) -> list[tuple[float, float, str]]:
        """``(clearance, d0, label)`` of every pair, links placed by ``link_pose(name)``."""
        elements = self.pair_set.elements
        poses = [link_pose(e.link) @ e.origin for e in elements]
        out = []
        for pair in self.pair_set.pairs:
            i = pair.first
            element = elements[i]
            if pair.with_obstacle:
                obstacle = self.obstacles[pair.second]
                if isinstance(obstacle, HalfspaceObstacle) and element.kind == "mesh":
                    world = element.vertices @ poses[i][:3, :3].T + poses[i][:3, 3]
                    value = float(np.min(world @ np.array(obstacle.normal)) - obstacle.offset)
                else:
                    geometry, pose = self._obstacles[pair.second]
                    value = signed_distance(self._elements[i], poses[i], geometry, pose)[0]
            else:
                j = pair.second
                value = signed_distance(self._elements[i], poses[i], self._elements[j], poses[j])[0]
            out.append((value, pair.min_distance, pair.label))
        return out
