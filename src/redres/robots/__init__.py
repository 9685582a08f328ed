"""Robot models: the :class:`Robot` interface and its implementations."""

from redres.robots.base import Robot
from redres.robots.planar import PlanarRobot

__all__ = ["PlanarRobot", "Robot"]
