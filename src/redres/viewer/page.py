"""The HTML of ``viewer.html``: inline CSS, the scene as JSON, the WebGL script inline.

Nothing is loaded from elsewhere (no URL of any kind in the page), and nothing depends on the
time or the machine: the same scene gives the same bytes.
"""

from __future__ import annotations

import html
import json
from importlib import resources
from typing import Any

CSS = """
html, body { margin: 0; height: 100%; font-family: system-ui, sans-serif; color: #222; }
body { display: flex; flex-direction: column; }
header { padding: 6px 10px; font-size: 14px; border-bottom: 1px solid #ddd; }
#view { flex: 1; width: 100%; min-height: 240px; display: block; cursor: grab; }
.bar { display: flex; flex-wrap: wrap; gap: 4px 14px; align-items: center; padding: 6px 10px;
       font-size: 13px; border-top: 1px solid #ddd; }
#pose { flex: 1; min-width: 200px; }
#status.bad { color: #b2182b; font-weight: bold; }
.key span { display: inline-block; width: 14px; height: 4px; margin: 0 4px 2px 8px; }
"""

BODY = """
<header><b id="title"></b><br><span id="status"></span></header>
<canvas id="view"></canvas>
<div class="bar">
  <button id="play" type="button">&#9654; play</button>
  <input id="pose" type="range" min="0" max="0" step="1" value="0" aria-label="pose">
  <select id="method" aria-label="method"></select>
</div>
<div class="bar">
  <label><input type="checkbox" data-group="robot" checked> robot</label>
  <label><input type="checkbox" data-group="collision" checked> {collision}</label>
  <label><input type="checkbox" data-group="clearance" checked> d0 shells</label>
  <label><input type="checkbox" data-group="obstacle" checked> obstacles</label>
  <label><input type="checkbox" data-group="paths" checked> paths</label>
  <span class="key"><span style="background:#2166ac"></span>desired path
  <span style="background:#e08214"></span>tool path
  <span style="background:#e0821466;height:10px"></span>d0 shell</span>
  <span>drag: turn, shift-drag: pan, wheel: zoom, double-click: reset</span>
</div>
"""


def viewer_script() -> str:
    """The viewer's JavaScript (``redres/viewer/viewer.js``, shipped with the package)."""
    return (resources.files("redres") / "viewer" / "viewer.js").read_text(encoding="utf-8")


def scene_json(scene: dict[str, Any]) -> str:
    """The scene as compact JSON safe inside ``<script>`` (``<``, ``>``, ``&`` escaped)."""
    text = json.dumps(scene, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def viewer_page(scene: dict[str, Any]) -> str:
    """The whole page of ``scene`` (see :mod:`redres.viewer.scene`)."""
    title = f"redres 3-D replay: {scene['name']}"
    collision = (
        "control points"
        if scene.get("clearance_kind") == "control points"
        else ("collision geometry")
    )
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>"
        f"{BODY.replace('{collision}', collision)}"
        f"<script>window.REDRES_SCENE = {scene_json(scene)};</script>\n"
        f"<script>\n{viewer_script()}</script>\n</body>\n</html>\n"
    )
