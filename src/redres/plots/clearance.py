"""``clearance.png``: where the clearance gets tight, and how close each pose is to its target.

Top: the clearance of each control point from its nearest obstacle and the smallest clearance
of the pose (control points and links) [mm] against the pose index, with d0; a planar run that
keeps only control points also shows its whole links' clearance, which nothing kept. Middle:
position errors |dx|, |dy| [mm] against the per-axis tolerance (a spatial arm: the distance
‖p − p_d‖). Bottom: the orientation error [deg] against its tolerance (a welder's tolerance:
the travel and work angles, each against its limit). Poses that miss a limit are marked with
red crosses.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.plots import style
from redres.plots.backend import integer_ticks, new_figure, png_bytes, write_picture
from redres.plots.data import TIGHT_MARGIN_M, RunGeometry, runs_of

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FIGSIZE_IN = (8.0, 7.5)
ZERO_ROOM = 0.06
"""Room below zero in the error panels [fraction of the panel's top value]."""
GROUP_COLORS = ("#b2182b", "#2166ac", "#1b7837")
"""Pairs with their own d0, each line and its d0 in one colour (red, blue, green)."""
WHOLE_LINKS = "#636363"
"""The whole links' clearance when only control points are kept (grey, dashed)."""


BESIDE = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "fontsize": 8, "borderaxespad": 0.0}
"""Legends to the right of their panel: inside it they covered the error dips and the d0 band."""


def clearance_figure(geo: RunGeometry) -> Figure:
    """Clearance against d0 and pose errors against the tolerance (three panels)."""
    figure = new_figure(*FIGSIZE_IN, style.DPI)
    clear_ax, pos_ax, rot_ax = figure.subplots(
        3, 1, sharex=True, gridspec_kw={"height_ratios": [1.4, 1, 1]}
    )
    poses = np.arange(1, geo.n_solved + 1)
    _clearance_panel(clear_ax, geo, poses)
    tol = geo.scenario.tolerance
    errors = geo.errors
    spatial = errors.shape[-1] == 2  # distance [m] and angle [rad] instead of |dx|, |dy|, |dphi|
    position = errors[:, :1] if spatial else errors[:, :2]
    for c, label in enumerate(["\u2016p \u2212 p_d\u2016"] if spatial else ["|dx|", "|dy|"]):
        values = position[:, c] * 1e3
        label += f" (max {np.max(values, initial=0):.3g} mm)"
        pos_ax.plot(poses, values, color=f"C{c}", lw=1.4, label=label, zorder=3, clip_on=False)
    pos_ax.axhline(tol.position * 1e3, color=style.TOLERANCE, ls="--", lw=1.2, label="tolerance")
    pos_ax.set_ylabel("position error [mm]")
    top = max(tol.position * 1e3, float(np.max(position, initial=0)) * 1e3) * 1.15
    # Zero sits a little above the bottom: an exact method's errors (all 0) stay in sight
    # instead of merging with the axis line.
    pos_ax.set_ylim(-ZERO_ROOM * top, top)
    pos_ax.legend(**BESIDE)
    if geo.weld_errors is not None:
        _weld_panel(rot_ax, geo, poses)
    else:
        _orientation_panel(rot_ax, geo, poses)
    rot_ax.set_xlabel("pose index")
    unmet = np.flatnonzero(geo.unmet()) + 1
    for ax in (clear_ax, pos_ax, rot_ax):
        ax.grid(True, color=style.GRID, linewidth=0.6)
        ax.set_xlim(0, max(1, geo.scenario.n_poses))
        ax.xaxis.set_major_locator(integer_ticks())
        for pose in unmet:
            ax.axvline(pose, color="red", alpha=0.25, lw=2)
    if unmet.size:
        clear_ax.plot([], [], color="red", alpha=0.4, lw=2, label=f"pose not met ({unmet.size})")
    if clear_ax.get_legend_handles_labels()[0]:
        clear_ax.legend(**BESIDE)
    clear_ax.set_title(geo.title(), fontsize=10)
    figure.subplots_adjust(left=0.1, right=0.66, top=0.95, bottom=0.07, hspace=0.1)
    return figure


def _orientation_panel(axis: Any, geo: RunGeometry, poses: np.ndarray) -> None:
    """The orientation error against its tolerance [deg]."""
    tol = geo.scenario.tolerance
    angle = np.degrees(geo.errors[:, -1])
    label = f"|d\u03c6| (max {np.max(angle, initial=0):.3g} deg)"
    axis.plot(poses, angle, color="C2", lw=1.4, label=label, zorder=3, clip_on=False)
    axis.axhline(
        math.degrees(tol.orientation), color=style.TOLERANCE, ls="--", lw=1.2, label="tolerance"
    )
    axis.set_ylabel("orientation error [deg]")
    top = max(math.degrees(tol.orientation), float(np.max(angle, initial=0))) * 1.15
    axis.set_ylim(-ZERO_ROOM * top, top)
    axis.legend(**BESIDE)


