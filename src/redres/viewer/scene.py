"""The 3-D scene of ``viewer.html``, computed from a trajectory and its scenario alone.

A scene is a plain dictionary (written as JSON into the page) with

- ``parts``: the shapes, each a primitive (``box`` of edge lengths ``size``, ``cylinder`` of
  ``radius`` and ``height`` along its z-axis, centred; ``sphere`` of ``radius``; ``capsule`` of
  ``radius`` around the segment from its origin to ``length`` along its z-axis; ``mesh``, a
  triangle list, :func:`redres.viewer.parts.mesh_part`), placed by a
  fixed ``local`` 4x4 transform (row-major, [m]) in a moving frame (``frame``: index into each
  pose's frames) or in the world (``frame = -1``), with an RGBA colour and a ``group`` the
  page can show or hide (``robot``, ``collision``, ``obstacle``, ``shell``);
- ``runs``: one per method, each with the frames of every pose (``(k + 1, F, 12)``: the top
  three rows of each frame's 4x4 transform), the tool tip's path, the smallest clearance [m]
  per pose and whether each pose is met;
- ``desired``: the desired tool path (``(N, 3)`` [m]).

Planar arms are lifted into the plane z = 0: link L's frame sits at joint L-1, turned about z
by the absolute angle :math:`\\sum_{j \\le L} q_j` (eq. 9); links are drawn as bars of the link
length (the links extruded), obstacles as upright cylinders, their d0 shells as wider
translucent cylinders. Spatial arms use the chain's frames 0..n+1, the URDF's visuals, and the
collision geometry the run was checked with: the problem's capsules, or with
``geometry = "collision"`` the URDF's own elements (:mod:`redres.viewer.collision_parts`);
every obstacle shape with its d0 shell (:mod:`redres.viewer.obstacle_parts`). Every number
is rounded to 10 µm (1e-5) so the same trajectory always gives the same text.
"""

from __future__ import annotations

import importlib
import math
from typing import Any, cast

import numpy as np

from redres.core.kinds import kind_of
from redres.core.robot import FloatArray
from redres.planar.scenario import PlanarScenario
from redres.plots.data import RunGeometry
from redres.viewer.collision_parts import collision_parts, element_part
from redres.viewer.obstacle_parts import obstacle_parts, scene_extent
from redres.viewer.parts import (
    COLLISION,
    CONTROL,
    JOINT,
    OBSTACLE,
    ROBOT,
    SHELL,
    capsule_part,
    mesh_part,
    part,
    place,
    rounded,
)
from redres.viewer.visuals import visual_parts


# -- planar arms ---------------------------------------------------------------------------------
def planar_frames(geo: RunGeometry) -> FloatArray:
    """Frames ``(k + 1, n + 1, 3, 4)``: frame 0 the base, frame L link L (at joint L-1)."""
    joints = geo.joints  # (k + 1, n + 1, 2)
    angles = np.cumsum(geo.trajectory, axis=1)  # absolute link angles, eq. (9)
    count, n = geo.trajectory.shape
    frames = np.zeros((count, n + 1, 3, 4))
    frames[:, 0, :3, :3] = np.eye(3)
    frames[:, 0, :2, 3] = joints[:, 0]
    c, s = np.cos(angles), np.sin(angles)
    frames[:, 1:, 0, 0], frames[:, 1:, 0, 1] = c, -s
    frames[:, 1:, 1, 0], frames[:, 1:, 1, 1] = s, c
    frames[:, 1:, 2, 2] = 1.0
    frames[:, 1:, :2, 3] = joints[:, :-1]
    return frames


def planar_parts(geo: RunGeometry) -> list[dict[str, Any]]:
    """Links as bars, joints as short cylinders, control points, obstacles and d0 shells."""
    lengths = np.asarray(cast(PlanarScenario, geo.scenario).robot.link_lengths, dtype=float)
    width = 0.08 * float(np.mean(lengths))
    eye = np.eye(3)
    parts = []
    for link, length in enumerate(lengths, start=1):
        local = place(eye, np.array([length / 2, 0.0, 0.0]))
        parts.append(part("box", link, local, ROBOT, "robot", size=[length, width, width]))
        joint = place(eye, np.zeros(3))
        parts.append(
            part("cylinder", link, joint, JOINT, "robot", radius=0.6 * width, height=1.3 * width)
        )
    base = place(eye, np.zeros(3))
    parts.append(part("box", 0, base, JOINT, "robot", size=[2 * width, 2 * width, 1.2 * width]))
    for link, fraction in geo.scenario.clearance.control_points:
        point = np.array([fraction * lengths[link - 1], 0.0, 0.0])
        local = place(eye, point)
        parts.append(part("sphere", link, local, CONTROL, "collision", radius=0.55 * width))
    for link in geo.scenario.clearance.links:  # a whole link kept d0 away: its segment
        a, b = np.zeros(3), np.array([lengths[link - 1], 0.0, 0.0])
        parts.append(capsule_part(link, a, b, 0.3 * width, color=COLLISION, group="collision"))
    height = 4.0 * width
    has_clearance = bool(geo.control_points.shape[1] or geo.scenario.clearance.links)
    for obstacle in geo.scenario.obstacles:
        if not (hasattr(obstacle, "center") and hasattr(obstacle, "radius")):
            # Any other shape through its outline (a closed polyline, grown by an offset).
            outline = cast(Any, obstacle).outline
            parts.append(_prism(outline(0.0), height, OBSTACLE, "obstacle"))
            if has_clearance and geo.d0 > 0:
                parts.append(_prism(outline(geo.d0), 1.02 * height, SHELL, "shell"))
            continue
        center = np.array([*obstacle.center, 0.0])
        local = place(eye, center)
        radius = obstacle.radius
        parts.append(
            part("cylinder", -1, local, OBSTACLE, "obstacle", radius=radius, height=height)
        )
        if has_clearance and geo.d0 > 0:
            shell = radius + geo.d0
            parts.append(
                part("cylinder", -1, local, SHELL, "shell", radius=shell, height=1.02 * height)
            )
    return parts


