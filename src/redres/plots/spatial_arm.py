"""``arm.png`` and ``motion.gif`` of a spatial (URDF) arm, drawn in 3-D.

The chain is drawn as the polyline through the origins of its frames 0..n+1 (base, every
joint, tool tip), with dots at the joints. ``arm.png`` has two views of the same scene (an
oblique one and one from above): the obstacles (spheres as translucent
surfaces, capsules as thick segments, boxes as wireframes), the desired path (blue, dashed),
the tool tip's path (orange), the arm at evenly spaced poses coloured by pose index, the
initial configuration in black, the configuration with the smallest clearance in magenta and a
red cross at the tool of every pose that is not met. Axes are in metres with equal scales.
``motion.gif`` shows the arm moving along the path in the oblique view, with the tool trace so
far and a pose counter. Both are computed from a :class:`~redres.plots.data.RunGeometry`
(``joints`` ``(k + 1, n + 2, 3)``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from redres.core.robot import FloatArray
from redres.plots import style
from redres.plots.backend import new_figure, png_bytes, require_pillow, write_picture
from redres.plots.data import RunGeometry, drawn_poses, every_kth_label
from redres.plots.motion import MAX_FRAMES, encode_gif, frame_poses, render_frame
from redres.spatial.obstacles import BoxObstacle, CapsuleObstacle, Obstacle, SphereObstacle
from redres.spatial.scenario import SpatialScenario
from redres.spatial.shapes.halfspace import HalfspaceObstacle

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FIGSIZE_IN = (12.0, 6.5)
GIF_FIGSIZE_IN = (5.0, 5.0)
GIF_DPI = 96
"""The spatial GIF's resolution [dots per inch]: 480 px frames (3-D tick labels need room)."""
GIF_TICK_PT = 8
"""Tick labels of the GIF [pt]: 10.7 px at ``GIF_DPI``."""
GIF_TITLE_PT = 10
GIF_CAPSULE = "#6a8caf"
"""The link capsules in the GIF (steel blue)."""
MAX_DRAWN = 12
"""At most this many poses (plus the initial one) are drawn in ``arm.png``."""
OBLIQUE_VIEW = (22.0, -135.0)
"""(elevation, azimuth) [deg] of the oblique view: from behind the base, to the side."""
TOP_VIEW = (90.0, -90.0)
"""Seen from above: x to the right, y up."""
TOOL_PATH = "#e08214"
"""The tool tip's actual path (orange)."""


def _obstacles(geo: RunGeometry) -> tuple[Obstacle, ...]:
    # This module draws the URDF kind only (its registration names it), so the scenario is one.
    scenario = cast(SpatialScenario, geo.scenario)
    return scenario.obstacles


def _limits(geo: RunGeometry) -> tuple[FloatArray, float]:
    """Centre ``(3,)`` and half-width [m] of a cube holding arm, path and obstacles."""
    points = [geo.joints.reshape(-1, 3), geo.scenario.targets[:, :3]]
    for obstacle in _obstacles(geo):
        if isinstance(obstacle, SphereObstacle):
            c = np.array(obstacle.center)
            points.append(np.array([c - obstacle.radius, c + obstacle.radius]))
        elif isinstance(obstacle, CapsuleObstacle):
            points.append(np.array([obstacle.start, obstacle.end]))
        elif isinstance(obstacle, BoxObstacle):
            points.append(_box_corners(obstacle))
        elif np.isfinite(obstacle.bounding_sphere()[1]):  # other shapes: their outline
            points.append(obstacle.edges().reshape(-1, 3))
    every = np.concatenate(points, axis=0)
    lo, hi = every.min(axis=0), every.max(axis=0)
    return (lo + hi) / 2.0, 0.55 * float(np.max(hi - lo)) + 1e-3


