"""What the runner does differently for a spatial scenario: method check, problem, file copies."""

from __future__ import annotations

import shutil
from pathlib import Path

from redres.errors import UnsupportedRobotError
from redres.io.atomic import write_text_atomic
from redres.spatial.problem import SpatialProblem, build_spatial_problem
from redres.spatial.scenario import SpatialScenario
from redres.spatial.scenario_file import SPATIAL_METHODS


def check_spatial_method(method: str) -> None:
    """Refuse, up front, a method that cannot handle a spatial arm."""
    if method not in SPATIAL_METHODS:
        raise UnsupportedRobotError(
            f"method {method!r} cannot handle a spatial (URDF) arm; use one of: "
            + ", ".join(SPATIAL_METHODS)
        )


def spatial_problem(scenario: SpatialScenario, method: str) -> SpatialProblem:
    """The problem of ``scenario`` after checking that ``method`` supports it."""
    check_spatial_method(method)
    return build_spatial_problem(scenario)


def write_spatial_scenario_copy(out_dir: Path, scenario: SpatialScenario, header: str = "") -> None:
    """``scenario.toml`` (``header`` + the text) plus the files it names relatively (URDF,
    poses CSV) into ``out_dir``.

    A ``package = ...`` URDF needs no copy: it is found again from the installed package.
    """
    write_text_atomic(out_dir / "scenario.toml", header + scenario.text)
    key, value = scenario.robot.source_key
    if key == "file" and not Path(value).is_absolute():
        target = out_dir / value
        target.parent.mkdir(parents=True, exist_ok=True)
        if Path(scenario.robot.urdf_path).resolve() != target.resolve():
            shutil.copyfile(scenario.robot.urdf_path, target)
    for relative, source in scenario.data_files:  # meshes, SRDF below the scenario's folder
        target = out_dir / relative
        if Path(source).resolve() != target.resolve():
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)
    if scenario.poses_file is not None:
        for line in _path_table_lines(scenario.text):
            name, _, raw = line.partition("=")
            if name.strip() == "file":
                relative = raw.split("#")[0].strip().strip("\"'")
                if not Path(relative).is_absolute():
                    text = Path(scenario.poses_file).read_text(encoding="utf-8")
                    write_text_atomic(out_dir / relative, text)


def _path_table_lines(text: str) -> list[str]:
    """The lines of the ``[path]`` table of a TOML text."""
    lines, inside = [], False
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("["):
            inside = stripped == "[path]"
            continue
        if inside:
            lines.append(line)
    return lines
