"""Independent verification of a spatial trajectory against its scenario.

Shares nothing with the solver side: forward kinematics are the verifier's own, batched over
the trajectory from the URDF as yourdfpy parses it (:mod:`redres.spatial.verify_kinematics`),
the chain is found by walking the URDF's joints here, and the distances are the verifier's
own as well (:mod:`redres.spatial.verify_distances`). Only the
:class:`~redres.verify.Verification` record is shared with the planar verifier.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from redres.errors import MissingExtraError
from redres.spatial.collision_verify import ExactClearance
from redres.spatial.scenario import SpatialScenario
from redres.spatial.tool_bodies import body_pair_set
from redres.spatial.verify_distances import CapsuleClearance, Segment, Vec, lerp
from redres.spatial.verify_kinematics import VerifierKinematics
from redres.spatial.verify_seam import PositionOnly, seam_frames, torch_angles
from redres.verify.verdict import SLACK, PoseFigures, Verification, row_failures, unusable


def _target_rotation(quat: np.ndarray) -> np.ndarray:
    w, x, y, z = (float(v) for v in quat / np.linalg.norm(quat))
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _angles(r: np.ndarray, rd: np.ndarray, free_axis: bool) -> np.ndarray:
    r"""Orientation errors [rad] of rotations ``r`` against targets ``rd``, both ``(m, 3, 3)``.

    With a free axis, the angle between the tool axes :math:`u = r e_z`, :math:`v = r_d e_z`:
    :math:`\operatorname{atan2}(|u \times v|, u \cdot v)`; else the angle of
    :math:`M = r^\top r_d`: :math:`\operatorname{atan2}(\tfrac12 |\operatorname{vee}(M -
    M^\top)|, \tfrac12 (\operatorname{tr} M - 1))`.
    """
    if free_axis:
        u, v = r[:, :, 2], rd[:, :, 2]
        return np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.einsum("ij,ij->i", u, v))
    rel = np.swapaxes(r, 1, 2) @ rd
    sin = 0.5 * np.sqrt(
        (rel[:, 2, 1] - rel[:, 1, 2]) ** 2
        + (rel[:, 0, 2] - rel[:, 2, 0]) ** 2
        + (rel[:, 1, 0] - rel[:, 0, 1]) ** 2
    )
    return np.arctan2(sin, 0.5 * (np.trace(rel, axis1=1, axis2=2) - 1.0))


def _collision_clearance(
    figures: PoseFigures, pose: int, pairs: list[tuple[float, float, str]]
) -> None:
    """Record a pose's smallest clearance and a failure naming the pair of the worst one."""
    if not pairs:
        return
    smallest = min(value for value, _, _ in pairs)
    figures.per_pose_clearance_m.append(smallest)
    figures.min_clearance_m = min(figures.min_clearance_m, smallest)
    value, d0, label = min(pairs, key=lambda p: p[0] - p[1])
    if value < d0 - SLACK:
        figures.failures.append(
            f"pose {pose}: clearance {value:.4g} m < d0 {d0:g} m between {label}"
        )


def _body_clearance(figures: PoseFigures, pose: int, pairs: list[tuple[float, float, str]]) -> None:
    """Add the tool bodies' pairs to a pose's figures (capsule geometry): the smallest
    clearance, and a failure naming the pair of the worst one below its own d0."""
    if not pairs:
        return
    smallest = min(value for value, _, _ in pairs)
    figures.per_pose_clearance_m[-1] = min(figures.per_pose_clearance_m[-1], smallest)
    figures.min_clearance_m = min(figures.min_clearance_m, smallest)
    value, d0, label = min(pairs, key=lambda p: p[0] - p[1])
    if value < d0 - SLACK:
        figures.failures.append(
            f"pose {pose}: clearance {value:.4g} m < d0 {d0:g} m between {label}"
        )


def _chain(model: Any, base: str, tip: str) -> list[Any]:
    by_child = {joint.child: joint for joint in model.robot.joints}
    joints, link = [], tip
    while link != base:
        joints.append(by_child[link])
        link = by_child[link].parent
    return joints[::-1]