def plane_in_cube(halfspace: HalfspaceObstacle, center: FloatArray, half: float) -> FloatArray:
    r"""The polygon ``(m, 3)`` where a half-space's boundary plane :math:`n \cdot p = o` cuts
    the cube :math:`|p - c|_\infty \le h` (the 3-D axes), corners in order around it; empty
    ``(0, 3)`` when the plane misses the cube.

    Each cube edge :math:`a + t (b - a)`, :math:`t \in [0, 1]`, crosses the plane at
    :math:`t = (o - n \cdot a) / n \cdot (b - a)`; the crossings are sorted by their angle
    about their mean in the plane.
    """
    n = np.asarray(halfspace.normal, dtype=float)
    n = n / np.linalg.norm(n)
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    corners = np.asarray(center, dtype=float) + half * signs
    points = []
    for i in range(8):
        for j in range(i + 1, 8):
            if bin(i ^ j).count("1") != 1:
                continue  # not an edge
            a, b = corners[i], corners[j]
            da, db = n @ a - halfspace.offset, n @ b - halfspace.offset
            if da == 0.0:
                points.append(a)
            if db == 0.0:
                points.append(b)
            if da * db < 0.0:
                points.append(a + da / (da - db) * (b - a))
    if len(points) < 3:
        return np.zeros((0, 3))
    cloud = np.unique(np.round(np.array(points), 12), axis=0)
    mean = cloud.mean(axis=0)
    u = cloud[0] - mean if np.linalg.norm(cloud[0] - mean) > 0 else np.cross(n, [1.0, 0, 0])
    u = u / np.linalg.norm(u)
    v = np.cross(n, u)
    angles = np.arctan2((cloud - mean) @ v, (cloud - mean) @ u)
    return np.asarray(cloud[np.argsort(angles)])


def _box_corners(box: BoxObstacle) -> FloatArray:
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    return np.array(box.center) + (signs * 0.5 * np.array(box.size)) @ box.rotation.T


def _draw_obstacles(ax: Any, geo: RunGeometry) -> list[tuple[Any, str]]:
    handles: list[tuple[Any, str]] = []
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 28), np.linspace(0, np.pi, 15))
    sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
    shell_drawn = False
    for obstacle in _obstacles(geo):
        if isinstance(obstacle, SphereObstacle):
            xyz = np.array(obstacle.center) + obstacle.radius * sphere
            ax.plot_surface(
                *np.moveaxis(xyz, -1, 0),  # its x, y and z grids
                color=style.OBSTACLE_FILL,
                edgecolor=style.OBSTACLE_EDGE,
                linewidth=0.3,
                alpha=0.55,
                shade=False,
                zorder=1,
            )
            if geo.d0 > 0:  # the d0 shell: a capsule touching it is exactly d0 away
                shell = np.array(obstacle.center) + (obstacle.radius + geo.d0) * sphere
                ax.plot_wireframe(
                    *np.moveaxis(shell, -1, 0),  # its x, y and z grids
                    color=style.RING,
                    linewidth=0.5,
                    alpha=0.6,
                    rstride=2,
                    cstride=2,
                    zorder=1.5,
                )
                shell_drawn = True
        elif isinstance(obstacle, CapsuleObstacle):
            ends = np.array([obstacle.start, obstacle.end])
            ax.plot(*ends.T, color=style.OBSTACLE_EDGE, lw=8, alpha=0.5, solid_capstyle="round")
        elif isinstance(obstacle, HalfspaceObstacle):  # its plane, cut to the axes' cube
            polygon = plane_in_cube(obstacle, *_limits(geo))
            if polygon.shape[0] >= 3:
                from mpl_toolkits.mplot3d.art3d import Poly3DCollection

                face = Poly3DCollection(
                    [polygon], facecolor=style.OBSTACLE_FILL, edgecolor=style.OBSTACLE_EDGE,
                    linewidths=1.0, alpha=0.3, zorder=0.5,
                )  # fmt: skip
                face.set_gid(f"halfspace {obstacle.name}")
                ax.add_collection3d(face)
        elif not isinstance(obstacle, BoxObstacle):  # other shapes draw their own outline
            for edge in obstacle.edges():
                ax.plot(*edge.T, color=style.OBSTACLE_EDGE, lw=1.0)
        else:
            corners = _box_corners(obstacle)
            for i in range(8):
                for j in range(i + 1, 8):
                    if bin(i ^ j).count("1") == 1:  # corners differing in one sign: an edge
                        ax.plot(*corners[[i, j]].T, color=style.OBSTACLE_EDGE, lw=1.5)
    if geo.scenario.obstacles:
        proxy = ax.plot([], [], color=style.OBSTACLE_EDGE, lw=6, alpha=0.5)[0]
        handles.append((proxy, "obstacle"))
    if shell_drawn:
        proxy = ax.plot([], [], color=style.RING, lw=1.0)[0]
        handles.append((proxy, f"d0 shell: {geo.d0 * 1e3:g} mm from the surface"))
    return handles


