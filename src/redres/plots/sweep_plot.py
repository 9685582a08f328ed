"""``sweep.png``: how a method's result depends on the swept options, read from ``sweep.json``.

The last swept option is the x axis (logarithmic when its values are positive numbers spanning
a factor of 20 or more, categorical when they are not numbers); every combination of the other
options is one line. Top panel: :math:`\\sum_i \\sum_j |\\Delta q_{ij}|` [rad] of each run;
bottom panel: its smallest clearance [mm] against d0. Runs that did not meet every pose, or
whose file the verifier rejected, are drawn as red crosses at their partial figures.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from redres.errors import RedresError
from redres.methods.options import toml_value
from redres.plots import style
from redres.plots.backend import new_figure, png_bytes, write_picture
from redres.results.folder import ResultFolder
from redres.scenario.file import load_scenario

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FIGSIZE_IN = (8.0, 6.5)
LOG_SPAN = 20.0
"""Positive x values spanning at least this factor get a logarithmic axis."""


@dataclass(frozen=True)
class SweepTable:
    """The rows of ``sweep.json``: the swept option names (in grid order) and each run."""

    scenario: str
    method: str
    names: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]
    d0_m: float


def load_sweep(folder: str | os.PathLike[str]) -> SweepTable:
    """Read ``sweep.json`` of a sweep folder, and d0 from a run's ``scenario.toml``."""
    root = Path(folder)
    try:
        data = json.loads((root / "sweep.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RedresError(f"{root}: not a sweep folder (no sweep.json)") from None
    rows = tuple(data["rows"])
    if not rows:
        raise RedresError(f"{root}/sweep.json: no runs to draw")
    names = tuple(rows[0]["settings"])
    # Every run of a sweep solves the same scenario; the first folder with its copy gives d0.
    d0 = 0.0
    for row in rows:
        copy = ResultFolder(root / Path(row["out_dir"]).name).scenario_file
        if copy.is_file():
            d0 = load_scenario(copy).clearance.min_distance
            break
    return SweepTable(data["scenario"], data["method"], names, rows, d0)


def _x_axis(values: list[Any]) -> tuple[list[float], list[str] | None, bool]:
    """x positions, tick labels (categorical values only) and whether the axis is log."""
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
    if not numeric:
        labels = list(dict.fromkeys(toml_value(v) for v in values))
        return [float(labels.index(toml_value(v))) for v in values], labels, False
    floats = [float(v) for v in values]
    positive = all(v > 0 for v in floats)
    return floats, None, positive and max(floats) / min(floats) >= LOG_SPAN


def sweep_figure(table: SweepTable) -> Figure:
    """Σ|Δq| and smallest clearance against the last swept option, a line per other setting."""
    figure = new_figure(*FIGSIZE_IN, style.DPI)
    motion_ax, clear_ax = figure.subplots(2, 1, sharex=True)
    x_name = table.names[-1]
    x_all, tick_labels, log = _x_axis([row["settings"][x_name] for row in table.rows])
    groups: dict[str, list[int]] = {}
    for k, row in enumerate(table.rows):
        others = [f"{n}={toml_value(row['settings'][n])}" for n in table.names[:-1]]
        groups.setdefault(", ".join(others) or table.method, []).append(k)
    for g, (label, members) in enumerate(groups.items()):
        members = sorted(members, key=lambda k: x_all[k])
        color = f"C{g % 10}"
        for ax, key, scale in (
            (motion_ax, "total_displacement_l1", 1.0),
            (clear_ax, "min_clearance_m", 1e3),
        ):
            points = [
                (x_all[k], table.rows[k][key] * scale)
                for k in members
                if table.rows[k][key] is not None
            ]
            if points:
                xs, ys = zip(*points, strict=True)
                ax.plot(xs, ys, "o-", color=color, lw=1.6, ms=4, label=label)
            failed = [
                (x_all[k], table.rows[k][key] * scale)
                for k in members
                if table.rows[k][key] is not None and not table.rows[k]["success"]
            ]
            if failed:
                xs, ys = zip(*failed, strict=True)
                ax.plot(xs, ys, "x", color=style.TOLERANCE, ms=9, mew=2, zorder=5)
    if any(not row["success"] for row in table.rows):
        motion_ax.plot([], [], "x", color=style.TOLERANCE, ms=9, mew=2, label="not every pose met")
    if table.d0_m > 0:
        clear_ax.axhline(
            table.d0_m * 1e3,
            color=style.TOLERANCE,
            ls="--",
            lw=1.2,
            label=f"d0 = {table.d0_m * 1e3:g} mm",
        )
    motion_ax.set_ylabel("\u03a3|\u0394q| [rad]")
    clear_ax.set_ylabel("smallest clearance [mm]")
    clear_ax.set_xlabel(x_name)
    if log:
        clear_ax.set_xscale("log")
    if tick_labels is not None:
        clear_ax.set_xticks(range(len(tick_labels)), tick_labels)
    motion_ax.set_title(
        f"{table.scenario}, {table.method}: {len(table.rows)} run(s) over {', '.join(table.names)}",
        fontsize=10,
    )
    for ax in (motion_ax, clear_ax):
        ax.grid(True, color=style.GRID, linewidth=0.6)
        ax.legend(loc="best", fontsize=8)
    figure.subplots_adjust(left=0.1, right=0.97, top=0.94, bottom=0.09, hspace=0.08)
    return figure


def write_sweep_plot(folder: str | os.PathLike[str]) -> Path:
    """Write ``sweep.png`` into the sweep folder ``folder`` from its ``sweep.json``."""
    return write_picture(folder, "sweep.png", png_bytes(sweep_figure(load_sweep(folder))))
