"""The parts of a scenario file every robot kind reads alike: top-level keys and ``[solver]``."""

from __future__ import annotations

import difflib
import math
from typing import Any

from redres.errors import OptionError, UnknownNameError
from redres.scenario.model import SolverSpec
from redres.scenario.schema import Table, flag

TOP_KEYS = (
    "name",
    "seed",
    "robot",
    "path",
    "tolerance",
    "obstacles",
    "clearance",
    "solver",
    "timing",
    "export",
    "tool",
)
"""The top-level tables and keys of a scenario file."""


def parse_solver(table: Table, n_joints: int) -> SolverSpec:
    """The ``[solver]`` table of an arm with ``n_joints`` joints, validated."""
    table.reject_unknown(
        ("method", "norm", "step_bounds_deg", "max_step_deg", "check_reachability", "options")
    )
    method = table.string("method", default="pattern_search")
    norm_raw: Any = table.raw("norm", 1)
    if norm_raw not in (1, 2, "inf") or isinstance(norm_raw, bool):
        raise table.error("norm", 'must be 1, 2 or "inf"', norm_raw)
    step_bounds = None
    if table.has("step_bounds_deg"):
        degrees = table.numbers("step_bounds_deg", length=n_joints, above=0.0)
        step_bounds = tuple(math.radians(d) for d in degrees)
    options = table.table("options", {}).data
    _check_method_and_options(table, method, options)
    return SolverSpec(
        method=method,
        norm=norm_raw,
        step_bounds=step_bounds,
        options=dict(options),
        max_step=_max_step(table, n_joints),
        check_reachability=flag(table, "check_reachability", True),
    )


def _max_step(table: Table, n_joints: int) -> tuple[float, ...] | None:
    """``max_step_deg``: one limit [deg] for every joint or one per joint, > 0, as [rad]."""
    if not table.has("max_step_deg"):
        return None
    value = table.raw("max_step_deg")
    if isinstance(value, list):
        degrees = table.numbers("max_step_deg", length=n_joints, above=0.0)
    else:
        degrees = (table.number("max_step_deg", above=0.0),) * n_joints
    if any(d >= 360.0 for d in degrees):  # a turn or more limits nothing: degrees for turns?
        raise table.error("max_step_deg", "must be below 360 (degrees per step)", value)
    return tuple(math.radians(d) for d in degrees)


def _check_method_and_options(table: Table, method: str, options: dict[str, Any]) -> None:
    """Fail at load time on an unknown method or a bad option, naming the key."""
    from redres.methods import registry as methods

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
