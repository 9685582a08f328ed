"""The one place matplotlib is imported: lazily, with the Agg backend, never through pyplot.

Figures are built as :class:`matplotlib.figure.Figure` objects with an Agg canvas attached, so
no global pyplot state is touched and no display is needed. Pictures are written with fixed
size and dpi and without the software tag, so the same inputs give the same bytes (for a given
matplotlib and Pillow version).
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from redres.errors import MissingExtraError
from redres.results.atomic import write_bytes_atomic

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def require_matplotlib() -> Any:
    """Import matplotlib (Agg backend) or raise :class:`MissingExtraError` naming the extra."""
    try:
        import matplotlib
    except ImportError:
        raise MissingExtraError("matplotlib", "plots", "plotting") from None
    matplotlib.use("Agg", force=False)
    return matplotlib


def require_pillow() -> Any:
    """Import Pillow's ``Image`` module or raise :class:`MissingExtraError` naming the extra."""
    try:
        from PIL import Image
    except ImportError:
        raise MissingExtraError("pillow", "plots", "animations") from None
    return Image


def new_figure(width_in: float, height_in: float, dpi: float) -> Figure:
    """An empty figure of ``width_in`` x ``height_in`` inches at ``dpi``, with an Agg canvas."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(figure)
    return figure


def integer_ticks() -> Any:
    """A tick locator on whole numbers only (pose indices: no "2.5")."""
    require_matplotlib()
    from matplotlib.ticker import MaxNLocator

    return MaxNLocator(integer=True)


def png_bytes(figure: Figure) -> bytes:
    """The figure as PNG bytes, at the figure's own dpi and size (no tight bounding box).

    Keeping the figure's size and dpi means a point's pixel position in the file is exactly
    what ``ax.transData`` gives (with y measured from the bottom).
    """
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=figure.dpi, metadata={"Software": None})
    return buffer.getvalue()


def write_picture(folder: str | os.PathLike[str], name: str, data: bytes) -> Path:
    """Write the picture ``data`` as ``folder/name``, atomically; returns its path."""
    target = Path(folder) / name
    write_bytes_atomic(target, data)
    return target


def pixel_mapper(figure: Figure, ax: Any) -> Callable[[Any], Any]:
    """A function mapping data points ``(..., 2)`` to pixels ``(..., 2)`` of :func:`png_bytes`.

    The figure is drawn once (so the axes' limits and aspect are final); pixel coordinates are
    ``(column, row)`` with rows counted from the top, as image libraries index them.
    """
    import numpy as np

    figure.canvas.draw()
    transform = ax.transData.frozen()
    height = figure.get_figheight() * figure.dpi

    def to_pixel(points: Any) -> Any:
        array = np.asarray(points, dtype=float)
        flat = transform.transform(array.reshape(-1, 2))
        flat[:, 1] = height - flat[:, 1]
        return flat.reshape(array.shape)

    return to_pixel
