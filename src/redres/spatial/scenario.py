"""A spatial scenario: a URDF arm, 3-D poses, 3-D obstacles, link capsules and tolerances.

:class:`SpatialScenario` extends :class:`~redres.scenario.Scenario`, so the runner, the CLI
and the result files handle it like a planar one; code that needs the planar specifics checks
``isinstance(scenario, SpatialScenario)`` first (the runner dispatches to
:mod:`redres.spatial.verify` and :mod:`redres.spatial.problem` that way).

Targets are rows ``(x, y, z, qw, qx, qy, qz)``: position [m] and unit quaternion, poses 1..N.
"""

from __future__ import annotations

from dataclasses import dataclass

from redres.scenario import ClearanceSpec, Scenario, ToleranceSpec
from redres.spatial.obstacles import Obstacle


@dataclass(frozen=True)
class UrdfRobotSpec:
    """A serial chain of a URDF file.

    Attributes:
        urdf_path: absolute path of the URDF file.
        base_link, tip_link: the chain's ends.
        initial_joints: configuration before pose 1 [rad] or [m] for prismatic joints.
        joint_names: the chain's moving joints, base to tip.
        joint_limits: limits from the file ``[lower, upper]`` per joint (±inf if unlimited).
        source_key: how the file names the URDF: ``file = ...`` (relative to the scenario) or
            ``package = ...``; with the value, for copies of the scenario.
        tool: a tool on the tip link ``(x, y, z, roll, pitch, yaw)`` [m, rad]
            (:mod:`redres.spatial.tool`); empty: none.
    """

    urdf_path: str
    base_link: str
    tip_link: str
    initial_joints: tuple[float, ...]
    joint_names: tuple[str, ...]
    joint_limits: tuple[tuple[float, float], ...] | None
    source_key: tuple[str, str] = ("file", "")
    kind: str = "urdf"
    tool: tuple[float, ...] = ()

    @property
    def n_joints(self) -> int:
        return len(self.initial_joints)


@dataclass(frozen=True)
class SpatialToleranceSpec(ToleranceSpec):
    """Pose tolerance: position distance ‖p - p_d‖ [m] and orientation angle [rad].

    With ``free_axis`` the rotation about the tool z-axis is free and the orientation error is
    the angle between the actual and the desired tool z-axes.
    """

    free_axis: bool = False


@dataclass(frozen=True)
class CapsuleSpec:
    """A capsule fixed on frame ``link`` (1..n, 0 the base): segment ``start``–``end`` [m] in
    that frame, ``radius`` [m]."""

    link: int
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float


@dataclass(frozen=True)
class SpatialClearanceSpec(ClearanceSpec):
    """d0 [m] from obstacles' surfaces for control points, link capsules and extra capsules.

    Attributes:
        link_radii: radius [m] per link 1..n of the capsule around its default segment (from
            its joint to the next joint or the tip); empty means no link capsules.
        capsules: extra capsules with explicit ends in their link frames.
    """

    link_radii: tuple[float, ...] = ()
    capsules: tuple[CapsuleSpec, ...] = ()


@dataclass(frozen=True)
class SpatialScenario(Scenario):
    """A scenario for a spatial URDF arm (see the module docstring)."""

    # The planar base types these two fields as a planar arm and circles; a spatial scenario
    # carries a URDF chain and 3-D obstacles instead (the runner dispatches on the class).
    robot: UrdfRobotSpec  # type: ignore[assignment]
    obstacles: tuple[Obstacle, ...]  # type: ignore[assignment]
    tolerance: SpatialToleranceSpec
    clearance: SpatialClearanceSpec
