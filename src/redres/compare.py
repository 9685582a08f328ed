"""Several methods on one scenario, side by side, every row re-verified from its file.

:func:`compare_methods` runs each method through :func:`redres.runner.run_scenario` into
``out_dir/<method>/``, reads the written ``trajectory.csv`` back and verifies it again with
:func:`redres.verify.verify_trajectory` (:func:`redres.spatial.verify.verify_spatial_trajectory`
for a spatial arm; the per-step box only for methods that impose it), so every figure of a row
comes from the file a user can inspect, not from the solver's memory.
A method that fails keeps its row: an unmet pose, a rejected trajectory, an exception, a
missing optional dependency or a refusal of the arm kind all give ``success = False`` and a
``reason``.
:func:`write_comparison` writes ``compare.csv`` and ``compare.json`` atomically.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from redres.core.result import Result
from redres.errors import RedresError
from redres.methods.registry import get_method, method_names
from redres.results.atomic import write_text_atomic
from redres.results.folder import RUN_FILES, ResultFolder
from redres.results.json_text import json_text
from redres.results.table import CompareRow
from redres.results.table import format_table as format_table
from redres.results.trajectory import read_trajectory
from redres.runner import plan_scenario_run, run_scenario
from redres.scenario.model import Scenario
from redres.verify import verify_trajectory


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def error_row(
    scenario: Scenario,
    method: str,
    out_dir: Path,
    error: BaseException,
    wall_time_s: float | None,
    uses_step_box: bool | None = None,
) -> CompareRow:
    """The row of a method that raised (or whose worker died) instead of returning a result.

    ``uses_step_box``: what the run's plan said, when it got that far (else the method's
    default options decide).
    """
    if uses_step_box is None:
        uses_step_box = get_method(method).default_imposes_step_box
    return CompareRow(
        method=method,
        success=False,
        status="error",
        poses_met=0,
        poses=scenario.n_poses,
        total_displacement_l1=None,
        total_displacement_l2=None,
        max_position_error_m=None,
        max_orientation_error_deg=None,
        min_clearance_m=None,
        function_evaluations=None,
        wall_time_s=wall_time_s,
        verified=False,
        uses_step_box=uses_step_box,
        reason=f"{type(error).__name__}: {error}",
        out_dir=str(out_dir),
    )


def compare_method(
    scenario: Scenario,
    method: str,
    out_dir: Path,
    *,
    keep_going: bool = False,
    options: Mapping[str, Any] | None = None,
    on_progress: Callable[[Result], None] | None = None,
    on_stage: Callable[[str], None] | None = None,
) -> CompareRow:
    """Run one method into ``out_dir`` and build its row from the written trajectory.

    ``options`` replaces the method's options (``None``: the scenario's for its own method,
    the defaults for the others). The run's settings are decided once, as
    :func:`redres.runner.run_scenario` decides them, and the re-verification checks the step
    box exactly when that plan imposed it. ``on_progress`` and ``on_stage`` are handed to
    :func:`~redres.runner.run_scenario` (a progress log).
    """
    # A method that now fails early must not leave an earlier run's files to be read as its own.
    for name in RUN_FILES:
        (out_dir / name).unlink(missing_ok=True)
    start = time.perf_counter()
    uses_box: bool | None = None
    try:
        plan = plan_scenario_run(scenario, method, options, keep_going=keep_going)
        uses_box = plan.imposes_step_box
        run = run_scenario(
            scenario, out_dir=out_dir, plan=plan, on_progress=on_progress, on_stage=on_stage
        )
        trajectory = read_trajectory(ResultFolder(out_dir).trajectory_file)
        check = verify_trajectory(scenario, trajectory, check_box=plan.imposes_step_box)
    except Exception as error:  # a crashing method is a row of the comparison, not its end
        return error_row(scenario, method, out_dir, error, time.perf_counter() - start, uses_box)
    steps = np.diff(trajectory, axis=0)
    success = run.result.success and check.ok
    reason = ""
    if not run.result.success:
        reason = run.result.message
    elif not check.ok:
        reason = f"re-verification of trajectory.csv failed: {check.failures[0]}"
    return CompareRow(
        method=method,
        success=success,
        status=run.result.status.value,
        poses_met=sum(record.met for record in run.result.steps),
        poses=scenario.n_poses,
        total_displacement_l1=float(np.sum(np.abs(steps))),
        total_displacement_l2=float(np.sum(np.linalg.norm(steps, axis=1))),
        max_position_error_m=check.max_position_error_m if check.poses_checked else None,
        max_orientation_error_deg=(
            math.degrees(check.max_orientation_error_rad) if check.poses_checked else None
        ),
        min_clearance_m=_finite(check.min_clearance_m),
        function_evaluations=run.result.function_evaluations,
        wall_time_s=run.result.wall_time_s,
        verified=check.ok,
        uses_step_box=plan.imposes_step_box,
        reason=reason,
        out_dir=str(out_dir),
        **_bound(method, run.result.info, float(np.sum(np.abs(steps))) if success else None),
    )


def _bound(method: str, info: dict[str, Any], total: float | None) -> dict[str, float | None]:
    """The row's lower bound and gap (none for a failed row: its total is not of a solution)."""
    from redres.bounds import summary_fields

    if total is None:
        return {"lower_bound_l1": None, "gap": None}
    fields = summary_fields(method, info, total)
    return {"lower_bound_l1": fields["lower_bound_l1"], "gap": fields["gap"]}


