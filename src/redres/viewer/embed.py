"""``viewer.html`` inside ``report.html``: the page as the ``srcdoc`` of an ``iframe``.

Embedded as text rather than linked, so the report stays one file that needs nothing beside
it (mailed or archived alone, its replay still works).
"""

from __future__ import annotations

import html
from collections.abc import Iterable
from pathlib import Path

from redres.viewer import VIEWER, write_viewer

CAPTION = (
    "the run in 3-D: drag to turn it, the slider or play to move along the path (the same page "
    "is in the folder, to open on its own)."
)


def _fresh(page: Path, inputs: Iterable[Path]) -> bool:
    """``page`` exists and is no older than any existing file of ``inputs``."""
    if not page.is_file():
        return False
    newest = max((p.stat().st_mtime_ns for p in inputs if p.is_file()), default=0)
    return page.stat().st_mtime_ns >= newest


def viewer_frame(folder: Path, inputs: Iterable[Path]) -> str:
    """The ``<figure>`` holding ``folder``'s replay, written first if missing or older than the
    files it is drawn from (``inputs``); needs no extra."""
    target = folder / VIEWER
    if not _fresh(target, list(inputs)):
        write_viewer(folder)
    page = html.escape(target.read_text(encoding="utf-8"), quote=True)
    return (
        f'<figure><iframe class="viewer" title="{VIEWER}" sandbox="allow-scripts" '
        f'srcdoc="{page}"></iframe><figcaption>{VIEWER}: {html.escape(CAPTION)}'
        "</figcaption></figure>"
    )