def _prism(outline: FloatArray, height: float, color: tuple[float, ...], group: str) -> Any:
    """A convex outline ``(m, 2)`` [m] extruded to ``height`` about z = 0, as a mesh part:
    the side quads and both caps (a fan, right for a convex outline)."""
    ring = np.asarray(outline, dtype=float)
    if len(ring) > 1 and np.allclose(ring[0], ring[-1]):
        ring = ring[:-1]  # a closed polyline repeats its first point
    m = len(ring)
    low = np.column_stack([ring, np.full(m, -height / 2)])
    high = np.column_stack([ring, np.full(m, height / 2)])
    vertices = np.vstack([low, high])
    faces = []
    for i in range(m):
        j = (i + 1) % m
        faces += [(i, j, m + j), (i, m + j, m + i)]
    for i in range(1, m - 1):
        faces += [(0, i + 1, i), (m, m + i, m + i + 1)]
    local = list(rounded(np.eye(4).reshape(-1)))
    return mesh_part(vertices, np.array(faces), -1, local, color, group)


# -- spatial arms --------------------------------------------------------------------------------
def spatial_frames(geo: RunGeometry) -> tuple[FloatArray, Any]:
    """Frames ``(k + 1, n + 2, 3, 4)`` of the chain, and the problem (for its capsules)."""
    from redres.spatial.problem import build_spatial_problem

    # Called for the URDF kind only (its drawing module names it).
    problem = build_spatial_problem(cast(Any, geo.scenario))
    rot, pos = problem.spatial_chain.frames(geo.trajectory)
    return np.concatenate([rot, pos[..., None]], axis=-1), problem


def spatial_parts(geo: RunGeometry, problem: Any) -> tuple[list[dict[str, Any]], int, list[str]]:
    """The robot (skeleton, URDF visuals, collision geometry), obstacles and d0 shells.

    The robot is drawn with the URDF's visuals where it has them (:mod:`redres.viewer.visuals`)
    and the capsules the run was checked with as a translucent overlay, else with the capsules
    alone; a capsule of zero radius (a control point) as a small sphere. With
    ``geometry = "collision"`` the URDF's own collision elements are drawn the same way
    (:mod:`redres.viewer.collision_parts`). Obstacles: :mod:`redres.viewer.obstacle_parts`.

    Returns:
        The parts, how many visuals or collision elements could not be drawn (a mesh file not
        found or read, an element not placed), and the kinds of the obstacles not drawn.
    """
    links = problem.capsule_links
    reach = float(np.max(np.linalg.norm(geo.joints[0] - geo.joints[0, :1], axis=-1)))
    dot = max(0.01 * reach, 0.004)
    parts = []
    # The kinematic skeleton (thin rods from each frame to the next joint): what is left when
    # the collision geometry is hidden.
    chain = problem.spatial_chain
    starts, ends = chain.link_segments()
    rods = [(0, np.zeros(3), np.asarray(chain.origins[0][:3, 3]))]
    rods += [(link + 1, starts[link], ends[link]) for link in range(starts.shape[0])]
    for frame, a, b in rods:
        if np.linalg.norm(b - a) > 1e-9:
            parts.append(capsule_part(frame, a, b, 0.8 * dot, color=JOINT, group="robot"))
    # The URDF's own look where it has one; the capsules are then a translucent overlay.
    urdf_path = geo.scenario.robot.urdf_path  # type: ignore[attr-defined]
    visuals, missed = visual_parts(urdf_path, chain, ROBOT)
    parts.extend(visuals)
    capsule_color = COLLISION if visuals else ROBOT
    named = problem.capsule_names
    for k in range(links.size):
        if k < len(named) and named[k]:  # a tool body's solver capsule: the body is drawn
            continue
        frame, radius = int(links[k]), float(problem.capsule_radii[k])
        a, b = problem.capsule_starts[k], problem.capsule_ends[k]
        if radius <= 0.0:
            local = place(np.eye(3), a)
            parts.append(part("sphere", frame, local, CONTROL, "collision", radius=dot))
        else:
            parts.append(capsule_part(frame, a, b, radius, color=capsule_color, group="collision"))
    for frame in range(geo.joints.shape[1] - 1):  # the joints, where the capsules meet
        local = place(np.eye(3), np.zeros(3))
        parts.append(part("sphere", frame, local, JOINT, "robot", radius=1.5 * dot))
    collision = geo.scenario.clearance.collision  # type: ignore[attr-defined]
    if collision is not None:  # geometry = "collision": the URDF's own elements
        exact = geo.scenario.clearance.mesh_as == "mesh"  # type: ignore[attr-defined]
        elements, unplaced = collision_parts(urdf_path, chain, collision, exact, capsule_color)
        parts.extend(elements)
        missed += unplaced
    else:  # the tool bodies (in the pair set with collision geometry), on the last frame
        bodies = geo.scenario.clearance.tool_bodies  # type: ignore[attr-defined]
        if bodies:
            from redres.spatial.tool_bodies import tip_link_offset

            offset = tip_link_offset(geo.scenario.robot)  # type: ignore[arg-type]
        for body in bodies:
            parts.append(element_part(body.element, chain.n_joints, offset, True, capsule_color))
    points = np.concatenate([geo.joints.reshape(-1, 3), np.asarray(geo.scenario.targets)[:, :3]])
    extent = scene_extent(points, problem.obstacles)
    shapes, missed_obstacles = obstacle_parts(problem.obstacles, geo.d0, extent)
    parts.extend(shapes)
    return parts, missed, missed_obstacles


