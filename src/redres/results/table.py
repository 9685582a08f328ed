"""The comparison and sweep tables as text: fixed width, fitted to a terminal on request.

:func:`format_table` prints one row per :class:`CompareRow` (errors and clearance in mm).
Given a width [characters], it uses short headers and leaves out the columns of
:data:`HIDE_ORDER` in turn until the table fits, with a line naming them, and wraps the failing
rows' reasons: a 120-column terminal wrapped the 153-column table. The files (``compare.csv``,
``sweep.csv``) always keep every column.
"""

from __future__ import annotations

import dataclasses
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class CompareRow:
    """One method's line of a comparison. Field names follow ``summary.json``.

    Attributes:
        method: method name.
        success: every pose met, as the runner reports it, and the trajectory read back from
            ``trajectory.csv`` accepted by the verifier.
        status: the run's status (``success``, ``infeasible``, ``rejected``, ``interrupted``) or
            ``error`` when the method raised.
        poses_met: number of poses met.
        poses: number of poses of the path.
        total_displacement_l1: :math:`\\sum_i \\sum_j |\\Delta q_{ij}|` of the file's
            trajectory [rad] (``None`` without a trajectory).
        total_displacement_l2: :math:`\\sum_i \\|\\Delta q_i\\|_2` [rad].
        max_position_error_m: largest per-axis position error, re-verified [m].
        max_orientation_error_deg: largest orientation error, re-verified [deg].
        min_clearance_m: smallest clearance, re-verified [m] (``None`` without obstacles).
        function_evaluations: the method's evaluation count (its own unit; see each method).
        wall_time_s: wall time of the solve [s].
        verified: the file's trajectory passes the independent verification, complete.
        uses_step_box: whether the method imposes (and is checked against) the per-step box.
        reason: why the method failed (empty on success).
        out_dir: the method's result folder.
        lower_bound_l1: a proven least Σ|Δq| of any trajectory meeting the scenario [rad]
            (``None``: the method computes none, :mod:`redres.bounds`).
        gap: (total_displacement_l1 − lower_bound_l1) / total_displacement_l1.
    """

    method: str
    success: bool
    status: str
    poses_met: int
    poses: int
    total_displacement_l1: float | None
    total_displacement_l2: float | None
    max_position_error_m: float | None
    max_orientation_error_deg: float | None
    min_clearance_m: float | None
    function_evaluations: int | None
    wall_time_s: float | None
    verified: bool
    uses_step_box: bool
    reason: str
    out_dir: str
    lower_bound_l1: float | None = None
    gap: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _fmt(value: float | int | None, spec: str, scale: float | None = None) -> str:
    if value is None:
        return "-"
    return format(value if scale is None else value * scale, spec)


TABLE_COLUMNS = (
    "ok",
    "poses met",
    "sum|dq| [rad]",
    "sum||dq|| [rad]",
    "max pos err [mm]",
    "max rot err [deg]",
    "min clear [mm]",
    "evaluations",
    "time [s]",
    "verified",
    "gap [%]",
)
"""The table's columns after the label (the row's method or settings)."""
HIDE_ORDER = ("sum||dq|| [rad]", "evaluations", "time [s]", "max rot err [deg]", "gap [%]")
"""Columns left out, in this order, until the table fits its width (the files keep them all)."""
SHORT_HEADERS = {
    "poses met": "met",
    "sum|dq| [rad]": "sum|dq| rad",
    "sum||dq|| [rad]": "sum||dq|| rad",
    "max pos err [mm]": "pos err mm",
    "max rot err [deg]": "rot err deg",
    "min clear [mm]": "clear mm",
    "evaluations": "evals",
    "time [s]": "time s",
    "gap [%]": "gap %",
}
"""Headers of a table that must fit a width: the same figures, shorter names."""


def _table_cells(name: str, r: CompareRow) -> dict[str, str]:
    return {
        "": name,
        "ok": "yes" if r.success else "NO",
        "poses met": f"{r.poses_met}/{r.poses}",
        "sum|dq| [rad]": _fmt(r.total_displacement_l1, ".4f"),
        "sum||dq|| [rad]": _fmt(r.total_displacement_l2, ".4f"),
        "max pos err [mm]": _fmt(r.max_position_error_m, ".4f", 1e3),
        "max rot err [deg]": _fmt(r.max_orientation_error_deg, ".4f"),
        "min clear [mm]": _fmt(r.min_clearance_m, ".3f", 1e3),
        "evaluations": _fmt(r.function_evaluations, ","),
        "time [s]": _fmt(r.wall_time_s, ".2f"),
        "verified": "yes" if r.verified else "no",
        "gap [%]": _fmt(r.gap, ".1f", 100.0),  # (total - proven bound) / total
    }


def _render(table: list[list[str]]) -> list[str]:
    widths = [max(len(line[i]) for line in table) for i in range(len(table[0]))]
    return [
        "  ".join(
            cell.ljust(w) if i == 0 else cell.rjust(w)
            for i, (cell, w) in enumerate(zip(line, widths, strict=True))
        ).rstrip()
        for line in table
    ]


def format_table(
    rows: Sequence[CompareRow],
    labels: Sequence[str] | None = None,
    label_header: str = "method",
    width: int | None = None,
) -> str:
    """The comparison as a fixed-width text table (errors and clearance in mm).

    ``labels`` names the rows in the first column instead of their method (a sweep's
    settings), under ``label_header``. With ``width`` [characters] the headers are the short
    ones and the columns of :data:`HIDE_ORDER` are left out, in turn, until the table fits (a
    note names them); the reasons of failing rows are wrapped to the width. ``None``: every
    column, nothing wrapped.
    """
    names = list(labels) if labels is not None else [r.method for r in rows]
    cells = [_table_cells(name, r) for name, r in zip(names, rows, strict=True)]
    columns = ["", *TABLE_COLUMNS]
    headers = {column: column for column in columns} | {"": label_header}
    if width is not None:
        headers |= SHORT_HEADERS
    hidden: list[str] = []

    def lines_of(shown: list[str]) -> list[str]:
        table = [[headers[c] for c in shown]] + [[row[c] for c in shown] for row in cells]
        return _render(table)

    lines = lines_of(columns)
    for column in HIDE_ORDER:
        if width is None or not cells or max(len(line) for line in lines) <= width:
            break
        hidden.append(column)
        lines = lines_of([c for c in columns if c not in hidden])
    if hidden:
        lines.append(f"(not shown: {', '.join(hidden)}; --wide shows every column)")
    failures = [(name, r.reason) for name, r in zip(names, rows, strict=True) if r.reason]
    if failures:
        lines.append("failures:")
    for name, reason in failures:
        text = f"  {name}: {reason}"
        if width is None:
            lines.append(text)
        else:
            lines.extend(
                textwrap.wrap(
                    text,
                    width,
                    subsequent_indent="      ",
                    break_long_words=False,
                    break_on_hyphens=False,
                )
            )
    return "\n".join(lines)
