"""Reading the planar parts of a scenario file into a :class:`PlanarScenario`.

The schema is documented in the README; every field is validated here, at load time, so a
bad file fails before any solving with a one-line message naming the file, the key and the
value.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from redres.planar.obstacles import PlanarObstacle, parse_obstacle
from redres.planar.paths import circle_path, line_path
from redres.planar.scenario import PlanarScenario, RobotSpec
from redres.planar.scene_check import check_obstacles_against_scene
from redres.scenario.model import ClearanceSpec, ToleranceSpec
from redres.scenario.schema import Table, check_number, flag, read_poses
from redres.scenario.solver_table import TOP_KEYS, parse_solver
from redres.scenario.timing_spec import parse_timing


def parse_planar_scenario(root: Table, text: str, base_dir: Path | None) -> PlanarScenario:
    """Build a :class:`PlanarScenario` from the parsed root table of a scenario file."""
    source = root.source
    root.reject_unknown(TOP_KEYS)
    if root.has("tool"):  # tool bodies are 3-D
        raise root.error("tool", "tool bodies ([[tool.bodies]]) apply to URDF arms only")
    robot = _robot(root.table("robot"))
    targets = _path(root.table("path"), base_dir or Path.cwd())
    tolerance = _tolerance(root.table("tolerance"))
    obstacles = _obstacles(root)
    check_obstacles_against_scene(root.source, robot.base, targets, obstacles)
    clearance = _clearance(root.table("clearance", None) if root.has("clearance") else None, robot)
    _check_lengths_against_reach(root, robot, tolerance, clearance)
    solver = parse_solver(root.table("solver", {}), robot.n_joints)
    seed = root.integer("seed", 0, at_least=0)
    name = root.string("name", default=Path(source).stem if base_dir else source)
    path_table = root.table("path")
    poses_file = None
    if path_table.data.get("kind") == "poses" and path_table.has("file"):
        poses_file = str(((base_dir or Path.cwd()) / path_table.data["file"]).resolve())
    scenario = PlanarScenario(
        name=name,
        robot=robot,
        targets=targets,
        tolerance=tolerance,
        obstacles=obstacles,
        clearance=clearance,
        solver=solver,
        seed=seed,
        source=source,
        text=text,
        poses_file=poses_file,
        timing=parse_timing(root, robot.n_joints),
    )
    return scenario


def _robot(table: Table) -> RobotSpec:
    table.reject_unknown(("kind", "link_lengths", "base", "initial_joints", "joint_limits"))
    table.string("kind", ("planar", "urdf"), default="planar")
    lengths = table.numbers("link_lengths", min_length=3, above=0.0)
    base = table.numbers("base", [0.0, 0.0], length=2)
    # "ik", "free" or absent: solved once the path is known (redres.scenario.start)
    ik_start = table.raw("initial_joints", "free") in ("ik", "free")
    initial = (
        (0.0,) * len(lengths) if ik_start else table.numbers("initial_joints", length=len(lengths))
    )
    limits = None
    if table.has("joint_limits"):
        rows = table.rows("joint_limits", 2)
        if len(rows) != len(lengths):
            raise table.error(
                "joint_limits", f"must have one [lo, hi] row per joint ({len(lengths)})", len(rows)
            )
        parsed = []
        for k, (lo, hi) in enumerate(rows):
            key = f"joint_limits[{k}]"
            lo_f = check_number(table, f"{key}[0]", lo)
            hi_f = check_number(table, f"{key}[1]", hi)
            if not lo_f < hi_f:
                raise table.error(key, "lower limit must be < upper limit", [lo, hi])
            if not ik_start and not lo_f <= initial[k] <= hi_f:
                raise table.error(
                    key, f"initial joint {k + 1} ({initial[k]:g} rad) is outside", [lo, hi]
                )
            parsed.append((lo_f, hi_f))
        limits = tuple(parsed)
    return RobotSpec(tuple(lengths), (base[0], base[1]), tuple(initial), limits)


def _path(table: Table, base_dir: Path) -> np.ndarray:
    kind = table.string("kind", ("circle", "line", "poses"))
    if kind == "circle":
        table.reject_unknown(
            (
                "kind",
                "center",
                "radius",
                "start_angle_deg",
                "step_deg",
                "steps",
                "orientation_offset",
                "include_start",
            )
        )
        step_deg = table.number("step_deg")
        if step_deg == 0:
            raise table.error("step_deg", "must not be 0", step_deg)
        if abs(step_deg) > 360:  # more than a turn between poses: a typo, or degrees for turns
            raise table.error("step_deg", "must be at most 360 in size", step_deg)
        return circle_path(
            center=np.array(table.numbers("center", length=2)),
            radius=table.number("radius", above=0.0),
            start_angle=math.radians(table.number("start_angle_deg", 0.0)),
            step=math.radians(step_deg),
            steps=table.integer("steps", at_least=1, at_most=1_000_000),
            orientation_offset=table.number("orientation_offset", 0.0),
            include_start=flag(table, "include_start"),
        )
    if kind == "line":
        table.reject_unknown(("kind", "start", "end", "steps", "include_start"))
        return line_path(
            np.array(table.numbers("start", length=3)),
            np.array(table.numbers("end", length=3)),
            table.integer("steps", at_least=1, at_most=1_000_000),
            include_start=flag(table, "include_start"),
        )
    return read_poses(table, base_dir, ("x", "y", "phi"))


def _tolerance(table: Table) -> ToleranceSpec:
    table.reject_unknown(("position", "orientation_deg"))
    return ToleranceSpec(
        position=table.number("position", above=0.0),
        orientation=math.radians(table.number("orientation_deg", above=0.0, at_most=180.0)),
    )


def _check_lengths_against_reach(
    root: Table, robot: RobotSpec, tolerance: ToleranceSpec, clearance: ClearanceSpec
) -> None:
    """A tolerance or a clearance as long as the whole arm is a unit slip (mm written for m).

    Such a scenario would run: a 1 m tolerance on a 0.39 m arm is met anywhere, and a 15 m
    clearance fails at pose 1 with a message about the search, not about the file.
    """
    reach = sum(robot.link_lengths)
    limit = f"must be < the arm's reach {reach:g} m (lengths are in metres)"
    if tolerance.position >= reach:
        table = root.table("tolerance")
        raise table.error("position", limit, table.raw("position"))
    if clearance.min_distance >= reach:
        table = root.table("clearance")
        raise table.error("min_distance", limit, table.raw("min_distance"))


def _obstacles(root: Table) -> tuple[PlanarObstacle, ...]:
    value = root.raw("obstacles", [])
    if not isinstance(value, list):
        raise root.error("obstacles", "must be an array of tables ([[obstacles]])", value)
    return tuple(
        parse_obstacle(Table(root.source, f"obstacles[{k}]", item), k)
        for k, item in enumerate(value)
    )


def _clearance(table: Table | None, robot: RobotSpec) -> ClearanceSpec:
    if table is None:
        return ClearanceSpec(0.0)
    table.reject_unknown(("min_distance", "control_points", "links"))
    n = robot.n_joints
    points = []
    for k, row in enumerate(table.rows("control_points", 2, [])):
        link, fraction = row
        if not isinstance(link, int) or isinstance(link, bool) or not 1 <= link <= n:
            raise table.error(f"control_points[{k}][0]", f"must be a link number 1..{n}", link)
        fraction_f = check_number(
            table, f"control_points[{k}][1]", fraction, at_least=0.0, at_most=1.0
        )
        points.append((link, fraction_f))
    links = []
    raw_links = table.raw("links", [])
    if not isinstance(raw_links, list):
        raise table.error("links", "must be an array of link numbers", raw_links)
    for k, link in enumerate(raw_links):
        if not isinstance(link, int) or isinstance(link, bool) or not 1 <= link <= n:
            raise table.error(f"links[{k}]", f"must be a link number 1..{n}", link)
        links.append(link)
    return ClearanceSpec(
        min_distance=table.number("min_distance", at_least=0.0),
        control_points=tuple(points),
        links=tuple(links),
    )
