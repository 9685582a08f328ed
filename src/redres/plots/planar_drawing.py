"""How the planar kind is drawn: its geometry, ``arm.png`` and ``motion.gif`` in the plane.

Named by the planar kind's registration (:mod:`redres.planar.kind`), so :mod:`redres.plots`
never tests a scenario's type.
"""

from __future__ import annotations

from typing import Any

from redres.plots.arm import write_arm_plot
from redres.plots.data import RunGeometry
from redres.plots.data import planar_geometry as geometry
from redres.plots.motion import write_motion_gif
from redres.viewer.scene import planar_clearance_kind as clearance_kind
from redres.viewer.scene import planar_frames as viewer_frames
from redres.viewer.scene import planar_parts

IN_THE_PLANE = True
"""The viewer lifts the arm into the plane z = 0 and looks at it from above."""


def viewer_parts(geo: RunGeometry) -> tuple[list[dict[str, Any]], int, list[str]]:
    """The viewer's shapes, the visual meshes it could not read (none) and the obstacles it
    could not draw (none: every planar shape has an outline)."""
    return planar_parts(geo), 0, []


__all__ = [
    "IN_THE_PLANE",
    "clearance_kind",
    "geometry",
    "viewer_frames",
    "viewer_parts",
    "write_arm_plot",
    "write_motion_gif",
]