def _tool_transform(tool: tuple[float, ...]) -> np.ndarray:
    """The tool's 4×4 transform, written out here (URDF rpy) to share nothing with the solver."""
    out = np.eye(4)
    if tool:
        x, y, z, roll, pitch, yaw = tool
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
        out[:3, :3] = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
        out[:3, 3] = (x, y, z)
    return out


def verify_spatial_trajectory(
    scenario: SpatialScenario,
    trajectory: np.ndarray,
    *,
    check_box: bool = True,
    expect_complete: bool = True,
    free_motion: bool = False,
    resume: PoseFigures | None = None,
) -> Verification:
    """Check a trajectory ``(k + 1, n)`` (row 0 the initial joints) against ``scenario``.

    Pose errors are the position distance [m] and the orientation angle [rad] (between tool
    axes with a free axis), or with a welder's angles the travel and work angles (and the
    twist about the torch axis without a free axis) in each pose's seam frame
    (:mod:`redres.spatial.verify_seam`, computed from the targets); clearance is the signed distance
    of every link capsule, extra capsule and control point from every obstacle [m]; joint
    limits are the URDF's.

    With ``free_motion`` every row (row 0 too) is a configuration of a move between poses
    (``[robot] home``): clearance and joint limits only, "pose k" naming row k. With
    ``resume`` (figures of poses ``1..resume.poses_done`` of these same rows) only the poses
    after them are checked, and ``resume`` is extended in place; the rows' own checks (count,
    row 0, steps) always run on all rows.
    """
    try:
        import yourdfpy
    except ImportError:
        raise MissingExtraError("yourdfpy", "urdf", "verifying URDF robots") from None
    spec = scenario.robot
    model = yourdfpy.URDF.load(spec.urdf_path, build_scene_graph=False, load_meshes=False)
    moving = [j for j in _chain(model, spec.base_link, spec.tip_link) if j.type != "fixed"]
    n = len(moving)
    traj = np.asarray(trajectory, dtype=float)
    if traj.ndim != 2 or traj.shape[1] != n or traj.shape[0] < 1:
        return unusable(f"trajectory shape {traj.shape} does not fit {n} joints")
    leading = (
        []
        if free_motion
        else row_failures(traj, spec.initial_joints, scenario.n_poses, expect_complete)
    )
    figures = resume if resume is not None else PoseFigures([])
    failures = figures.failures
    poses = traj.shape[0] - 1
    spec_tol = scenario.tolerance
    free_axis = spec_tol.free_axis
    weld = spec_tol.travel_angle is not None and not free_motion
    frames = seam_frames(scenario.targets, _target_rotation) if weld else []
    weld_limits = (spec_tol.travel_angle, spec_tol.work_angle, spec_tol.twist_angle)
    pose_tolerance = PositionOnly(spec_tol.position) if weld else spec_tol
    clearance_spec = scenario.clearance
    d0 = clearance_spec.min_distance

    tool = _tool_transform(getattr(spec, "tool", ()))

    capsules = CapsuleClearance(scenario.obstacles)
    pair_set = clearance_spec.collision
    exact = None if pair_set is None else ExactClearance(pair_set, scenario.obstacles)
    bodies = None  # capsule geometry: the tool bodies themselves (in the pair set otherwise)
    if exact is None and clearance_spec.tool_bodies and scenario.obstacles:
        names = tuple(o.name for o in scenario.obstacles)
        body_pairs = body_pair_set(clearance_spec.tool_bodies, names, n)
        bodies = ExactClearance(body_pairs, scenario.obstacles)

    last = min(poses, scenario.n_poses)
    rows = range(len(traj)) if free_motion else range(figures.poses_done + 1, last + 1)
    kinematics = VerifierKinematics(model, spec.base_link, [joint.name for joint in moving])
    needed = {spec.tip_link, *(joint.child for joint in moving), *(j.parent for j in moving)}
    for placed in (exact, bodies):
        needed |= {element.link for element in placed.pair_set.elements} if placed else set()
    link_poses = kinematics.link_poses(traj[rows.start : rows.stop], needed)
    tips = link_poses[spec.tip_link] @ tool
    segments_of = (
        _segments(link_poses, tips, spec.base_link, moving, clearance_spec) if exact is None else []
    )
    if not free_motion:
        targets = scenario.targets[rows.start - 1 : rows.stop - 1]
        desired = [_target_rotation(target[3:]) for target in targets]
        e_pos = np.linalg.norm(tips[:, :3, 3] - targets[:, :3], axis=1)
        e_rot = _angles(tips[:, :3, :3], np.reshape(desired, (-1, 3, 3)), free_axis)
    for i in rows:
        q = [float(v) for v in traj[i]]
        row = i - rows.start  # in the arrays of the rows checked

        def frame(link: str, row: int = row) -> np.ndarray:
            return link_poses[link][row]

        if not free_motion:
            figures.add_errors(i, float(e_pos[row]), float(e_rot[row]), pose_tolerance)
            if weld:
                angles = torch_angles(tips[row, :3, :3], desired[row], frames[i - 1])
                figures.add_weld_angles(i, angles, weld_limits)
        if exact is not None:
            _collision_clearance(figures, i, exact.pairs(frame))
        else:
            figures.add_clearance(i, capsules.smallest(segments_of[row]), d0)
            if bodies is not None:
                _body_clearance(figures, i, bodies.pairs(frame))
        for j, joint in enumerate(moving):
            limit = joint.limit
            if joint.type == "continuous" or limit is None or limit.lower is None:
                continue
            if not limit.lower - SLACK <= q[j] <= limit.upper + SLACK:
                failures.append(
                    f"pose {i}: joint {joint.name} = {q[j]:.4g} outside "
                    f"[{limit.lower}, {limit.upper}]"
                )
        figures.poses_done = i
    ranges = tuple(_range(joint) for joint in moving)  # the URDF's, read here again
    return figures.verdict(
        traj,
        scenario.solver.step_bounds,
        check_box,
        ranges,
        leading,
        max_step=scenario.solver.max_step,
    )


