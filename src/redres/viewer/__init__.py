"""``viewer.html``: an interactive 3-D replay of a result folder or a compare folder.

One self-contained file (inline CSS, inline WebGL script, the scene as inline JSON) that opens
offline in any browser with WebGL and makes no request: the robot at a pose chosen with a
slider or played in turn, the obstacles with their d0 shells, the desired path and the tool's
path, toggles for the collision geometry (or the control points) and the clearance shells, and
for a compare folder one run per method to switch between. Only numpy and scipy are needed:
the page draws its shapes itself from a few numbers each (:mod:`redres.viewer.scene`).

Example::

    from redres.viewer import write_viewer
    write_viewer("results/paper-circle-pattern_search")
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import TYPE_CHECKING

from redres.results.atomic import write_text_atomic
from redres.viewer.decimate import MAX_PAGE_BYTES, fit_scene
from redres.viewer.page import scene_json, viewer_page
from redres.viewer.scene import build_scene

if TYPE_CHECKING:
    from redres.plots.data import RunGeometry

VIEWER = "viewer.html"
"""The file name of the replay in a result or compare folder."""


def viewer_html(
    folder: str | os.PathLike[str],
    geo: RunGeometry | None = None,
    *,
    whole_meshes: bool = False,
    max_bytes: int = MAX_PAGE_BYTES,
) -> str:
    """The page of a result folder (one run) or a compare folder (every method's run).

    Args:
        folder: the folder.
        geo: the run of a result folder, when the caller has it already (saves reading it).
        whole_meshes: keep every mesh as the files have it (the page may be megabytes).
        max_bytes: otherwise the meshes are decimated until the page fits this
            (:mod:`redres.viewer.decimate`; a page without meshes to shrink may stay above).
    """
    from redres.plots.data import load_geometry
    from redres.results.folders import folder_kind

    path = Path(folder)
    if geo is None and folder_kind(path) == "compare":
        from redres.plots.compare_plot import method_folders

        runs = [
            (f.name, dataclasses.replace(load_geometry(f), method=f.name))
            for f in method_folders(path)
        ]
    else:
        geo = load_geometry(path) if geo is None else geo
        runs = [(geo.method or "run", geo)]
    scene = build_scene(runs)
    page = viewer_page(scene)
    if whole_meshes or len(page.encode("utf-8")) <= max_bytes:
        return page
    overhead = len(page.encode("utf-8")) - len(scene_json(scene))
    return viewer_page(fit_scene(scene, max_bytes, overhead))


def write_viewer(
    folder: str | os.PathLike[str], geo: RunGeometry | None = None, *, whole_meshes: bool = False
) -> Path:
    """Write ``viewer.html`` into ``folder`` (a result or compare folder); returns its path.

    The meshes are decimated to keep the page under :data:`MAX_PAGE_BYTES` unless
    ``whole_meshes`` (:func:`viewer_html`)."""
    target = Path(folder) / VIEWER
    write_text_atomic(target, viewer_html(folder, geo, whole_meshes=whole_meshes))
    return target


__all__ = ["MAX_PAGE_BYTES", "VIEWER", "viewer_html", "write_viewer"]