def _draw_arm(
    ax: Any, joints: FloatArray, color: Any, width: float, size: float, zorder: float = 3.0
) -> Any:
    (line,) = ax.plot(*joints.T, color=color, lw=width, marker="o", ms=size, zorder=zorder)
    return line


def link_capsules(geo: RunGeometry) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The robot's capsules at every pose: starts, ends ``(k + 1, m, 3)`` [m], radii ``(m,)``.

    These are the shapes the clearance is measured on (link radii, extra capsules); control
    points (radius 0) are left out.
    """
    from redres.spatial.problem import build_spatial_problem

    # Drawn for the URDF kind only (its registration names these pictures).
    problem = build_spatial_problem(cast(SpatialScenario, geo.scenario))
    starts, ends = problem.capsule_segments(geo.trajectory)
    radii = np.asarray(problem.capsule_radii, dtype=float)
    names = list(problem.capsule_names) + [""] * (radii.size - len(problem.capsule_names))
    keep = (radii > 0) & ~np.array([bool(n) for n in names], dtype=bool)  # bodies: drawn apart
    return starts[:, keep], ends[:, keep], radii[keep]


TOOL_BODY = "#d95f02"
"""The tool bodies ([[tool.bodies]]) in arm.png."""


def _draw_tool_bodies(ax: Any, geo: RunGeometry, pose: int) -> Any | None:
    """The tool bodies at ``pose`` as they are (capsules as surfaces, boxes and meshes as
    their edges); returns a legend proxy, or ``None`` without bodies."""
    from scipy.spatial import ConvexHull

    from redres.spatial.problem import build_spatial_problem
    from redres.spatial.shapes.base import box_edges
    from redres.spatial.tool_bodies import tip_link_offset

    scenario = cast(SpatialScenario, geo.scenario)
    bodies = scenario.clearance.tool_bodies
    if not bodies:
        return None
    chain = build_spatial_problem(scenario).spatial_chain
    rot, pos = chain.frames(np.asarray(geo.trajectory[pose], dtype=float))
    last = np.eye(4)
    last[:3, :3], last[:3, 3] = rot[chain.n_joints], pos[chain.n_joints]
    tip = last @ tip_link_offset(scenario.robot)
    for body in bodies:
        element = body.element
        placed = tip @ element.origin
        if element.kind == "capsule":
            radius, length = element.size
            half = placed[:3, 2] * (0.5 * length)
            a, b = placed[:3, 3] - half, placed[:3, 3] + half
            _draw_capsules(ax, a[None], b[None], np.array([radius]), TOOL_BODY, 0.45)
            continue
        if element.kind == "box":
            edges = box_edges(placed[:3, 3], placed[:3, :3], np.array(element.size) / 2)
        else:
            world = element.vertices @ placed[:3, :3].T + placed[:3, 3]
            hull = ConvexHull(world).simplices
            edges = np.concatenate([world[hull[:, [0, 1]]], world[hull[:, [1, 2]]]])
        for edge in edges:
            ax.plot(*edge.T, color=TOOL_BODY, lw=0.8, zorder=4)
    return ax.plot([], [], color=TOOL_BODY, lw=7, alpha=0.5)[0]


def _tube(
    a: FloatArray, b: FloatArray, radius: float, sides: int = 14, rows: int = 5
) -> FloatArray:
    """Surface points ``(2 * rows, sides + 1, 3)`` of a capsule: a cylinder with half-sphere
    ends of ``radius`` [m] around the segment ``a``-``b``."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    u = np.linspace(0.0, 2 * np.pi, sides + 1)
    ring = np.cos(u)[:, None] * x + np.sin(u)[:, None] * y  # (sides + 1, 3)
    surface = []
    for t in np.linspace(-np.pi / 2, 0.0, rows):  # the cap at a, then the cap at b
        surface.append(a + radius * (np.cos(t) * ring + np.sin(t) * z))
    for t in np.linspace(0.0, np.pi / 2, rows):
        surface.append(b + radius * (np.cos(t) * ring + np.sin(t) * z))
    return np.array(surface)


def _draw_capsules(
    ax: Any,
    starts: FloatArray,
    ends: FloatArray,
    radii: FloatArray,
    color: Any,
    alpha: float,
    coarse: bool = False,
) -> list[Any]:
    """The capsules of one pose as translucent surfaces; returns the artists (to remove).

    ``coarse``: fewer facets (the animation's small frames, drawn once per frame).
    """
    artists = []
    for a, b, radius in zip(starts, ends, radii, strict=True):
        xyz = _tube(a, b, float(radius), *((10, 3) if coarse else (14, 5)))
        artists.append(
            ax.plot_surface(
                *np.moveaxis(xyz, -1, 0),  # its x, y and z grids
                color=color,
                alpha=alpha,
                linewidth=0,
                shade=True,
                zorder=2,
            )
        )
    return artists