def compare_methods(
    scenario: Scenario,
    methods: Sequence[str] | None,
    out_dir: str | os.PathLike[str],
    *,
    keep_going: bool = False,
    on_method: Callable[[str], None] | None = None,
    on_row: Callable[[CompareRow], None] | None = None,
    on_progress: Callable[[Result], None] | None = None,
    on_stage: Callable[[str], None] | None = None,
) -> list[CompareRow]:
    """Run ``methods`` (default: every registered one) on ``scenario``, one row each.

    Every name is checked before anything runs (an unknown one raises
    :class:`~redres.errors.UnknownNameError`). Each method writes ``out_dir/<method>/``;
    ``compare.csv``/``compare.json`` are written by :func:`write_comparison`.

    Args:
        scenario: the scenario every method solves, with its own default options.
        methods: method names, in the order of the rows; ``None`` for all registered methods.
        out_dir: the comparison's folder.
        keep_going: carry each method past poses it cannot meet.
        on_method: called with a method's name just before it runs (progress).
        on_row: called with a method's row as soon as it is done.
        on_progress, on_stage: handed to each run (:func:`compare_method`).
    """
    names = list(methods) if methods is not None else method_names()
    if not names:
        raise RedresError("no methods to compare")
    for name in names:
        get_method(name)
    root = Path(out_dir)
    rows: list[CompareRow] = []
    try:
        for name in names:
            if on_method is not None:
                on_method(name)
            rows.append(
                compare_method(
                    scenario,
                    name,
                    root / name,
                    keep_going=keep_going,
                    on_progress=on_progress,
                    on_stage=on_stage,
                )
            )
            if on_row is not None:
                on_row(rows[-1])
            if rows[-1].status == "interrupted":  # Ctrl-C stops the comparison, not one method
                break
    except KeyboardInterrupt:
        # Keep what finished: the caller writes the rows so far and reports the interruption.
        raise ComparisonInterrupted(rows) from None
    if rows and rows[-1].status == "interrupted":
        raise ComparisonInterrupted(rows)
    return rows


class ComparisonInterrupted(KeyboardInterrupt):
    """A comparison stopped by the user; ``rows`` holds the methods run so far."""

    def __init__(self, rows: list[CompareRow]) -> None:
        super().__init__("comparison interrupted")
        self.rows = rows


COLUMNS = [field.name for field in dataclasses.fields(CompareRow)]


def _csv_cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value)
    text = str(value)
    if any(c in text for c in ',"\n'):
        return '"' + text.replace('"', '""').replace("\n", " ") + '"'
    return text


def comparison_csv(
    rows: Sequence[CompareRow],
    leading: Sequence[Mapping[str, Any]] | None = None,
    leading_names: Sequence[str] = (),
) -> str:
    """``compare.csv``: a header of :class:`CompareRow`'s fields, one line per row.

    ``leading`` puts columns named ``leading_names`` before those, one mapping per row (a
    sweep's option values); the header has them even when there is no row.
    """
    extra = list(leading_names)
    lines = [",".join(extra + COLUMNS)]
    for i, row in enumerate(rows):
        cells = [_csv_cell(leading[i][key]) for key in extra] if leading else []
        cells.extend(_csv_cell(getattr(row, c)) for c in COLUMNS)
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def comparison_json(scenario: Scenario, rows: Sequence[CompareRow]) -> str:
    """``compare.json``: ``{"scenario": name, "rows": [row, ...]}``."""
    data = {"scenario": scenario.name, "rows": [row.as_dict() for row in rows]}
    return json_text(data)


def write_comparison(
    out_dir: str | os.PathLike[str], scenario: Scenario, rows: Sequence[CompareRow]
) -> None:
    """Write ``compare.csv`` and ``compare.json`` into ``out_dir`` atomically."""
    root = Path(out_dir)
    write_text_atomic(root / "compare.csv", comparison_csv(rows))
    write_text_atomic(root / "compare.json", comparison_json(scenario, rows))
