"""Reading spatial scenarios (``[robot] kind = "urdf"``) from TOML, validated at load time.

Called by :func:`redres.scenario.file.parse_scenario` for ``robot.kind = "urdf"``; every error
is one line naming the file, the key and the value (``scenario.schema.Table``). The schema
is in the README ("Spatial arms from URDF").
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from redres.scenario.package_data import PackageDataError, package_file
from redres.scenario.schema import Table, check_number, flag, read_poses
from redres.scenario.solver_table import TOP_KEYS, parse_solver
from redres.scenario.timing_spec import parse_timing, urdf_velocity_limits
from redres.spatial.collision_file import COLLISION_KEYS, collision_settings, robot_paths
from redres.spatial.obstacles import Obstacle
from redres.spatial.paths import (
    approach_and_retract,
    circle_path_3d,
    direction_orientation,
    line_path_3d,
)
from redres.spatial.rotations import quaternion_to_matrix
from redres.spatial.scenario import (
    CapsuleSpec,
    SpatialClearanceSpec,
    SpatialScenario,
    SpatialToleranceSpec,
    UrdfRobotSpec,
)
from redres.spatial.shapes import parse_obstacle
from redres.spatial.tool_bodies import attach_tool_bodies
from redres.spatial.urdf import UrdfError, load_chain
from redres.spatial.weld_angles import NoPathFrame, path_frames

POSE_HEADER = ["x", "y", "z", "qw", "qx", "qy", "qz"]
APPROACH_KEYS = ("approach", "retract")
"""``[path]`` keys: metres along the tool axis onto the first pose and off the last."""


def parse_spatial_scenario(root: Table, text: str, base_dir: Path | None) -> SpatialScenario:
    """Build a :class:`SpatialScenario` from the parsed root table of a scenario file."""
    folder = base_dir or Path.cwd()
    root.reject_unknown(TOP_KEYS)
    robot = _robot(root.table("robot"), folder)
    path_table = root.table("path")
    targets = _path(path_table, folder)
    approach = path_table.number("approach", 0.0, at_least=0.0)
    retract = path_table.number("retract", 0.0, at_least=0.0)
    seam = None
    if approach > 0 or retract > 0:  # solved and verified like the seam's own poses
        targets, seam = approach_and_retract(targets, approach, retract)
    tolerance = _tolerance(root.table("tolerance"), targets)
    obstacles = _obstacles(root, folder)
    clearance_table = root.table("clearance") if root.has("clearance") else None
    clearance = _clearance(clearance_table, robot, obstacles)
    clearance = attach_tool_bodies(root, folder, robot, obstacles, clearance)
    solver = parse_solver(root.table("solver", {}), robot.n_joints)
    poses_file = None
    if path_table.data.get("kind") == "poses" and path_table.has("file"):
        poses_file = str((folder / path_table.data["file"]).resolve())
    source = root.source
    scenario = SpatialScenario(
        name=root.string("name", default=Path(source).stem if base_dir else source),
        robot=robot,
        targets=targets,
        tolerance=tolerance,
        obstacles=obstacles,
        clearance=clearance,
        solver=solver,
        seed=root.integer("seed", 0, at_least=0),
        source=source,
        text=text,
        poses_file=poses_file,
        seam=seam,
        timing=parse_timing(
            root,
            robot.n_joints,
            urdf_velocity_limits(robot.urdf_path, robot.joint_names),
            robot.joint_names,
        ),
        data_files=_data_files(base_dir, robot, obstacles, clearance),
    )
    return scenario


def _data_files(
    base_dir: Path | None,
    robot: UrdfRobotSpec,
    obstacles: tuple[Obstacle, ...],
    clearance: SpatialClearanceSpec,
) -> tuple[tuple[str, str], ...]:
    """The files a result folder needs beside ``scenario.toml`` to load it again: those below
    the scenario's folder (others are found where they are)."""
    if base_dir is None:
        return ()
    named = [str(getattr(o, "file", "")) for o in obstacles] + [robot.srdf]
    if clearance.collision is not None:
        named += [e.file for e in clearance.collision.elements]
    named += [b.element.file for b in clearance.tool_bodies]
    folder = base_dir.resolve()
    found: dict[str, str] = {}
    for name in named:
        if name and Path(name).is_relative_to(folder):
            found[str(Path(name).relative_to(folder))] = name
    return tuple(sorted(found.items()))