# -- the scene -----------------------------------------------------------------------------------
def _drawing(geo: RunGeometry) -> Any:
    """The drawing module of the run's robot kind (it says how the viewer draws it)."""
    return importlib.import_module(kind_of(geo.scenario).drawing)


def run_frames(geo: RunGeometry) -> FloatArray:
    """Frames ``(k + 1, F, 3, 4)`` of a run, as its kind draws them."""
    frames: FloatArray = _drawing(geo).viewer_frames(geo)
    return frames


def run_entry(geo: RunGeometry, label: str) -> dict[str, Any]:
    """One run of the scene: its frames, tool path, clearance and met poses per pose."""
    frames = run_frames(geo)
    tips = geo.joints[:, -1]
    if tips.shape[-1] == 2:
        tips = np.concatenate([tips, np.zeros((tips.shape[0], 1))], axis=-1)
    clearance = [None if not math.isfinite(v) else round(float(v), 7) for v in geo.clearance]
    unmet = [False, *(bool(v) for v in geo.unmet())]
    extra: dict[str, Any] = {}
    if geo.link_clearance is not None and geo.points_only:  # what the control points leave out
        extra["link_clearance"] = [round(float(v), 7) for v in geo.link_clearance]
    return extra | {
        "label": label,
        "title": geo.title(),
        "frames": rounded(frames.reshape(frames.shape[0], frames.shape[1], 12)),
        "tool": rounded(tips),
        "clearance": clearance,
        "unmet": unmet,
        "poses": geo.n_solved,
    }


def build_scene(runs: list[tuple[str, RunGeometry]]) -> dict[str, Any]:
    """The scene of one run or several runs of the same scenario (a compare folder).

    Args:
        runs: ``(label, geometry)`` pairs; the first one's scenario gives the shapes.
    """
    label, first = runs[0]
    drawing = _drawing(first)
    parts, missed, not_drawn = drawing.viewer_parts(first)
    planar = bool(drawing.IN_THE_PLANE)
    targets = np.asarray(first.scenario.targets, dtype=float)
    desired = targets[:, :3] if not planar else np.column_stack([targets[:, :2], 0 * targets[:, 0]])
    return {
        "name": first.scenario.name,
        "planar": planar,
        "d0": first.d0,
        "n_poses": first.scenario.n_poses,
        "parts": parts,
        "desired": rounded(desired),
        "runs": [run_entry(geo, name) for name, geo in runs],
        "clearance_kind": drawing.clearance_kind(first),
        "visuals_missed": missed,
        "obstacles_not_drawn": not_drawn,
    }


def planar_clearance_kind(geo: RunGeometry) -> str:
    """What a planar run's clearance is measured on, in words, for the page's read-out."""
    clearance = geo.scenario.clearance
    if clearance.links:
        return "links " + ", ".join(str(v) for v in clearance.links)
    if clearance.control_points:
        return "control points"
    return "nothing"
