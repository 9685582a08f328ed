"""Spatial serial arms from URDF files, 3-D obstacles and spatial pose tasks."""