def _weld_panel(axis: Any, geo: RunGeometry, poses: np.ndarray) -> None:
    """A welder's tolerance: |travel|, |work| (and |twist|) angles, each against its limit."""
    assert geo.weld_errors is not None
    top = 0.0
    names = ("travel", "work", "twist")
    for c, limit in enumerate(geo.weld_limits()):
        values = np.degrees(geo.weld_errors[:, c])
        label = f"|{names[c]}| (max {np.max(values, initial=0):.3g} deg)"
        color = f"C{c + 2}"
        axis.plot(poses, values, color=color, lw=1.4, label=label, zorder=3, clip_on=False)
        shown = f"\u00b1{math.degrees(limit):g} deg"
        axis.axhline(math.degrees(limit), color=color, ls="--", lw=1.2, label=shown)
        top = max(top, math.degrees(limit), float(np.max(values, initial=0)))
    axis.set_ylabel("torch angles [deg]")
    axis.set_ylim(-ZERO_ROOM * top * 1.15, top * 1.15)
    axis.legend(**BESIDE)


def _clearance_panel(axis: Any, geo: RunGeometry, poses: np.ndarray) -> None:
    finite = np.isfinite(geo.clearance[1:])
    for g, group in enumerate(geo.clearance_groups):  # each against its own d0
        color = GROUP_COLORS[g % len(GROUP_COLORS)]
        axis.plot(poses, group.clearance[1:] * 1e3, color=color, lw=1.6, label=group.label)
        axis.axhline(
            group.d0 * 1e3, color=color, ls="--", lw=1.2, label=f"d0 {group.label}: "
            f"{group.d0 * 1e3:g} mm",
        )  # fmt: skip
    if finite.any() and geo.clearance_groups:
        _annotate_tightest(axis, geo)
    elif finite.any():
        # Wide and pale underneath, so the control point that sets it stays visible on top.
        label = "smallest (control points)" if geo.points_only else "smallest"
        axis.plot(poses, geo.clearance[1:] * 1e3, color="black", lw=5, alpha=0.25, label=label)
        _annotate_tightest(axis, geo)
    _other_lines(axis, geo, poses, finite)


def _annotate_tightest(axis: Any, geo: RunGeometry) -> None:
    """``min ... at pose i`` over the pose nearest to its d0."""
    tight = geo.tightest_pose()
    if tight is None:
        return
    value = _tightest_value(geo, tight) * 1e3
    # Text over the point, but ending just left of it in the right quarter of the axes
    # and starting just right of it in the left quarter: centred over a point near an
    # edge it would run off the axes.
    where = tight / max(1, geo.scenario.n_poses)
    ha, corner, dx = (
        ("right", 1.0, -4)
        if where > 0.75
        else ("left", 0.0, 4)
        if where < 0.25
        else ("center", 0.5, 0)
    )
    axis.annotate(
        f"min {value:.2f} mm at pose {tight}",
        xy=(tight, value),
        xytext=(dx, 22),
        textcoords="offset points",
        ha=ha,
        fontsize=8,
        arrowprops={"arrowstyle": "->", "lw": 0.8, "relpos": (corner, 0.0)},
    )


def _tightest_value(geo: RunGeometry, pose: int) -> float:
    """The clearance [m] at ``pose`` of the group nearest its own d0 (the smallest without
    groups)."""
    if not geo.clearance_groups:
        return float(geo.clearance[pose])
    group = min(geo.clearance_groups, key=lambda g: g.clearance[pose] - g.d0)
    return float(group.clearance[pose])


def _other_lines(axis: Any, geo: RunGeometry, poses: np.ndarray, finite: np.ndarray) -> None:
    """Control points, whole links, d0, the tight poses and the panel's limits."""
    points = geo.scenario.clearance.control_points
    for c, (link, fraction) in enumerate(points):
        axis.plot(
            poses,
            geo.point_clearance[1:, c] * 1e3,
            lw=1.0,
            color=f"C{c + 4}",
            label=f"control point: link {link} at {fraction:g}",
        )
    links = geo.link_clearance
    if links is not None and geo.points_only:  # what the control points leave unchecked
        axis.plot(
            poses,
            links[1:] * 1e3,
            color=WHOLE_LINKS,
            ls=(0, (2, 1.5)),
            lw=1.2,
            label=f"whole links, not kept (min {np.min(links[1:], initial=np.inf) * 1e3:.2f} mm)",
        )
    if geo.d0 > 0 and not geo.clearance_groups:
        axis.axhline(geo.d0 * 1e3, color=style.TOLERANCE, ls="--", lw=1.2, label="d0")
    near = geo.tight_poses()
    for k, (first, last) in enumerate(runs_of(near)):
        axis.axvspan(
            first - 0.5,
            last + 0.5,
            color=style.RING,
            alpha=0.18,
            lw=0,
            label=f"within {TIGHT_MARGIN_M * 1e3:g} mm of d0: {near.size} poses"
            if k == 0
            else None,
        )
    axis.set_ylabel("clearance [mm]")
    low = [geo.d0 * 1e3, *(group.d0 * 1e3 for group in geo.clearance_groups)]
    if finite.any():
        low.append(float(np.min(geo.clearance[1:][finite])) * 1e3)
    if links is not None and geo.points_only and poses.size:
        low.append(float(np.min(links[1:])) * 1e3)
    axis.set_ylim(bottom=min(0.0, *low))


def write_clearance_plot(geo: RunGeometry, folder: str | os.PathLike[str]) -> Path:
    """Write ``clearance.png`` into ``folder``; returns its path."""
    return write_picture(folder, "clearance.png", png_bytes(clearance_figure(geo)))
