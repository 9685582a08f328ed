"""Independent verification of a spatial trajectory against its scenario.

Shares nothing with the solver side: forward kinematics are the verifier's own, batched over
the trajectory from the URDF as yourdfpy parses it (:mod:`redres.spatial.verify_kinematics`),
the chain is found by walking the URDF's joints here, and the distances are written out
plainly with :mod:`math` (capsule–box from the closest features, or the deepest point of the
segment inside). Only the :class:`~redres.verify.Verification` record is shared with the
planar verifier.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from redres.errors import MissingExtraError
from redres.spatial.collision_verify import ExactClearance
from redres.spatial.obstacles import BoxObstacle, CapsuleObstacle, Obstacle, SphereObstacle
from redres.spatial.scenario import SpatialScenario
from redres.spatial.shapes.halfspace import HalfspaceObstacle
from redres.spatial.tool_bodies import body_pair_set
from redres.spatial.verify_kinematics import VerifierKinematics
from redres.spatial.verify_seam import PositionOnly, seam_frames, torch_angles
from redres.verify.verdict import SLACK, PoseFigures, Verification, row_failures, unusable

Vec = tuple[float, float, float]


def _sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a: Vec) -> float:
    return math.sqrt(_dot(a, a))


def _lerp(a: Vec, b: Vec, t: float) -> Vec:
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]))


def _point_segment(p: Vec, a: Vec, b: Vec) -> float:
    ab = _sub(b, a)
    length2 = _dot(ab, ab)
    t = 0.0 if length2 == 0.0 else min(1.0, max(0.0, _dot(_sub(p, a), ab) / length2))
    return _norm(_sub(p, _lerp(a, b, t)))


def _segment_segment(a: Vec, b: Vec, c: Vec, d: Vec) -> float:
    """Minimum over the square: the interior stationary point if inside (the squared distance
    is a convex quadratic, so that is the minimum), else the smallest of the 4 edges."""
    u, v, w = _sub(b, a), _sub(d, c), _sub(a, c)
    uu, uv, vv, uw, vw = _dot(u, u), _dot(u, v), _dot(v, v), _dot(u, w), _dot(v, w)
    det = uu * vv - uv * uv
    if det > 1e-18 * max(uu * vv, 1e-300):
        s = (uv * vw - vv * uw) / det
        t = (uu * vw - uv * uw) / det
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            return _norm(_sub(_lerp(a, b, s), _lerp(c, d, t)))
    return min(
        _point_segment(a, c, d),
        _point_segment(b, c, d),
        _point_segment(c, a, b),
        _point_segment(d, a, b),
    )


def _box_signed(x: Vec, half: Vec) -> float:
    e0, e1, e2 = abs(x[0]) - half[0], abs(x[1]) - half[1], abs(x[2]) - half[2]
    p0, p1, p2 = max(e0, 0.0), max(e1, 0.0), max(e2, 0.0)
    return math.sqrt(p0 * p0 + p1 * p1 + p2 * p2) + min(max(e0, e1, e2), 0.0)


_BOX_EDGES = tuple(
    (axis, s1, s2) for axis in range(3) for s1 in (-1.0, 1.0) for s2 in (-1.0, 1.0)
)  # an edge runs along ``axis`` at signs (s1, s2) of the two other axes


_REGION_MARGIN = 1e-9
"""[m] Slack of :func:`_reaches_edge_region`: a segment this near an edge's region counts as
reaching it (a superset of the edges is exact; only a missed one would not be)."""


def _reaches_edge_region(
    la: Vec, lb: Vec, half: Vec, others: list[int], signs: tuple[float, float]
) -> bool:
    r"""Whether the segment may reach the region of the box's exterior whose nearest box points
    are on the edge along the axis not in ``others`` at ``signs``: :math:`s_1 x_i \ge h_i` and
    :math:`s_2 x_j \ge h_j`, each tested on its own over the segment (a superset). The nearest
    box point of the segment's nearest point is the clamped point, so an edge's distance is the
    minimum only if the segment reaches its region (or its boundary, where a face region ends):
    the other edges can be skipped."""
    i, j = others
    return (
        max(signs[0] * la[i], signs[0] * lb[i]) >= half[i] - _REGION_MARGIN
        and max(signs[1] * la[j], signs[1] * lb[j]) >= half[j] - _REGION_MARGIN
    )


def _segment_box_local(la: Vec, lb: Vec, half: Vec) -> float:
    r"""Signed distance between a segment and the box :math:`|x_i| \le h_i` (its frame).

    Apart, the closest points of a segment and a box lie on a pair of features: an end of the
    segment against the solid (the point's signed distance), or the segment against one of
    the 12 edges (two segments); a face's interior is never needed, as along a face the
    distance is linear or constant, so its minimum falls on the face's edges or on an end.
    When the segment enters the box (Liang–Barsky clipping to ``[t_in, t_out]``) the value
    is the depth of its deepest point: :math:`\max_i (|x_i(t)| - h_i)` is convex and
    piecewise linear, so its minimum over ``[t_in, t_out]`` is at an end of that interval or
    where two of its six lines cross.
    """
    d = _sub(lb, la)
    t_in, t_out = 0.0, 1.0
    for i in range(3):
        if d[i] == 0.0:
            if abs(la[i]) > half[i]:
                t_in, t_out = 1.0, 0.0
                break
            continue
        t1, t2 = (-half[i] - la[i]) / d[i], (half[i] - la[i]) / d[i]
        t_in, t_out = max(t_in, min(t1, t2)), min(t_out, max(t1, t2))
    if t_in > t_out:  # apart: features
        best = min(_box_signed(la, half), _box_signed(lb, half))
        for axis, s1, s2 in _BOX_EDGES:
            others = [k for k in range(3) if k != axis]
            if not _reaches_edge_region(la, lb, half, others, (s1, s2)):
                continue
            p, q = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
            p[others[0]] = q[others[0]] = s1 * half[others[0]]
            p[others[1]] = q[others[1]] = s2 * half[others[1]]
            p[axis], q[axis] = -half[axis], half[axis]
            best = min(best, _segment_segment(la, lb, (p[0], p[1], p[2]), (q[0], q[1], q[2])))
        return best
    lines = [(la[i] - half[i], d[i]) for i in range(3)]
    lines += [(-la[i] - half[i], -d[i]) for i in range(3)]
    ts = [t_in, t_out]
    for k in range(6):
        for m in range(k + 1, 6):
            slope = lines[k][1] - lines[m][1]
            if slope != 0.0:
                t = (lines[m][0] - lines[k][0]) / slope
                if t_in < t < t_out:
                    ts.append(t)
    return min(max(c + s * t for c, s in lines) for t in ts)


def _segment_box(a: Vec, b: Vec, center: Vec, rotation: np.ndarray, half: Vec) -> float:
    """Signed distance of a segment from an oriented box, in the box's frame."""
    r = [[float(rotation[i, j]) for j in range(3)] for i in range(3)]

    def local(p: Vec) -> Vec:
        x = _sub(p, center)
        return (
            r[0][0] * x[0] + r[1][0] * x[1] + r[2][0] * x[2],
            r[0][1] * x[0] + r[1][1] * x[1] + r[2][1] * x[2],
            r[0][2] * x[0] + r[1][2] * x[1] + r[2][2] * x[2],
        )

    return _segment_box_local(local(a), local(b), half)


def _distance(a: Vec, b: Vec, radius: float, obstacle: Obstacle) -> float:
    """Closed forms for spheres, capsules, boxes and half-spaces; coal (capsule against the
    shape's exact geometry) for every other one, which the solver reaches through the shape's
    own code."""
    if isinstance(obstacle, HalfspaceObstacle):  # the lower end of the axis
        n = obstacle.normal
        return min(_dot(n, a), _dot(n, b)) - obstacle.offset - radius
    if not isinstance(obstacle, (SphereObstacle, CapsuleObstacle, BoxObstacle)):
        return _coal_capsule(a, b, radius, obstacle)
    if isinstance(obstacle, SphereObstacle):
        return _point_segment(obstacle.center, a, b) - radius - obstacle.radius
    if isinstance(obstacle, CapsuleObstacle):
        return _segment_segment(a, b, obstacle.start, obstacle.end) - radius - obstacle.radius
    assert isinstance(obstacle, BoxObstacle)
    w, x, y, z = obstacle.orientation
    s = 1.0 / (w * w + x * x + y * y + z * z)
    rotation = np.array(
        [
            [1 - 2 * s * (y * y + z * z), 2 * s * (x * y - w * z), 2 * s * (x * z + w * y)],
            [2 * s * (x * y + w * z), 1 - 2 * s * (x * x + z * z), 2 * s * (y * z - w * x)],
            [2 * s * (x * z - w * y), 2 * s * (y * z + w * x), 1 - 2 * s * (x * x + y * y)],
        ]
    )
    half = (obstacle.size[0] / 2, obstacle.size[1] / 2, obstacle.size[2] / 2)
    return _segment_box(a, b, obstacle.center, rotation, half) - radius


def _coal_capsule(a: Vec, b: Vec, radius: float, obstacle: Obstacle) -> float:
    from redres.spatial.meshes import import_coal, signed_distance

    coal = import_coal()
    axis = np.subtract(b, a)
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 0.0 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    pose[:3, 3] = 0.5 * (np.asarray(a) + np.asarray(b))
    geometry, placement = obstacle.coal_geometry(True)
    return signed_distance(coal.Capsule(radius, length), pose, geometry, placement)[0]


def _target_rotation(quat: np.ndarray) -> np.ndarray:
    w, x, y, z = (float(v) for v in quat / np.linalg.norm(quat))
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _angle(r: np.ndarray, rd: np.ndarray, free_axis: bool) -> float:
    if free_axis:
        u, v = r[:, 2], rd[:, 2]
        return math.atan2(float(np.linalg.norm(np.cross(u, v))), float(u @ v))
    rel = r.T @ rd
    sin = 0.5 * math.sqrt(
        (rel[2, 1] - rel[1, 2]) ** 2 + (rel[0, 2] - rel[2, 0]) ** 2 + (rel[1, 0] - rel[0, 1]) ** 2
    )
    return math.atan2(sin, 0.5 * (float(np.trace(rel)) - 1.0))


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

    pair_set = clearance_spec.collision
    exact = None if pair_set is None else ExactClearance(pair_set, scenario.obstacles)
    bodies = None  # capsule geometry: the tool bodies themselves (in the pair set otherwise)
    if exact is None and clearance_spec.tool_bodies and scenario.obstacles:
        names = tuple(o.name for o in scenario.obstacles)
        body_pairs = body_pair_set(clearance_spec.tool_bodies, names, n)
        bodies = ExactClearance(body_pairs, scenario.obstacles)

    def world(transform: np.ndarray, point: Vec) -> Vec:
        p = transform[:3, :3] @ np.asarray(point) + transform[:3, 3]
        return (float(p[0]), float(p[1]), float(p[2]))

    last = min(poses, scenario.n_poses)
    rows = range(len(traj)) if free_motion else range(figures.poses_done + 1, last + 1)
    kinematics = VerifierKinematics(model, spec.base_link, [joint.name for joint in moving])
    link_poses = kinematics.link_poses(traj[rows.start : rows.stop])
    for i in rows:
        q = [float(v) for v in traj[i]]

        def frame(link: str, row: int = i - rows.start) -> np.ndarray:
            return link_poses[link][row]

        tip = frame(spec.tip_link) @ tool
        if not free_motion:
            target = scenario.targets[i - 1]
            e_pos = float(np.linalg.norm(tip[:3, 3] - target[:3]))
            desired = _target_rotation(target[3:])
            e_rot = _angle(tip[:3, :3], desired, free_axis)
            figures.add_errors(i, e_pos, e_rot, pose_tolerance)
            if weld:
                angles = torch_angles(tip[:3, :3], desired, frames[i - 1])
                figures.add_weld_angles(i, angles, weld_limits)
        if exact is not None:
            _collision_clearance(figures, i, exact.pairs(frame))
        segments: list[tuple[Vec, Vec, float]] = []
        link_frames = [frame(spec.base_link)] + [frame(joint.child) for joint in moving]
        for k in range(n):
            start = world(link_frames[k + 1], (0.0, 0.0, 0.0))
            if k + 1 < n:
                following = moving[k + 1]
                end = world(frame(following.parent), tuple(following.origin[:3, 3]))
            else:
                end = world(tip, (0.0, 0.0, 0.0))
            if clearance_spec.link_radii:
                segments.append((start, end, clearance_spec.link_radii[k]))
            for link, fraction in clearance_spec.control_points:
                if link == k + 1:
                    point = _lerp(start, end, fraction)
                    segments.append((point, point, 0.0))
        for capsule in clearance_spec.capsules:
            if capsule.name:  # a tool body's capsule: the body itself is checked below
                continue
            transform = link_frames[capsule.link]
            segments.append(
                (world(transform, capsule.start), world(transform, capsule.end), capsule.radius)
            )
        if exact is None:
            clear = math.inf
            for obstacle in scenario.obstacles:
                for a, b, radius in segments:
                    clear = min(clear, _distance(a, b, radius, obstacle))
            figures.add_clearance(i, clear, d0)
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


def _range(joint: Any) -> tuple[float, float]:
    """A joint's ``(lower, upper)`` from the URDF; ``±inf`` for a continuous or unlimited one."""
    limit = joint.limit
    if joint.type == "continuous" or limit is None or limit.lower is None or limit.upper is None:
        return (-math.inf, math.inf)
    return (float(limit.lower), float(limit.upper))
