"""Reading spatial scenarios (``[robot] kind = "urdf"``) from TOML, validated at load time.

Called by :func:`redres.scenario_file.parse_scenario` for ``robot.kind = "urdf"``; every error
is one line naming the file, the key and the value (:class:`redres.schema.Table`). The schema
is in the README ("Spatial arms from URDF").
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np

from redres.schema import Table, check_number, read_poses
from redres.spatial.obstacles import BoxObstacle, CapsuleObstacle, Obstacle, SphereObstacle
from redres.spatial.paths import circle_path_3d, direction_orientation, line_path_3d
from redres.spatial.scenario import (
    CapsuleSpec,
    SpatialClearanceSpec,
    SpatialScenario,
    SpatialToleranceSpec,
    UrdfRobotSpec,
)
from redres.spatial.urdf import UrdfError, load_chain

POSE_HEADER = ["x", "y", "z", "qw", "qx", "qy", "qz"]
SPATIAL_METHODS = (
    "pattern_search",
    "gradient_projection",
    "extended_jacobian",
    "slsqp",
    "sampled_dynamic_programming",
    "self_motion",
    "dynamic_programming",
)
"""Methods that handle a spatial arm; the others are refused at load time and by the runner.

Pattern search only sees objective, constraints and bounds; the Jacobian baselines take the
task error and clearance gradients from ``SpatialProblem.task_residual`` / ``task_jacobian`` /
``clearance_jacobian`` (:class:`redres.solvers.baselines.gradients.FirstOrderModel`).
``self_motion`` and ``dynamic_programming`` run on every IK branch of the redundant
coordinates (:mod:`redres.spatial.self_motion_param`). ``reduced_pattern_search`` (planar
closed form) is refused, and so is ``genetic``, not yet tried on spatial arms.
"""


def parse_spatial_scenario(root: Table, text: str, base_dir: Path | None) -> SpatialScenario:
    """Build a :class:`SpatialScenario` from the parsed root table of a scenario file."""
    from redres.scenario_file import _TOP_KEYS, _solver

    folder = base_dir or Path.cwd()
    root.reject_unknown(_TOP_KEYS)
    robot = _robot(root.table("robot"), folder)
    path_table = root.table("path")
    targets = _path(path_table, folder)
    tolerance = _tolerance(root.table("tolerance"))
    obstacles = _obstacles(root)
    clearance = _clearance(root.table("clearance") if root.has("clearance") else None, robot)
    solver = _solver(root.table("solver", {}), robot)  # type: ignore[arg-type]
    if solver.method not in SPATIAL_METHODS:
        raise root.table("solver").error(
            "method",
            f"cannot handle a spatial (URDF) arm (spatial methods: {', '.join(SPATIAL_METHODS)})",
            solver.method,
        )
    poses_file = None
    if path_table.data.get("kind") == "poses" and path_table.has("file"):
        poses_file = str((folder / path_table.data["file"]).resolve())
    source = root.source
    return SpatialScenario(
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
    )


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
    package, sep, inner = value.partition(":")
    if not sep or not package or not inner:
        raise table.error("package", "must look like 'python.package:path/in/it.urdf'", value)
    try:
        resource = resources.files(package) / inner
    except ModuleNotFoundError:
        raise table.error("package", f"no Python package {package!r}", value) from None
    if not resource.is_file():
        raise table.error("package", "no such resource", value)
    return Path(str(resource)), ("package", value)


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
        )
    )
    path, source_key = _urdf_path(table, folder)
    base_link, tip_link = table.string("base_link"), table.string("tip_link")
    try:
        chain = load_chain(path, base_link, tip_link)
    except UrdfError as error:
        raise table.error(source_key[0], str(error).replace(str(path) + ": ", "")) from None
    n = chain.n_joints
    initial = table.numbers("initial_joints", length=n)
    for k, (lo, hi) in enumerate(chain.limits):
        if not lo <= initial[k] <= hi:
            raise table.error(
                f"initial_joints[{k}]",
                f"outside joint {chain.joint_names[k]}'s limits [{lo:g}, {hi:g}]",
                initial[k],
            )
    return UrdfRobotSpec(
        urdf_path=str(path),
        base_link=base_link,
        tip_link=tip_link,
        initial_joints=tuple(initial),
        joint_names=chain.joint_names,
        joint_limits=tuple((float(lo), float(hi)) for lo, hi in chain.limits),
        source_key=source_key,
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
            )
        )
        steps = table.integer("steps", at_least=1, at_most=1_000_000)
        step = None
        if table.has("step_deg"):
            step_deg = table.number("step_deg")
            if step_deg == 0:
                raise table.error("step_deg", "must not be 0", step_deg)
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
        )
    if kind == "line":
        table.reject_unknown(("kind", "start", "end", "steps"))
        return line_path_3d(
            _pose(table, "start"),
            _pose(table, "end"),
            table.integer("steps", at_least=1, at_most=1_000_000),
        )
    poses = read_poses(table, folder, POSE_HEADER)
    norms = np.linalg.norm(poses[:, 3:], axis=1)
    if np.any(norms < 1e-9):
        bad = int(np.argmax(norms < 1e-9))
        raise table.error("poses", f"pose {bad + 1}: quaternion must not be zero")
    poses[:, 3:] /= norms[:, None]
    return poses


def _tolerance(table: Table) -> SpatialToleranceSpec:
    table.reject_unknown(("position", "orientation_deg", "free_axis"))
    free_axis = table.raw("free_axis", False)
    if not isinstance(free_axis, bool):
        raise table.error("free_axis", "must be true or false", free_axis)
    return SpatialToleranceSpec(
        position=table.number("position", above=0.0),
        orientation=math.radians(table.number("orientation_deg", above=0.0, at_most=180.0)),
        free_axis=free_axis,
    )


def _obstacles(root: Table) -> tuple[Obstacle, ...]:
    value = root.raw("obstacles", [])
    if not isinstance(value, list):
        raise root.error("obstacles", "must be an array of tables ([[obstacles]])", value)
    result: list[Obstacle] = []
    for k, item in enumerate(value):
        table = Table(root.source, f"obstacles[{k}]", item)
        kind = table.string("kind", ("sphere", "capsule", "box"))
        if kind == "sphere":
            table.reject_unknown(("kind", "center", "radius"))
            c = table.numbers("center", length=3)
            result.append(SphereObstacle((c[0], c[1], c[2]), table.number("radius", above=0.0)))
        elif kind == "capsule":
            table.reject_unknown(("kind", "start", "end", "radius"))
            s, e = table.numbers("start", length=3), table.numbers("end", length=3)
            result.append(
                CapsuleObstacle(
                    (s[0], s[1], s[2]), (e[0], e[1], e[2]), table.number("radius", above=0.0)
                )
            )
        else:
            table.reject_unknown(("kind", "center", "size", "orientation"))
            c = table.numbers("center", length=3)
            size = table.numbers("size", length=3, above=0.0)
            w, x, y, z = _quaternion(table, "orientation", (1.0, 0.0, 0.0, 0.0))
            result.append(
                BoxObstacle((c[0], c[1], c[2]), (size[0], size[1], size[2]), (w, x, y, z))
            )
    return tuple(result)


def _link_number(table: Table, key: str, value: object, n: int, lowest: int = 1) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not lowest <= value <= n:
        raise table.error(key, f"must be a link number {lowest}..{n}", value)
    return value


def _clearance(table: Table | None, robot: UrdfRobotSpec) -> SpatialClearanceSpec:
    if table is None:
        return SpatialClearanceSpec(0.0)
    table.reject_unknown(("min_distance", "link_radii", "control_points", "capsules"))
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
    return SpatialClearanceSpec(
        min_distance=table.number("min_distance", at_least=0.0),
        control_points=tuple(points),
        link_radii=tuple(radii),
        capsules=tuple(capsules),
    )