def _urdf_path(table: Table, folder: Path) -> tuple[Path, tuple[str, str]]:
    if table.has("file") == table.has("package"):
        raise table.error("file", "give exactly one of 'file' (a path) or 'package' (a resource)")
    if table.has("file"):
        name = table.string("file")
        path = Path(name) if Path(name).is_absolute() else folder / name
        if not path.is_file():
            raise table.error("file", "no such URDF file", name)
        return path.resolve(), ("file", name)
    value = table.string("package")
    try:  # found without importing the package: a scenario file runs no code
        resource = package_file(value)
    except PackageDataError as error:
        raise table.error("package", str(error), value) from None
    return resource, ("package", value)


def _robot(table: Table, folder: Path) -> UrdfRobotSpec:
    table.reject_unknown(
        (
            "kind",
            "file",
            "package",
            "base_link",
            "tip_link",
            "initial_joints",
            "tool_xyz",
            "tool_rpy_deg",
            "package_dirs",
            "srdf",
            "home",
        )
    )
    path, source_key = _urdf_path(table, folder)
    package_dirs, srdf = robot_paths(table, folder)
    base_link, tip_link = table.string("base_link"), table.string("tip_link")
    try:
        chain = load_chain(path, base_link, tip_link)
    except UrdfError as error:  # a wrong link name is that key's fault, not the file's
        key = error.link_key or source_key[0]
        value = table.raw(key) if error.link_key else None
        raise table.error(key, str(error).replace(str(path) + ": ", ""), value) from None
    n = chain.n_joints
    # "ik", "free" or absent: solved once the path is known (redres.scenario.start)
    if table.raw("initial_joints", "free") in ("ik", "free"):
        lo, hi = chain.limits[:, 0], chain.limits[:, 1]
        middle = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
        initial = tuple(float(v) for v in middle)
    else:
        initial = table.numbers("initial_joints", length=n)
    for k, (lo, hi) in enumerate(chain.limits):
        if not lo <= initial[k] <= hi:
            raise table.error(
                f"initial_joints[{k}]",
                f"outside joint {chain.joint_names[k]}'s limits [{lo:g}, {hi:g}]",
                initial[k],
            )
    home: tuple[float, ...] = ()
    if table.has("home"):  # the timed output starts and ends there (redres.timing.home)
        home = tuple(table.numbers("home", length=n))
        for k, (lo, hi) in enumerate(chain.limits):
            if not lo <= home[k] <= hi:
                raise table.error(
                    f"home[{k}]",
                    f"outside joint {chain.joint_names[k]}'s limits [{lo:g}, {hi:g}]",
                    home[k],
                )
    return UrdfRobotSpec(
        urdf_path=str(path),
        home=home,
        base_link=base_link,
        tip_link=tip_link,
        initial_joints=tuple(initial),
        joint_names=chain.joint_names,
        joint_limits=tuple((float(lo), float(hi)) for lo, hi in chain.limits),
        source_key=source_key,
        package_dirs=package_dirs,
        srdf=srdf,
        tool=_tool(table),
    )


def _tool(table: Table) -> tuple[float, ...]:
    """``tool_xyz`` [m] and ``tool_rpy_deg`` [deg] as ``(x, y, z, r, p, y)`` [m, rad]."""
    if not table.has("tool_xyz") and not table.has("tool_rpy_deg"):
        return ()
    xyz = table.numbers("tool_xyz", [0.0, 0.0, 0.0], length=3)
    rpy = table.numbers("tool_rpy_deg", [0.0, 0.0, 0.0], length=3)
    return tuple(float(v) for v in xyz) + tuple(math.radians(v) for v in rpy)


def _quaternion(table: Table, name: str, default: object = None) -> np.ndarray:
    if default is not None and not table.has(name):
        return np.asarray(default, dtype=float)
    quat = np.array(table.numbers(name, length=4))
    norm = float(np.linalg.norm(quat))
    if norm < 1e-9:
        raise table.error(name, "quaternion (w, x, y, z) must not be zero", list(quat))
    return quat / norm


