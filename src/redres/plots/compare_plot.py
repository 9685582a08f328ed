"""``compare.png``: several methods on one scenario, read from a compare folder's files.

A compare folder holds one result folder per method (``DIR/<method>/`` with ``trajectory.csv``
and ``scenario.toml``). Top panel: the cumulative joint motion
:math:`\\sum_{i' \\le i} \\sum_j |\\Delta q_{i'j}|` [rad] against the pose index, one line per
method. Bottom panel: each method's smallest clearance per pose [mm] against d0.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from redres.errors import RedresError
from redres.plots import style
from redres.plots.backend import integer_ticks, new_figure, png_bytes, write_picture
from redres.plots.data import RunGeometry, load_geometry

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FIGSIZE_IN = (8.0, 6.5)
LINE_STYLES = ("-", "--", "-.", ":")
"""Line styles of the methods in turn: solid, dashed, dash-dot, dotted."""
FIRST_WIDTH, WIDTH_STEP, MIN_WIDTH = 3.0, 0.6, 1.2
"""Line width [pt] of the first method, the step down to the next, and the thinnest."""
COLORS = ("C0", "C1", "C2", "C4", "C6", "C7", "C8", "C9")
"""Method colours: matplotlib's cycle without its red (C3) and brown (C5), which read like the
d0 line's dark red."""
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">")
"""One marker shape per method, placed at staggered poses so that lines lying on each other
(reduced_pattern_search and self_motion reach the same optimum) still show every method."""
MARKS_PER_LINE = 8
"""About this many markers along each line."""
STOPPED = "#d7301f"
"""The cross at the last pose of a method that stopped before the end."""


def method_folders(
    compare_dir: str | os.PathLike[str], methods: list[str] | None = None
) -> list[Path]:
    """The per-method result folders of a compare folder, sorted by name unless ``methods``.

    Raises:
        RedresError: a named method has no result folder, or the folder holds none at all.
    """
    root = Path(compare_dir)
    if methods is not None:
        folders = [root / m for m in methods]
        missing = [f.name for f in folders if not (f / "trajectory.csv").is_file()]
        if missing:
            raise RedresError(f"{root}: no result folder for {', '.join(missing)}")
        return folders
    folders = (
        sorted(f for f in root.iterdir() if f.is_dir() and (f / "trajectory.csv").is_file())
        if root.is_dir()
        else []
    )
    if not folders:
        raise RedresError(f"{root}: not a compare folder (no <method>/trajectory.csv)")
    return folders


def compare_figure(runs: list[RunGeometry]) -> Figure:
    """Cumulative joint motion and smallest clearance per pose, one line per method."""
    figure = new_figure(*FIGSIZE_IN, style.DPI)
    motion_ax, clear_ax = figure.subplots(2, 1, sharex=True)
    n_poses = max(run.scenario.n_poses for run in runs)
    d0_values = sorted({run.d0 for run in runs})
    every = max(len(runs), round(n_poses / MARKS_PER_LINE))  # room for every method's offset
    stopped_drawn = False
    for k, run in enumerate(runs):
        color = COLORS[k % len(COLORS)]
        # Methods often trace nearly the same curve: each later line is thinner and dashed
        # differently, so it lies on top of the earlier ones without hiding them, and each has
        # its own marker at poses of its own.
        offset = (k * every) // len(runs)
        style_k = {
            "color": color,
            "ls": LINE_STYLES[k % len(LINE_STYLES)],
            "zorder": 2 + k,
            "marker": MARKERS[k % len(MARKERS)],
            "ms": 5,
            "markevery": (offset, every),
        }
        width = max(MIN_WIDTH, FIRST_WIDTH - WIDTH_STEP * k)
        poses = np.arange(run.trajectory.shape[0])
        cumulative = np.concatenate(
            [[0.0], np.cumsum(np.sum(np.abs(np.diff(run.trajectory, axis=0)), axis=1))]
        )
        label = (
            f"{run.method}: {run.n_solved}/{run.scenario.n_poses} poses, {cumulative[-1]:.3f} rad"
        )
        motion_ax.plot(poses, cumulative, lw=width, label=label, **style_k)
        stop_label: str | None
        finite = np.isfinite(run.clearance[1:]).any()
        if finite:
            clearance = run.clearance[1:] * 1e3
            clear_ax.plot(poses[1:], clearance, lw=width, label=run.method, **style_k)
        if run.n_solved < run.scenario.n_poses:  # it stopped: a cross where its line ends
            k_last = run.n_solved
            stop_label = None if stopped_drawn else "method stopped here"
            stopped_drawn = True
            cross = {"marker": "X", "ms": 11, "color": STOPPED, "ls": "", "zorder": 20}
            cross |= {"markeredgecolor": "white", "markeredgewidth": 0.8}
            motion_ax.plot([k_last], [cumulative[-1]], label=stop_label, **cross)
            if finite and k_last > 0:
                clear_ax.plot([k_last], [run.clearance[k_last] * 1e3], **cross)
    for d0 in d0_values:
        if d0 > 0:
            clear_ax.axhline(
                d0 * 1e3, color=style.TOLERANCE, ls="--", lw=1.2, label=f"d0 = {d0 * 1e3:g} mm"
            )
    motion_ax.set_ylabel("cumulative \u03a3|\u0394q| [rad]")
    motion_ax.legend(loc="upper left", fontsize=8)
    motion_ax.set_title(f"{runs[0].scenario.name}: {len(runs)} method(s)", fontsize=10)
    clear_ax.set_ylabel("smallest clearance [mm]")
    clear_ax.set_xlabel("pose index")
    if clear_ax.get_legend_handles_labels()[0]:
        clear_ax.legend(loc="best", fontsize=8)
    for ax in (motion_ax, clear_ax):
        ax.xaxis.set_major_locator(integer_ticks())
        ax.grid(True, color=style.GRID, linewidth=0.6)
        ax.set_xlim(0, max(1, n_poses))
    figure.subplots_adjust(left=0.1, right=0.97, top=0.94, bottom=0.09, hspace=0.08)
    return figure


def write_compare_plot(compare_dir: Path, methods: list[str] | None = None) -> Path:
    """Write ``compare.png`` into ``compare_dir`` from its per-method result folders.

    Args:
        compare_dir: the folder ``redres compare --out`` wrote (``<method>/`` subfolders).
        methods: the methods to draw, in this order; ``None`` draws every subfolder holding a
            ``trajectory.csv``, sorted by name.

    Returns:
        The path of ``compare.png``.
    """
    folders = method_folders(compare_dir, methods)
    # The folder name is the comparison's key (``DIR/<method>/``), so it labels the lines.
    runs = [dataclasses.replace(load_geometry(folder), method=folder.name) for folder in folders]
    return write_picture(compare_dir, "compare.png", png_bytes(compare_figure(runs)))
