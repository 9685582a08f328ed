"""``motion.gif``: the arm moving along the path, with a pose counter.

At most ``MAX_FRAMES`` evenly spaced configurations (always the first and the last) are drawn
over the fixed scene of :mod:`redres.plots.scene`, with the tool tip's trace so far and the
initial configuration as a faint ghost. Frames are rendered with Agg and written with Pillow
on one shared palette without dithering, so the file is small and the same trajectory gives
the same bytes.
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.plots import style
from redres.plots.backend import new_figure, require_pillow, write_picture
from redres.plots.data import RunGeometry
from redres.plots.scene import draw_scene

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FIGSIZE_IN = (5.0, 5.0)
MAX_FRAMES = 60
FRAME_MS = 100
"""Display time of a frame [ms]; the last frame is held ``HOLD_LAST`` times as long."""
HOLD_LAST = 10
PALETTE_COLORS = 64


def frame_poses(n_solved: int, max_frames: int = MAX_FRAMES) -> list[int]:
    """Pose indices 0..n_solved shown as frames: evenly spaced, at most ``max_frames``."""
    count = min(n_solved + 1, max_frames)
    return sorted({int(round(v)) for v in np.linspace(0, n_solved, count)})


def motion_gif_bytes(geo: RunGeometry, max_frames: int = MAX_FRAMES) -> bytes:
    """The animation as GIF bytes."""
    require_pillow()  # a missing extra fails before anything is drawn
    figure, show_pose = motion_figure(geo)
    frames = []
    for i in frame_poses(geo.n_solved, max_frames):
        show_pose(i)
        frames.append(render_frame(figure))
    return encode_gif(frames)


def motion_figure(geo: RunGeometry) -> tuple[Figure, Callable[[int], None]]:
    """The animation's figure, laid out once, and the function that shows pose ``i`` on it."""
    figure = new_figure(*FIGSIZE_IN, style.GIF_DPI)
    ax = figure.add_subplot()
    draw_scene(ax, geo)
    ghost = geo.joints[0]
    ax.plot(ghost[:, 0], ghost[:, 1], color=style.INITIAL, lw=1.5, alpha=0.25, marker="o", ms=3)
    (trace,) = ax.plot([], [], color=style.TIGHT, lw=1.2, zorder=6)
    (arm,) = ax.plot([], [], color=style.INITIAL, lw=2.6, marker="o", ms=5, zorder=7)
    (points,) = ax.plot([], [], linestyle="", marker="D", ms=4.5, color=style.CONTROL, zorder=8)
    n_total = geo.scenario.n_poses
    links = geo.link_clearance if geo.points_only else None

    def caption(i: int) -> str:
        text = f"{geo.scenario.name}: pose {i} / {n_total}"
        if np.isfinite(geo.clearance[i]):
            text += f", clearance {geo.clearance[i] * 1e3:.1f} mm"
        if links is not None:  # what the control points leave unchecked
            text += f"\n(control points; whole links {links[i] * 1e3:.1f} mm)"
        return text

    # The longest caption sets the layout (negative, three-digit clearances are widest).
    widest = max((caption(i) for i in range(geo.n_solved + 1)), key=len)
    counter = ax.set_title(widest, fontsize=10)
    # Laid out once, around the widest tick labels, the axis labels and the counter: every
    # frame has the same layout and nothing is clipped (tick label widths depend on the data).
    figure.tight_layout(pad=0.4)
    tips = geo.joints[:, -1]

    def show_pose(i: int) -> None:
        arm.set_data(geo.joints[i, :, 0], geo.joints[i, :, 1])
        trace.set_data(tips[: i + 1, 0], tips[: i + 1, 1])
        cps = geo.control_points[i]
        points.set_data(cps[:, 0], cps[:, 1])
        counter.set_text(caption(i))

    return figure, show_pose


def render_frame(figure: Figure) -> Any:
    """The figure as drawn now, as a Pillow RGB image (one frame of an animation)."""
    image_module = require_pillow()
    canvas: Any = figure.canvas
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return image_module.fromarray(rgba[..., :3].copy())


def encode_gif(frames: list[Any]) -> bytes:
    """Pillow RGB frames as one GIF: a shared palette, no dithering, the last frame held."""
    image_module = require_pillow()
    # One palette for every frame, taken from the last (it holds the whole trace).
    palette = frames[-1].quantize(
        PALETTE_COLORS, method=image_module.Quantize.MEDIANCUT, dither=image_module.Dither.NONE
    )
    indexed = [f.quantize(palette=palette, dither=image_module.Dither.NONE) for f in frames]
    durations = [FRAME_MS] * len(indexed)
    durations[-1] = FRAME_MS * HOLD_LAST
    buffer = io.BytesIO()
    indexed[0].save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=indexed[1:],
        duration=durations,
        loop=0,
        optimize=False,
    )
    return buffer.getvalue()


def write_motion_gif(geo: RunGeometry, folder: str | os.PathLike[str]) -> Path:
    """Write ``motion.gif`` into ``folder``; returns its path."""
    return write_picture(folder, "motion.gif", motion_gif_bytes(geo))
