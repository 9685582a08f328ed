"""Reading scenario files (TOML) and the built-in scenarios into :class:`Scenario` objects.

The schema is documented in the README; every field is validated here, at load time, so a
bad file fails before any solving with a one-line message naming the file, the key and the
value.
"""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from redres.errors import OptionError, ScenarioError, UnknownNameError
from redres.obstacles import CircleObstacle
from redres.paths import circle_path, line_path
from redres.scenario import (
    ClearanceSpec,
    RobotSpec,
    Scenario,
    SolverSpec,
    ToleranceSpec,
)
from redres.schema import Table, check_number, read_poses

_TOP_KEYS = ("name", "seed", "robot", "path", "tolerance", "obstacles", "clearance", "solver")


def builtin_names() -> list[str]:
    """Names of the scenarios shipped with redres."""
    folder = resources.files("redres") / "scenarios"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    """The TOML text of a built-in scenario."""
    if name not in builtin_names():
        raise UnknownNameError("scenario", name, builtin_names())
    return (resources.files("redres") / "scenarios" / f"{name}.toml").read_text(encoding="utf-8")


def load_scenario(name_or_path: str | os.PathLike[str] = "paper-circle") -> Scenario:
    """Load a scenario from a TOML file, or a built-in scenario by name."""
    text_name = os.fspath(name_or_path)
    path = Path(text_name)
    if not path.exists() and not text_name.endswith(".toml") and os.sep not in text_name:
        return parse_scenario(builtin_text(text_name), source=f"<builtin {text_name}>")
    text = read_text_file(path, text_name, "<file>")
    return parse_scenario(text, source=text_name, base_dir=path.parent)


def read_text_file(path: Path, source: str, key: str) -> str:
    """The UTF-8 text of a regular file (a byte-order mark dropped), or a one-line error.

    A FIFO or a device would block or never end, so only regular files are read.

    Raises:
        ScenarioError: naming ``source`` and ``key``: no such file, not a regular file, not
            UTF-8 (with the byte offset), or unreadable.
    """
    try:
        if not path.exists():
            raise ScenarioError(source, key, "no such file")
        if not path.is_file():
            raise ScenarioError(source, key, "not a regular file (a FIFO or a device?)")
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as error:
        raise ScenarioError(
            source, key, f"not UTF-8 text (byte {error.start}: {error.reason})"
        ) from None
    except OSError as error:
        raise ScenarioError(source, key, f"cannot be read ({error.strerror})") from None


def parse_scenario(text: str, source: str = "<string>", base_dir: Path | None = None) -> Scenario:
    """Parse and validate scenario TOML text."""
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(source, "<toml>", f"invalid TOML: {error}") from None
    except RecursionError:
        raise ScenarioError(source, "<toml>", "arrays or tables nested too deeply") from None
    root = Table(source, "", data)
    robot_data = data.get("robot")
    if isinstance(robot_data, dict) and robot_data.get("kind") == "urdf":
        from redres.spatial.scenario_file import parse_spatial_scenario  # needs yourdfpy

        return parse_spatial_scenario(root, text, base_dir)
    root.reject_unknown(_TOP_KEYS)
    robot = _robot(root.table("robot"))
    targets = _path(root.table("path"), base_dir or Path.cwd())
    tolerance = _tolerance(root.table("tolerance"))
    obstacles = _obstacles(root)
    clearance = _clearance(root.table("clearance", None) if root.has("clearance") else None, robot)
    _check_lengths_against_reach(root, robot, tolerance, clearance)
    solver = _solver(root.table("solver", {}), robot)
    seed = root.integer("seed", 0, at_least=0)
    name = root.string("name", default=Path(source).stem if base_dir else source)
    path_table = root.table("path")
    poses_file = None
    if path_table.data.get("kind") == "poses" and path_table.has("file"):
        poses_file = str(((base_dir or Path.cwd()) / path_table.data["file"]).resolve())
    return Scenario(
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
    )


def _robot(table: Table) -> RobotSpec:
    table.reject_unknown(("kind", "link_lengths", "base", "initial_joints", "joint_limits"))
    table.string("kind", ("planar", "urdf"), default="planar")
    lengths = table.numbers("link_lengths", min_length=3, above=0.0)
    base = table.numbers("base", [0.0, 0.0], length=2)
    initial = table.numbers("initial_joints", length=len(lengths))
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
            if not lo_f <= initial[k] <= hi_f:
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
        )
    if kind == "line":
        table.reject_unknown(("kind", "start", "end", "steps"))
        return line_path(
            np.array(table.numbers("start", length=3)),
            np.array(table.numbers("end", length=3)),
            table.integer("steps", at_least=1, at_most=1_000_000),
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


def _obstacles(root: Table) -> tuple[CircleObstacle, ...]:
    value = root.raw("obstacles", [])
    if not isinstance(value, list):
        raise root.error("obstacles", "must be an array of tables ([[obstacles]])", value)
    result = []
    for k, item in enumerate(value):
        table = Table(root.source, f"obstacles[{k}]", item)
        table.reject_unknown(("kind", "center", "radius"))
        table.string("kind", ("circle",), default="circle")
        center = table.numbers("center", length=2)
        result.append(CircleObstacle((center[0], center[1]), table.number("radius", above=0.0)))
    return tuple(result)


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


def _solver(table: Table, robot: RobotSpec) -> SolverSpec:
    table.reject_unknown(("method", "norm", "step_bounds_deg", "options"))
    method = table.string("method", default="pattern_search")
    norm_raw: Any = table.raw("norm", 1)
    if norm_raw not in (1, 2, "inf") or isinstance(norm_raw, bool):
        raise table.error("norm", 'must be 1, 2 or "inf"', norm_raw)
    step_bounds = None
    if table.has("step_bounds_deg"):
        degrees = table.numbers("step_bounds_deg", length=robot.n_joints, above=0.0)
        step_bounds = tuple(math.radians(d) for d in degrees)
    options = table.table("options", {}).data
    _check_method_and_options(table, method, options)
    return SolverSpec(method=method, norm=norm_raw, step_bounds=step_bounds, options=dict(options))


def _check_method_and_options(table: Table, method: str, options: dict[str, Any]) -> None:
    """Fail at load time on an unknown method or a bad option, naming the key."""
    from redres import methods  # the registry imports the solvers: only load it when needed

    if method not in methods.METHODS:
        close = difflib.get_close_matches(method, methods.method_names(), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise table.error(
            "method", f"unknown method{hint} (valid: {', '.join(methods.method_names())})", method
        )
    try:
        methods.make_options(method, options)
    except UnknownNameError as error:
        raise table.error(f"options.{error.name}", str(error)) from None
    except OptionError as error:
        raise table.error(
            f"options.{error.name}", str(error).split(" (got")[0], error.value
        ) from None