def _scene(ax: Any, geo: RunGeometry, view: tuple[float, float]) -> list[tuple[Any, str]]:
    """Obstacles, desired path, base; equal scales; returns legend handles."""
    from matplotlib import patheffects

    # Drawn in a fixed order (mplot3d's depth sort puts a whole line behind a sphere): the
    # obstacles, the capsules, the arms, then the paths on top, the desired one wide with a
    # white halo and the tool's thinner on it, so both show where they coincide.
    ax.computed_zorder = False
    handles = _draw_obstacles(ax, geo)
    path = geo.scenario.targets[:, :3]
    halo = [patheffects.withStroke(linewidth=5.0, foreground="white")]
    (desired,) = ax.plot(*path.T, color=style.PATH, lw=2.6, zorder=6, path_effects=halo)
    handles.append((desired, "desired path"))
    base = geo.joints[0, 0]
    (marker,) = ax.plot([base[0]], [base[1]], [base[2]], "s", color="black", ms=7, zorder=8)
    handles.append((marker, "base"))
    center, half = _limits(geo)
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] - half, center[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.view_init(elev=view[0], azim=view[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    # mplot3d turns the z label along its axis, which reads "[m] z" top-down in the oblique
    # view; upright like a 2-D y label it reads "z [m]" bottom-up.
    ax.zaxis.set_rotate_label(False)
    ax.set_zlabel("z [m]", rotation=90)
    ax.tick_params(labelsize=7)
    return handles


def _draw_run(
    ax: Any,
    geo: RunGeometry,
    view: tuple[float, float],
    capsules: tuple[FloatArray, FloatArray, FloatArray] | None = None,
) -> list[tuple[Any, str]]:
    from matplotlib import colormaps
    from matplotlib.colors import Normalize

    handles = _scene(ax, geo, view)
    cmap = colormaps[style.POSE_COLORMAP]
    norm = Normalize(0, max(1, geo.scenario.n_poses))
    indices = drawn_poses(geo.n_solved, MAX_DRAWN)
    for i in indices[1:]:
        _draw_arm(ax, geo.joints[i], cmap(norm(i)), 1.2, 2.5)
    if len(indices) > 1:
        swatch = tuple(ax.plot([], [], color=cmap(v), lw=2.5)[0] for v in (0.0, 0.35, 0.7, 1.0))
        label = every_kth_label(indices[1] - indices[0]) + " (colour: pose index)"
        handles.append((swatch, label))
    tips = geo.joints[:, -1]
    (tool,) = ax.plot(*tips.T, color=TOOL_PATH, lw=1.1, zorder=7)
    handles.append((tool, "tool path"))
    tight = geo.tightest_pose()
    if tight is not None:
        if capsules is not None and capsules[2].size:
            starts, ends, radii = capsules
            _draw_capsules(ax, starts[tight], ends[tight], radii, style.TIGHT, 0.22)
            proxy = ax.plot([], [], color=style.TIGHT, lw=7, alpha=0.3)[0]
            handles.append((proxy, f"link capsules at pose {tight}"))
        proxy = _draw_tool_bodies(ax, geo, tight)
        if proxy is not None:
            names = ", ".join(
                b.name for b in cast(SpatialScenario, geo.scenario).clearance.tool_bodies
            )
            handles.append((proxy, f"tool bodies ({names}) at pose {tight}"))
        line = _draw_arm(ax, geo.joints[tight], style.TIGHT, 2.2, 3.5, zorder=4)
        label = f"smallest clearance: pose {tight}, {geo.clearance[tight] * 1e3:.1f} mm"
        handles.append((line, label))
    initial = _draw_arm(ax, geo.joints[0], style.INITIAL, 2.8, 4.5, zorder=5)
    handles.append((initial, "initial (pose 0)"))
    unmet = np.flatnonzero(geo.unmet()) + 1
    if unmet.size:
        bad = tips[unmet]
        (crosses,) = ax.plot(*bad.T, "x", color="red", ms=7, ls="", zorder=9)
        handles.append((crosses, f"pose not met ({unmet.size})"))
    return handles


def spatial_arm_figure(geo: RunGeometry) -> Figure:
    """Two 3-D views of the run: oblique (left) and from above (right)."""
    import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3-D projection)
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    figure = new_figure(*FIGSIZE_IN, style.DPI)
    left = figure.add_axes((0.0, 0.12, 0.47, 0.8), projection="3d")
    right: Any = figure.add_axes((0.47, 0.12, 0.47, 0.8), projection="3d")
    capsules = link_capsules(geo)
    handles = _draw_run(left, geo, OBLIQUE_VIEW, capsules)
    _draw_run(right, geo, TOP_VIEW, capsules)
    left.set_title("oblique view", fontsize=9, y=0.98)
    right.set_title("seen from above", fontsize=9, y=0.98)
    right.set_zticks([])  # edge-on from above: z ticks would pile up in one corner
    right.set_zlabel("")
    from matplotlib.legend_handler import HandlerTuple

    figure.legend(
        [h for h, _ in handles],
        [label for _, label in handles],
        handler_map={tuple: HandlerTuple(ndivide=None, pad=0)},
        loc="lower center",
        ncol=4,
        fontsize=8,
        framealpha=0.9,
    )
    colorbar_ax = figure.add_axes((0.95, 0.2, 0.012, 0.65))
    norm = Normalize(0, max(1, geo.scenario.n_poses))
    cmap = ScalarMappable(norm=norm, cmap=style.POSE_COLORMAP)
    figure.colorbar(cmap, cax=colorbar_ax, label="pose index")
    figure.suptitle(geo.title(), fontsize=10, y=0.985)
    return figure


def spatial_motion_gif_bytes(geo: RunGeometry, max_frames: int = MAX_FRAMES) -> bytes:
    """The 3-D animation as GIF bytes (oblique view, same frames as the planar GIF).

    Each frame shows the link capsules of its pose (the clearance is measured on them) and
    the d0 shells; the frames are ``GIF_FIGSIZE_IN`` at ``GIF_DPI`` (480 px) with tick labels
    of ``GIF_TICK_PT`` points, readable at that size.
    """
    import mpl_toolkits.mplot3d  # noqa: F401

    require_pillow()  # a missing extra fails before anything is drawn
    figure = new_figure(*GIF_FIGSIZE_IN, GIF_DPI)
    ax = figure.add_axes((0.02, 0.02, 0.96, 0.9), projection="3d")
    _scene(ax, geo, OBLIQUE_VIEW)
    ax.tick_params(labelsize=GIF_TICK_PT)
    ghost = geo.joints[0]
    ax.plot(*ghost.T, color=style.INITIAL, lw=1.5, alpha=0.25, marker="o", ms=3, zorder=3)
    trace: Any = ax.plot([], [], [], color=TOOL_PATH, lw=1.4, zorder=7)[0]
    arm: Any = ax.plot([], [], [], color=style.INITIAL, lw=2.6, marker="o", ms=4, zorder=4)[0]
    counter = figure.suptitle("", fontsize=GIF_TITLE_PT)
    starts, ends, radii = link_capsules(geo)
    tips = geo.joints[:, -1]
    frames = []
    shapes: list[Any] = []
    for i in frame_poses(geo.n_solved, max_frames):
        for artist in shapes:
            artist.remove()
        shapes = _draw_capsules(ax, starts[i], ends[i], radii, GIF_CAPSULE, 0.3, coarse=True)
        arm.set_data_3d(*geo.joints[i].T)
        trace.set_data_3d(*tips[: i + 1].T)
        text = f"{geo.scenario.name}: pose {i} / {geo.scenario.n_poses}"
        if np.isfinite(geo.clearance[i]):
            text += f", clearance {geo.clearance[i] * 1e3:.1f} mm"
        counter.set_text(text)
        frames.append(render_frame(figure))
    return encode_gif(frames)


def write_spatial_arm_plot(geo: RunGeometry, folder: str | os.PathLike[str]) -> Path:
    """Write ``arm.png`` (3-D) into ``folder``; returns its path."""
    return write_picture(folder, "arm.png", png_bytes(spatial_arm_figure(geo)))


def write_spatial_motion_gif(geo: RunGeometry, folder: str | os.PathLike[str]) -> Path:
    """Write ``motion.gif`` (3-D) into ``folder``; returns its path."""
    return write_picture(folder, "motion.gif", spatial_motion_gif_bytes(geo))
