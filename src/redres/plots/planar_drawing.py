"""How the planar kind is drawn: its geometry, ``arm.png`` and ``motion.gif`` in the plane.

Named by the planar kind's registration (:mod:`redres.planar.kind`), so :mod:`redres.plots`
never tests a scenario's type.
"""

from redres.plots.arm import write_arm_plot
from redres.plots.data import planar_geometry as geometry
from redres.plots.motion import write_motion_gif

__all__ = ["geometry", "write_arm_plot", "write_motion_gif"]
