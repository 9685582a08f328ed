"""A spatial scenario: a URDF arm, 3-D poses, 3-D obstacles, link capsules and tolerances.

:class:`SpatialScenario` is the URDF kind's sibling of the planar scenario over
:class:`~redres.scenario.model.Scenario`, so the runner, the CLI and the result files handle it like
a planar one; what differs (problem, verifier, file copies, drawing) is reached through the
kind registry (:mod:`redres.core.kinds`).

Targets are rows ``(x, y, z, qw, qx, qy, qz)``: position [m] and unit quaternion, poses 1..N.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from redres.scenario.model import ClearanceSpec, Scenario, ToleranceSpec
from redres.spatial.collision_pairs import PairSet
from redres.spatial.obstacles import Obstacle

if TYPE_CHECKING:
    from redres.spatial.tool_bodies import ToolBody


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
        package_dirs: folders where ``package://`` mesh URIs are looked up (absolute).
        srdf: SRDF file whose ``<disable_collisions>`` pairs self-collision skips ("" none).
        tool: a tool on the tip link ``(x, y, z, roll, pitch, yaw)`` [m, rad]
            (:mod:`redres.spatial.tool`); empty: none.
        home: ``[robot] home`` [rad]: the timed output starts and ends there
            (:mod:`redres.timing.home`); empty: none.
    """

    urdf_path: str
    base_link: str
    tip_link: str
    initial_joints: tuple[float, ...]
    joint_names: tuple[str, ...]
    joint_limits: tuple[tuple[float, float], ...] | None
    source_key: tuple[str, str] = ("file", "")
    kind: str = "urdf"
    package_dirs: tuple[str, ...] = ()
    srdf: str = ""
    tool: tuple[float, ...] = ()
    home: tuple[float, ...] = ()

    @property
    def n_joints(self) -> int:
        return len(self.initial_joints)


@dataclass(frozen=True)
class SpatialToleranceSpec(ToleranceSpec):
    r"""Pose tolerance: position distance ‖p - p_d‖ [m] and orientation angle [rad].

    With ``free_axis`` the rotation about the tool z-axis is free and the orientation error is
    the angle between the actual and the desired tool z-axes.

    With ``travel_angle`` and ``work_angle`` (both or neither) the cone is replaced by the
    welder's two angles (:mod:`redres.spatial.weld_angles`): :math:`|\alpha| \le` travel,
    :math:`|\beta| \le` work, and, without ``free_axis``, the twist about the torch axis
    :math:`|\gamma| \le` ``twist_angle`` (``orientation_deg`` in the file). ``orientation`` is
    then the largest cone (or rotation ball) inside that tolerance, for what bounds one angle.
    """

    free_axis: bool = False
    travel_angle: float | None = None  # [rad]
    work_angle: float | None = None  # [rad]
    twist_angle: float | None = None  # [rad], with weld angles and no free axis

    @property
    def weld_angles(self) -> bool:
        """Whether the travel and work angles replace the cone."""
        return self.travel_angle is not None


@dataclass(frozen=True)
class CapsuleSpec:
    """A capsule fixed on frame ``link`` (1..n, 0 the base): segment ``start``–``end`` [m] in
    that frame, ``radius`` [m]; ``name`` for the capsule of a tool body
    (:func:`redres.spatial.tool_bodies.body_capsules`), "" otherwise, and ``shift`` [m] the
    body's d0 minus the scenario's, by which that capsule's radius was grown."""

    link: int
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float
    name: str = ""
    shift: float = 0.0


@dataclass(frozen=True)
class SpatialClearanceSpec(ClearanceSpec):
    """d0 [m] from obstacles' surfaces for control points, link capsules and extra capsules.

    Attributes:
        link_radii: radius [m] per link 1..n of the capsule around its default segment (from
            its joint to the next joint or the tip); empty means no link capsules.
        capsules: extra capsules with explicit ends in their link frames.
        geometry: ``"capsules"`` (the above) or ``"collision"`` (the URDF's ``<collision>``
            elements, :mod:`redres.spatial.collision_model`).
        mesh_as: ``"convex_hull"`` or ``"mesh"`` (exact triangles) for collision meshes.
        self_collision: check link pairs too (collision geometry only).
        self_min_distance: d0 of link pairs [m].
        broad_phase_margin: pairs whose bounding balls are d0 + this apart [m] skip the exact
            distance (their clearance is the balls' gap, a lower bound).
        ignore_pairs: ``(link or element, obstacle or link)`` names never checked.
        collision: the elements and pairs, resolved at load time (collision geometry only).
        tool_bodies: the ``[[tool.bodies]]`` (:mod:`redres.spatial.tool_bodies`).
    """

    link_radii: tuple[float, ...] = ()
    capsules: tuple[CapsuleSpec, ...] = ()
    geometry: str = "capsules"
    mesh_as: str = "convex_hull"
    self_collision: bool = False
    self_min_distance: float = 0.0
    broad_phase_margin: float = 0.05
    ignore_pairs: tuple[tuple[str, str], ...] = ()
    collision: PairSet | None = None
    tool_bodies: tuple[ToolBody, ...] = ()


@dataclass(frozen=True)
class SpatialScenario(Scenario):
    """A scenario for a spatial URDF arm (see the module docstring)."""

    robot: UrdfRobotSpec
    obstacles: tuple[Obstacle, ...]
    tolerance: SpatialToleranceSpec
    clearance: SpatialClearanceSpec
    data_files: tuple[tuple[str, str], ...] = ()
    """Files the scenario names below its own folder (mesh obstacles, SRDF, collision meshes):
    ``(path relative to the scenario file, absolute path)``, copied with the scenario."""
