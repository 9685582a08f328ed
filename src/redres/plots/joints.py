"""``joints.png``: which joint does the work, and where a method jumps.

Top panel: each joint angle :math:`q_j` [rad] against the pose index 0..k. Bottom panel: the
per-step motion :math:`|\\Delta q_{ij}| = |q_{ij} - q_{(i-1)j}|` [deg] of each joint against
the pose index 1..k, with the per-step search box :math:`\\Delta\\theta_j` as dotted lines when
the scenario sets one and the method imposes it. Each joint's legend entry carries its total
:math:`\\sum_i |\\Delta q_{ij}|`; the legends sit right of the panels, over no line.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.plots import style
from redres.plots.backend import integer_ticks, new_figure, png_bytes, write_picture
from redres.plots.data import RunGeometry

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FIGSIZE_IN = (9.6, 6.5)
RIGHT = 0.76
"""The panels end here [figure fraction]; the legends sit to their right, over no line."""
MARKERS_UP_TO = 30
"""Per-step points are marked only on runs of at most this many poses (more would clutter)."""


def joints_figure(geo: RunGeometry) -> Figure:
    """Joint angles and per-step joint motion against the pose index (two panels)."""
    from matplotlib.legend_handler import HandlerTuple

    figure = new_figure(*FIGSIZE_IN, style.DPI)
    top, bottom = figure.subplots(2, 1, sharex=True)
    traj = geo.trajectory
    poses = np.arange(traj.shape[0])
    steps_deg = np.degrees(np.abs(np.diff(traj, axis=0)))
    colors = [f"C{j}" for j in range(traj.shape[1])]
    names = joint_labels(geo.scenario, traj.shape[1])
    for j in range(traj.shape[1]):
        total = math.radians(float(np.sum(steps_deg[:, j])))
        # A URDF name takes a line of its own: the legend keeps to the figure's margin.
        sep = "\n" if names[j] != f"q{j + 1}" else "  "
        label = f"{names[j]}{sep}(\u03a3|\u0394q{j + 1}| = {total:.2f} rad)"
        top.plot(poses, traj[:, j], color=colors[j], linewidth=1.5, label=label)
        if steps_deg.shape[0]:
            marker = "." if steps_deg.shape[0] <= MARKERS_UP_TO else ""
            bottom.plot(
                poses[1:], steps_deg[:, j], color=colors[j], linewidth=1.2, marker=marker, ms=3
            )
    bounds = geo.scenario.solver.step_bounds
    if bounds is not None and not uses_step_box(geo.summary):
        bottom.text(
            1.02,
            1.0,
            f"{geo.method} does not\nimpose the per-step box",
            transform=bottom.transAxes,
            va="top",
            fontsize=8,
        )
        bounds = None
    if bounds is not None:
        handles, labels = [], []
        for group, value in box_lines(bounds):
            lines = tuple(
                bottom.axhline(
                    value,
                    color=colors[j],
                    # Joints sharing a box take turns along one line, so each colour shows.
                    linestyle=":" if len(group) == 1 else (2.0 * k, (2.0, 2.0 * (len(group) - 1))),
                    linewidth=1.0 if len(group) == 1 else 1.3,
                )
                for k, j in enumerate(group)
            )
            handles.append(lines)
            labels.append(", ".join(f"q{j + 1}" for j in group) + " box")
        bottom.legend(
            handles,
            labels,
            handler_map={tuple: HandlerTuple(ndivide=None, pad=0)},
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize=8,
            title="per-step box \u0394\u03b8_j",
            title_fontsize=8,
        )
    top.set_ylabel("joint angle [rad]")
    top.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    top.grid(True, color=style.GRID, linewidth=0.6)
    top.set_title(geo.title(), fontsize=10)
    bottom.set_ylabel("|\u0394q| per step [deg]")
    bottom.set_xlabel("pose index")
    if bounds is not None:  # every box line inside the panel
        highest = max(float(np.max(steps_deg, initial=0.0)), math.degrees(max(bounds)))
        bottom.set_ylim(0, 1.08 * highest if highest > 0 else 1.0)
    else:
        bottom.set_ylim(bottom=0)
    bottom.grid(True, color=style.GRID, linewidth=0.6)
    bottom.set_xlim(0, max(1, geo.scenario.n_poses))
    bottom.xaxis.set_major_locator(integer_ticks())  # pose indices are whole numbers
    figure.subplots_adjust(left=0.08, right=RIGHT, top=0.94, bottom=0.09, hspace=0.08)
    return figure


def joint_labels(scenario: Any, n: int) -> list[str]:
    """``q1``, ``q2``, ...; with the URDF's joint names where the robot has them
    (``q1 shoulder_pan_joint``), so the legend says which joint a line is."""
    names = getattr(scenario.robot, "joint_names", None) or ()
    return [f"q{j + 1} {names[j]}" if j < len(names) else f"q{j + 1}" for j in range(n)]


def uses_step_box(summary: dict[str, Any]) -> bool:
    """Whether the run imposed the per-step box, as its plan said (``summary.json``'s
    ``step_box_imposed``); a summary without it (an older folder): assume it did (the box
    lines are drawn, as before)."""
    imposed = summary.get("step_box_imposed")
    return True if imposed is None else bool(imposed)


def box_lines(bounds: Sequence[float]) -> list[tuple[list[int], float]]:
    """The per-step box as lines: ``(joints, value [deg])``, one per distinct value, high first.

    Joints with the same box (paper-circle: q1 and q4, both 4 deg) share one line.
    """
    groups: dict[float, list[int]] = {}
    for j, bound in enumerate(bounds):
        groups.setdefault(round(math.degrees(bound), 9), []).append(j)
    return [(joints, value) for value, joints in sorted(groups.items(), reverse=True)]


def write_joints_plot(geo: RunGeometry, folder: str | os.PathLike[str]) -> Path:
    """Write ``joints.png`` into ``folder``; returns its path."""
    return write_picture(folder, "joints.png", png_bytes(joints_figure(geo)))
