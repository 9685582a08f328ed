"""A scenario: the robot, the path, the obstacles, the tolerances and the solver settings.

A :class:`Scenario` is plain data as read from a file, with angles converted to radians. The
numerical core turns it into a :class:`~redres.problem.Problem`; the independent verifier in
:mod:`redres.verify` reads it directly and shares nothing else with the solvers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from redres.obstacles import CircleObstacle
from redres.robots.base import FloatArray
from redres.timing_spec import TimingSpec

Norm = Literal[1, 2, "inf"]


@dataclass(frozen=True)
class RobotSpec:
    """A planar arm: link lengths [m], base [m], initial joints [rad], optional limits [rad]."""

    link_lengths: tuple[float, ...]
    base: tuple[float, float]
    initial_joints: tuple[float, ...]
    joint_limits: tuple[tuple[float, float], ...] | None = None
    kind: Literal["planar"] = "planar"

    @property
    def n_joints(self) -> int:
        return len(self.link_lengths)


@dataclass(frozen=True)
class ToleranceSpec:
    """Pose tolerance: per-axis position [m] and orientation [rad]."""

    position: float
    orientation: float


@dataclass(frozen=True)
class ClearanceSpec:
    """Minimum distance d0 [m] from obstacles' surfaces, for control points and whole links.

    Attributes:
        min_distance: d0 [m].
        control_points: ``(link, fraction)`` pairs, links numbered from 1.
        links: links (numbered from 1) whose whole segment must keep d0.
    """

    min_distance: float
    control_points: tuple[tuple[int, float], ...] = ()
    links: tuple[int, ...] = ()


@dataclass(frozen=True)
class SolverSpec:
    """Method name, step norm, per-step search box [rad] and method options."""

    method: str = "pattern_search"
    norm: Norm = 1
    step_bounds: tuple[float, ...] | None = None
    options: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs; ``targets`` holds poses 1..N as rows ``(x [m], y [m], phi [rad])``.

    Built by :func:`redres.scenario_file.load_scenario`.
    """

    name: str
    robot: RobotSpec
    targets: FloatArray
    tolerance: ToleranceSpec
    obstacles: tuple[CircleObstacle, ...]
    clearance: ClearanceSpec
    solver: SolverSpec
    seed: int = 0
    source: str = ""
    text: str = field(default="", repr=False)
    """The TOML text the scenario was read from (written next to the results)."""
    poses_file: str | None = None
    """The poses CSV of a ``poses`` path read from a file (absolute path), if any."""
    timing: TimingSpec | None = None
    """The ``[timing]`` limits (present: the run also writes a timed trajectory)."""

    @property
    def n_poses(self) -> int:
        return int(self.targets.shape[0])

    def with_solver(self, **changes: Any) -> Scenario:
        """A copy with some solver settings replaced (``method``, ``norm``, ...)."""
        solver = SolverSpec(**{**self.solver.__dict__, **changes})
        return Scenario(**{**self.__dict__, "solver": solver})

    def initial_joints(self) -> FloatArray:
        return np.asarray(self.robot.initial_joints, dtype=float)