def _segments(
    link_poses: dict[str, np.ndarray],
    tips: np.ndarray,
    base_link: str,
    moving: list[Any],
    clearance: Any,
) -> list[list[Segment]]:
    """Each row's capsules in the base frame [m]: link k's axis from joint k's origin to
    joint k + 1's (the tool tip after the last joint) with ``link_radii[k]``, the control
    points on those axes, and the extra capsules without a tool body's name.

    Args:
        link_poses: every link's poses ``(m, 4, 4)`` (:class:`VerifierKinematics`).
        tips: the tool's poses ``(m, 4, 4)``.
        base_link: the base link's name; ``moving``: the chain's moving joints.
        clearance: the scenario's clearance spec.
    """

    def world(transforms: np.ndarray, point: Vec) -> np.ndarray:
        return transforms[:, :3, :3] @ np.asarray(point) + transforms[:, :3, 3]

    def rows(points: np.ndarray) -> list[Vec]:
        return [(p[0], p[1], p[2]) for p in points.tolist()]

    count = tips.shape[0]
    per_row: list[list[Segment]] = [[] for _ in range(count)]
    frames = [link_poses[base_link]] + [link_poses[joint.child] for joint in moving]
    for k in range(len(moving)):
        start = frames[k + 1][:, :3, 3]
        if k + 1 < len(moving):
            following = moving[k + 1]
            end = world(link_poses[following.parent], tuple(following.origin[:3, 3]))
        else:
            end = tips[:, :3, 3]
        starts, ends = rows(start), rows(end)
        for row in range(count):
            if clearance.link_radii:
                per_row[row].append((starts[row], ends[row], clearance.link_radii[k]))
            for link, fraction in clearance.control_points:
                if link == k + 1:
                    point = lerp(starts[row], ends[row], fraction)
                    per_row[row].append((point, point, 0.0))
    for capsule in clearance.capsules:
        if capsule.name:  # a tool body's capsule: the body itself is checked on its own
            continue
        starts = rows(world(frames[capsule.link], capsule.start))
        ends = rows(world(frames[capsule.link], capsule.end))
        for row in range(count):
            per_row[row].append((starts[row], ends[row], capsule.radius))
    return per_row


def _range(joint: Any) -> tuple[float, float]:
    """A joint's ``(lower, upper)`` from the URDF; ``±inf`` for a continuous or unlimited one."""
    limit = joint.limit
    if joint.type == "continuous" or limit is None or limit.lower is None or limit.upper is None:
        return (-math.inf, math.inf)
    return (float(limit.lower), float(limit.upper))
