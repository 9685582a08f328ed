"""The :class:`Robot` interface every solver works against; each robot kind implements it
(:class:`redres.planar.robot.PlanarRobot`, :class:`redres.spatial.chain.SerialChain`)."""

from redres.robots.base import Robot

__all__ = ["Robot"]