def _direction(table: Table, name: str) -> np.ndarray:
    vector = np.array(table.numbers(name, length=3))
    if float(np.linalg.norm(vector)) < 1e-12:
        raise table.error(name, "must not be the zero vector", list(vector))
    return vector


def _pose(table: Table, name: str) -> np.ndarray:
    pose = np.array(table.numbers(name, length=7))
    if float(np.linalg.norm(pose[3:])) < 1e-9:
        raise table.error(name, "quaternion part (qw, qx, qy, qz) must not be zero", list(pose))
    return pose


def _orientation(table: Table) -> np.ndarray:
    if table.has("orientation") == table.has("tool_direction"):
        raise table.error(
            "orientation", "give exactly one of 'orientation' [w, x, y, z] or 'tool_direction'"
        )
    if table.has("orientation"):
        return _quaternion(table, "orientation")
    return direction_orientation(_direction(table, "tool_direction"))


def _path(table: Table, folder: Path) -> np.ndarray:
    kind = table.string("kind", ("circle", "line", "poses"))
    if kind == "circle":
        table.reject_unknown(
            (
                "kind",
                "center",
                "normal",
                "radius",
                "steps",
                "start_angle_deg",
                "step_deg",
                "start_direction",
                "orientation",
                "tool_direction",
                "include_start",
                *APPROACH_KEYS,
            )
        )
        steps = table.integer("steps", at_least=1, at_most=1_000_000)
        step = None
        if table.has("step_deg"):
            step_deg = table.number("step_deg")
            if step_deg == 0:
                raise table.error("step_deg", "must not be 0", step_deg)
            if abs(step_deg) > 360:  # more than a turn between poses: a typo, or degrees for turns
                raise table.error("step_deg", "must be at most 360 in size", step_deg)
            step = math.radians(step_deg)
        normal = _direction(table, "normal")
        start = _direction(table, "start_direction") if table.has("start_direction") else None
        if start is not None and np.linalg.norm(np.cross(start, normal)) < 1e-9 * np.linalg.norm(
            start
        ):
            raise table.error("start_direction", "must not be parallel to the normal", list(start))
        return circle_path_3d(
            center=np.array(table.numbers("center", length=3)),
            normal=normal,
            radius=table.number("radius", above=0.0),
            steps=steps,
            orientation=_orientation(table),
            start_angle=math.radians(table.number("start_angle_deg", 0.0)),
            step=step,
            start_direction=start,
            include_start=flag(table, "include_start"),
        )
    if kind == "line":
        table.reject_unknown(("kind", "start", "end", "steps", "include_start", *APPROACH_KEYS))
        return line_path_3d(
            _pose(table, "start"),
            _pose(table, "end"),
            table.integer("steps", at_least=1, at_most=1_000_000),
            include_start=flag(table, "include_start"),
        )
    poses = read_poses(table, folder, POSE_HEADER)
    norms = np.linalg.norm(poses[:, 3:], axis=1)
    if np.any(norms < 1e-9):
        bad = int(np.argmax(norms < 1e-9))
        raise table.error("poses", f"pose {bad + 1}: quaternion must not be zero")
    poses[:, 3:] /= norms[:, None]
    return poses


