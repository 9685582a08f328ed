"""The fixed part of an arm picture: obstacles, their d0 rings, the desired path, the limits.

Shared by :mod:`redres.plots.arm` (the still picture) and :mod:`redres.plots.motion` (the
animation) so both draw the workspace the same way.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from redres.planar.obstacles import PlanarObstacle
from redres.planar.scenario import PlanarScenario
from redres.plots import style
from redres.plots.data import RunGeometry


def _obstacles(geo: RunGeometry) -> tuple[PlanarObstacle, ...]:
    # Drawn for the planar kind only (its registration names these pictures).
    return cast(PlanarScenario, geo.scenario).obstacles


def scene_limits(geo: RunGeometry, margin: float = 0.06) -> tuple[float, float, float, float]:
    """Data limits ``(x_min, x_max, y_min, y_max)`` [m] holding the arm, obstacles and path."""
    points = [geo.joints.reshape(-1, 2), geo.scenario.targets[:, :2]]
    ring = geo.d0 if geo.control_points.shape[1] or geo.scenario.clearance.links else 0.0
    for obstacle in _obstacles(geo):
        points.append(obstacle.outline(ring))
    every = np.concatenate(points, axis=0)
    lo, hi = every.min(axis=0), every.max(axis=0)
    pad = margin * float(max(hi - lo)) + 1e-3
    return float(lo[0] - pad), float(hi[0] + pad), float(lo[1] - pad), float(hi[1] + pad)


def _fit_box(
    ax: Any, limits: tuple[float, float, float, float]
) -> tuple[float, float, float, float]:
    """Widen the limits so one metre is as long in x as in y within the axes' box."""
    x0, x1, y0, y1 = limits
    box = ax.get_position()
    width_in, height_in = ax.figure.get_size_inches()
    box_ratio = (box.height * height_in) / (box.width * width_in)
    data_ratio = (y1 - y0) / (x1 - x0)
    if data_ratio < box_ratio:
        grow = ((x1 - x0) * box_ratio - (y1 - y0)) / 2
        y0, y1 = y0 - grow, y1 + grow
    else:
        grow = ((y1 - y0) / box_ratio - (x1 - x0)) / 2
        x0, x1 = x0 - grow, x1 + grow
    return x0, x1, y0, y1


def draw_scene(ax: Any, geo: RunGeometry) -> list[tuple[Any, str]]:
    """Draw obstacles (filled, outlined), d0 rings and the desired path on ``ax``.

    Returns:
        ``(artist, label)`` pairs for a legend.
    """
    from matplotlib import patheffects
    from matplotlib.patches import Polygon

    handles: list[tuple[Any, str]] = []
    has_clearance = bool(geo.control_points.shape[1] or geo.scenario.clearance.links)
    for k, obstacle in enumerate(_obstacles(geo)):
        disc = Polygon(
            obstacle.outline(),
            closed=True,
            facecolor=style.OBSTACLE_FILL,
            edgecolor=style.OBSTACLE_EDGE,
            linewidth=style.OBSTACLE_EDGE_WIDTH_PT,
            zorder=1,
        )
        ax.add_patch(disc)
        if k == 0:
            handles.append((disc, "obstacle"))
        if has_clearance and geo.d0 > 0:
            ring = Polygon(
                obstacle.outline(geo.d0),
                closed=True,
                fill=False,
                edgecolor=style.RING,
                linestyle="--",
                linewidth=1.2,
                zorder=1.5,
            )
            ax.add_patch(ring)
            if k == 0:
                kept = " (kept by the control points)" if geo.points_only else ""
                handles.append((ring, f"d0 = {geo.d0 * 1e3:g} mm from the surface{kept}"))
    targets = geo.scenario.targets
    # Above the arms (the tool tips sit on it), solid and haloed in white: a path that runs
    # along an obstacle's outline (paper-circle) would otherwise vanish in the dark red.
    (path,) = ax.plot(
        targets[:, 0],
        targets[:, 1],
        color=style.PATH,
        linewidth=1.8,
        zorder=style.PATH_ZORDER,
        path_effects=[patheffects.withStroke(linewidth=4.2, foreground="white")],
    )
    handles.append((path, "desired path"))
    base = geo.joints[0, 0]
    (base_marker,) = ax.plot(
        [base[0]], [base[1]], marker="s", color="black", markersize=7, linestyle="", zorder=7
    )
    handles.append((base_marker, "base"))
    x0, x1, y0, y1 = _fit_box(ax, scene_limits(geo))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, color=style.GRID, linewidth=0.6, zorder=0)
    ax.set_axisbelow(True)
    return handles
