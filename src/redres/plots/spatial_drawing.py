"""How the URDF kind is drawn: its geometry, ``arm.png`` and ``motion.gif`` in 3-D.

Named by the URDF kind's registration (:mod:`redres.spatial.kind`), so :mod:`redres.plots`
never tests a scenario's type.
"""

from redres.plots.data import spatial_geometry as geometry
from redres.plots.spatial_arm import write_spatial_arm_plot as write_arm_plot
from redres.plots.spatial_arm import write_spatial_motion_gif as write_motion_gif

__all__ = ["geometry", "write_arm_plot", "write_motion_gif"]