def _tolerance(table: Table, targets: np.ndarray) -> SpatialToleranceSpec:
    table.reject_unknown(TOLERANCE_KEYS)
    free_axis = table.raw("free_axis", False)
    if not isinstance(free_axis, bool):
        raise table.error("free_axis", "must be true or false", free_axis)
    position = table.number("position", above=0.0)
    if not table.all_or_none(WELD_KEYS):
        return SpatialToleranceSpec(
            position=position,
            orientation=math.radians(table.number("orientation_deg", above=0.0, at_most=180.0)),
            free_axis=free_axis,
        )
    # measured from the desired axis: up to a right angle
    travel, work = (math.radians(table.number(k, above=0.0, below=90.0)) for k in WELD_KEYS)
    twist = None
    if free_axis and table.has("orientation_deg"):
        raise table.error(
            "orientation_deg",
            "not with travel_angle_deg and work_angle_deg and free_axis = true (they replace "
            "the cone; the rotation about the torch axis is free)",
            table.raw("orientation_deg"),
        )
    if not free_axis:
        if not table.has("orientation_deg"):
            raise table.error(
                "orientation_deg",
                "missing: with travel_angle_deg and work_angle_deg and free_axis = false it "
                "bounds the rotation about the torch axis",
            )
        twist = math.radians(table.number("orientation_deg", above=0.0, at_most=180.0))
    try:  # the path frame of every pose exists (checked here, at load)
        rotations = quaternion_to_matrix(targets[:, 3:])
        path_frames(targets[:, :3], rotations[:, :, 2])
    except NoPathFrame as error:
        raise table.error(WELD_KEYS[0], f"the path has no travel direction: {error}") from None
    return SpatialToleranceSpec(
        position=position,
        orientation=min(travel, work, math.inf if twist is None else twist),
        free_axis=free_axis,
        travel_angle=travel,
        work_angle=work,
        twist_angle=twist,
    )


WELD_KEYS = ("travel_angle_deg", "work_angle_deg")
"""The welder's two angles, given together (:mod:`redres.spatial.weld_angles`)."""
TOLERANCE_KEYS = ("position", "orientation_deg", "free_axis", *WELD_KEYS)
"""``[tolerance]`` keys of a URDF scenario."""


def _obstacles(root: Table, folder: Path) -> tuple[Obstacle, ...]:
    value = root.raw("obstacles", [])
    if not isinstance(value, list):
        raise root.error("obstacles", "must be an array of tables ([[obstacles]])", value)
    result: list[Obstacle] = []
    for k, item in enumerate(value):
        table = Table(root.source, f"obstacles[{k}]", item)
        obstacle = parse_obstacle(table, folder)
        if any(other.name == obstacle.name for other in result):
            raise table.error("name", "another obstacle has this name", obstacle.name)
        result.append(obstacle)
    return tuple(result)


def _link_number(table: Table, key: str, value: object, n: int, lowest: int = 1) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not lowest <= value <= n:
        raise table.error(key, f"must be a link number {lowest}..{n}", value)
    return value


def _clearance(
    table: Table | None, robot: UrdfRobotSpec, obstacles: tuple[Obstacle, ...]
) -> SpatialClearanceSpec:
    if table is None:
        return SpatialClearanceSpec(0.0)
    table.reject_unknown(
        ("min_distance", "link_radii", "control_points", "capsules") + COLLISION_KEYS
    )
    min_distance = table.number("min_distance", at_least=0.0)
    collision = collision_settings(table, robot, obstacles, min_distance)
    n = robot.n_joints
    radii = table.numbers("link_radii", [], at_least=0.0)
    if radii and len(radii) != n:
        raise table.error("link_radii", f"must have one radius per link ({n})", list(radii))
    points = []
    for k, row in enumerate(table.rows("control_points", 2, [])):
        link = _link_number(table, f"control_points[{k}][0]", row[0], n)
        fraction = check_number(table, f"control_points[{k}][1]", row[1], at_least=0.0, at_most=1.0)
        points.append((link, fraction))
    capsules = []
    raw = table.raw("capsules", [])
    if not isinstance(raw, list):
        raise table.error("capsules", "must be an array of tables ([[clearance.capsules]])", raw)
    for k, item in enumerate(raw):
        sub = Table(table.source, table.key(f"capsules[{k}]"), item)
        sub.reject_unknown(("link", "start", "end", "radius"))
        link = _link_number(sub, "link", sub.raw("link"), n, lowest=0)
        s, e = sub.numbers("start", length=3), sub.numbers("end", length=3)
        radius = sub.number("radius", at_least=0.0)
        capsules.append(CapsuleSpec(link, (s[0], s[1], s[2]), (e[0], e[1], e[2]), radius))
    fitted = collision.pop("fitted", ())
    return SpatialClearanceSpec(
        min_distance=min_distance,
        control_points=tuple(points),
        link_radii=tuple(radii),
        capsules=tuple(capsules) + fitted,  # type: ignore[operator]
        **collision,  # type: ignore[arg-type]
    )
