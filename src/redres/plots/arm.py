"""``arm.png``: the arm at evenly spaced poses along the path (the paper's Figure 4).

Drawn: the obstacles with their d0 rings, the desired path, the arm at every k-th pose (links
as lines, joints as dots, coloured by pose index), the control points and their traces, the
initial configuration (the paper's Figure 3) in black, the configuration with the smallest
clearance in magenta, and a cross at the tool tip of every pose that misses its tolerance or
d0. Equal aspect, axes in metres.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.plots import style
from redres.plots.backend import new_figure, png_bytes, write_picture
from redres.plots.data import TIGHT_MARGIN_M, RunGeometry, drawn_poses, every_kth_label
from redres.plots.scene import draw_scene

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FIGSIZE_IN = (8.0, 8.4)
AXES_BOX = (0.09, 0.245, 0.74, 0.7)
"""Where the drawing sits [figure fraction]; the legend goes below it, never over it."""
MAX_DRAWN = 24
"""At most this many poses (plus the initial one) are drawn, so the picture stays readable."""
STOPPED = "#d7301f"
"""The last pose of a run that stopped early, and the pose it did not reach (red)."""
LINK_CLEARANCE = "#e6550d"
"""The pose whose whole links come closest when only control points are kept (orange)."""


def arm_figure(geo: RunGeometry) -> Figure:
    """The arm picture as a figure; its first axes hold the drawing in data units [m]."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.legend_handler import HandlerTuple

    figure = new_figure(*FIGSIZE_IN, style.DPI)
    ax = figure.add_axes(AXES_BOX)
    handles = draw_scene(ax, geo)
    n_total = max(1, geo.scenario.n_poses)
    cmap = _colormap(style.POSE_COLORMAP)
    norm = Normalize(0, n_total)
    indices = drawn_poses(geo.n_solved, MAX_DRAWN)
    for i in indices[1:]:
        _draw_arm(ax, geo.joints[i], cmap(norm(i)), linewidth=1.3, markersize=3.0, zorder=4)
    if len(indices) > 1:
        stride = indices[1] - indices[0]
        # The swatch runs through the pose colours, as the arms do (one colour would match
        # only some of them).
        swatch = tuple(ax.plot([], [], color=cmap(v), lw=2.5)[0] for v in (0.0, 0.35, 0.7, 1.0))
        handles.append((swatch, every_kth_label(stride) + " (colour: pose index)"))
    points = geo.control_points
    if points.shape[1]:
        for c in range(points.shape[1]):
            ax.plot(points[:, c, 0], points[:, c, 1], color=style.CONTROL, lw=0.7, alpha=0.5)
        drawn = points[indices].reshape(-1, 2)
        (marks,) = ax.plot(
            drawn[:, 0],
            drawn[:, 1],
            linestyle="",
            marker="D",
            markersize=4.0,
            markerfacecolor=CONTROL_FACE,
            markeredgecolor=style.INITIAL,
            markeredgewidth=0.9,
            zorder=5,
        )
        handles.append((marks, "control points (and their traces)"))
    handles.extend(_whole_links(ax, geo))
    tight = geo.tightest_pose()
    if tight is not None:
        line = _draw_arm(ax, geo.joints[tight], style.TIGHT, linewidth=2.2, markersize=4, zorder=5)
        near = geo.tight_poses().size
        what = " (control points)" if geo.points_only else ""
        label = f"smallest clearance{what}: pose {tight}, {geo.clearance[tight] * 1e3:.2f} mm"
        if near > 1:
            label += f"\n({near} poses within {TIGHT_MARGIN_M * 1e3:g} mm of d0)"
        handles.append((line, label))
    line = _draw_arm(ax, geo.joints[0], style.INITIAL, linewidth=2.8, markersize=5.5, zorder=6)
    handles.append((line, "initial configuration (pose 0)"))
    handles.extend(_stopped(ax, geo))
    unmet = np.flatnonzero(geo.unmet()) + 1
    if unmet.size:
        tips = geo.joints[unmet, -1]
        (crosses,) = ax.plot(tips[:, 0], tips[:, 1], "x", color="red", markersize=7, zorder=8)
        handles.append((crosses, f"pose not met ({unmet.size})"))
    ax.legend(
        [h for h, _ in handles],
        [label for _, label in handles],
        handler_map={tuple: HandlerTuple(ndivide=None, pad=0)},
        loc="lower center",
        bbox_to_anchor=(0.5, 0.005),
        bbox_transform=figure.transFigure,
        ncol=2,
        fontsize=8,
        framealpha=0.9,
    )
    box = AXES_BOX
    colorbar_ax = figure.add_axes((box[0] + box[2] + 0.03, box[1], 0.025, box[3]))
    figure.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=colorbar_ax, label="pose index")
    ax.set_title(geo.title(), fontsize=10)
    return figure


CONTROL_FACE = "#ffffff"
"""Control points are white diamonds with a black edge: no pose colour looks like them."""


def _whole_links(ax: Any, geo: RunGeometry) -> list[tuple[Any, str]]:
    """When only control points are kept: the pose whose whole links come closest, if closer
    than d0 (a link can cross the d0 ring between its control points)."""
    values = geo.link_clearance
    if values is None or not geo.points_only or geo.n_solved == 0:
        return []
    pose = int(np.argmin(values[1:])) + 1
    value = float(values[pose])
    if value >= geo.d0:
        return []
    line = _draw_arm(ax, geo.joints[pose], LINK_CLEARANCE, linewidth=2.0, markersize=3, zorder=5.5)
    line.set_linestyle((0, (3, 1.5)))
    label = (
        f"whole links closest: pose {pose}, {value * 1e3:.2f} mm < d0\n"
        "(only the control points keep d0)"
    )
    return [(line, label)]


def _stopped(ax: Any, geo: RunGeometry) -> list[tuple[Any, str]]:
    """A run that ended before the last pose: its last arm and the target it did not reach."""
    k, total = geo.n_solved, geo.scenario.n_poses
    if k >= total:
        return []
    line = _draw_arm(ax, geo.joints[k], STOPPED, linewidth=2.4, markersize=4.5, zorder=7)
    line.set_linestyle((0, (4, 2)))
    target = geo.scenario.targets[k]
    (star,) = ax.plot(
        [target[0]], [target[1]], marker="*", color=STOPPED, markersize=14, ls="", zorder=9
    )
    return [(line, f"run stopped at pose {k} of {total}"), (star, f"pose {k + 1}: not reached")]


def _colormap(name: str) -> Any:
    from matplotlib import colormaps

    return colormaps[name]


def _draw_arm(
    ax: Any, joints: np.ndarray, color: Any, *, linewidth: float, markersize: float, zorder: float
) -> Any:
    """Links as a polyline through base, joints and tool tip; joints as dots."""
    (line,) = ax.plot(
        joints[:, 0],
        joints[:, 1],
        color=color,
        linewidth=linewidth,
        marker="o",
        markersize=markersize,
        solid_capstyle="round",
        zorder=zorder,
    )
    return line


def write_arm_plot(geo: RunGeometry, folder: str | os.PathLike[str]) -> Path:
    """Write ``arm.png`` into ``folder``; returns its path."""
    return write_picture(folder, "arm.png", png_bytes(arm_figure(geo)))
