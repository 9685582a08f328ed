"""What the runner does differently for a spatial scenario: method check, problem, file copies."""

from __future__ import annotations

from pathlib import Path

from redres.errors import UnsupportedRobotError
from redres.io.atomic import write_bytes_atomic
from redres.scenario_copy import scenario_copy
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
    """``scenario.toml`` (``header`` + the text) plus the URDF and poses CSV it names by a
    relative path, copied into ``out_dir/inputs/`` (:mod:`redres.scenario_copy`).

    A ``package = ...`` URDF needs no copy: it is found again from the installed package.
    """
    for name, data in scenario_copy(scenario, header).items():
        write_bytes_atomic(out_dir / name, data)
