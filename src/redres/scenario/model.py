"""A scenario: the robot, the path, the obstacles, the tolerances and the solver settings.

A :class:`Scenario` is plain data as read from a file, with angles converted to radians. Each
robot kind (:mod:`redres.core.kinds`) has its own: :class:`redres.planar.scenario.PlanarScenario`
and :class:`redres.spatial.scenario.SpatialScenario`, siblings over this base, which holds what
every kind shares (the path's targets, the solver table, the seed, the file's text). The kind
turns it into a :class:`~redres.core.problem.Problem`; its independent verifier reads it directly
and shares nothing else with the solvers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from redres.core.problem import Norm
from redres.core.robot import FloatArray
from redres.scenario.timing_spec import TimingSpec


@dataclass(frozen=True)
class InputFile:
    """A file the scenario names: its table and key, the value as written, where it was read.

    ``table`` is a dotted path into the parsed scenario (``robot``, ``obstacles.2``); the empty
    table names a file the scenario does not name itself, copied under its ``written`` name.
    ``meshes`` are files the input names in turn (a URDF's ``<mesh filename>``, as written and
    where found): they are copied too and ``relink`` gives the input's bytes naming the copies
    (``{as written: path relative to the input's copy}``). ``clear`` are keys of the same table
    emptied in the copy (``package_dirs``, once every mesh is local).
    """

    table: str
    written: str
    source: Path
    key: str = "file"
    meshes: tuple[tuple[str, Path], ...] = ()
    relink: Callable[[bytes, dict[str, str]], bytes] | None = None
    clear: tuple[str, ...] = ()


class RobotDescription(Protocol):
    """What every kind's robot table provides (planar link lengths, a URDF chain, ...)."""

    @property
    def kind(self) -> str:
        """The robot kind's name (:mod:`redres.core.kinds`)."""
        ...

    @property
    def n_joints(self) -> int: ...

    @property
    def initial_joints(self) -> tuple[float, ...]:
        """Configuration before pose 1 [rad] (or [m] for prismatic joints)."""
        ...

    @property
    def joint_limits(self) -> tuple[tuple[float, float], ...] | None:
        """``[lower, upper]`` per joint [rad] (±inf where unlimited), or ``None``."""
        ...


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
    """Method name, step norm, per-step search box [rad], step limit [rad] and method options.

    ``step_bounds`` (``step_bounds_deg``) is a search box the methods that impose it use;
    ``max_step`` (``max_step_deg``) is a constraint of the problem every method keeps and
    every verifier checks (continuous joints' steps mod 2π). ``check_reachability``: a run
    first checks that every pose is reachable ignoring obstacles
    (:mod:`redres.scenario.reachability`) and stops before the solve if one is not.
    """

    method: str = "pattern_search"
    norm: Norm = 1
    step_bounds: tuple[float, ...] | None = None
    options: dict[str, Any] = field(default_factory=dict)
    max_step: tuple[float, ...] | None = None
    check_reachability: bool = True

    def max_step_array(self) -> np.ndarray | None:
        """:attr:`max_step` as an array ``(n,)`` [rad], or ``None``."""
        return None if self.max_step is None else np.array(self.max_step, dtype=float)


StartKind = Literal["given", "ik", "free"]
"""Where a scenario's start came from: numbers in the file (``"given"``); ``initial_joints =
"ik"``, the IK of pose 1 taken as a start before it; or a free start (``"free"`` or no
``initial_joints``): the solution's own configuration at pose 1, so the trajectory's first row
is pose 1's configuration and the total counts the steps between poses 1..N only. Both
``"ik"`` and ``"free"`` are solved at load time (:func:`redres.scenario.start.resolve_ik_start`)."""


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs; ``targets`` holds poses 1..N, one row each, in the kind's pose
    layout (planar: ``(x [m], y [m], phi [rad])``).

    Built by :func:`redres.scenario.file.load_scenario`.
    """

    name: str
    robot: RobotDescription
    targets: FloatArray
    tolerance: ToleranceSpec
    obstacles: tuple[object, ...]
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
    start: StartKind = "given"
    """Where ``robot.initial_joints`` came from (:data:`StartKind`)."""
    seam: tuple[int, int] | None = None
    """The path's own poses ``(first, last)``, 1-based, when ``[path] approach`` or
    ``retract`` added poses before or after them (``None``: every pose); ``tool_speed`` holds
    its speed from the first to the last."""

    @property
    def n_poses(self) -> int:
        return int(self.targets.shape[0])

    def with_solver(self, **changes: Any) -> Scenario:
        """A copy with some solver settings replaced (``method``, ``norm``, ...)."""
        return dataclasses.replace(self, solver=dataclasses.replace(self.solver, **changes))

    def initial_joints(self) -> FloatArray:
        return np.asarray(self.robot.initial_joints, dtype=float)

    @property
    def kind(self) -> str:
        """The robot kind's name (:mod:`redres.core.kinds`)."""
        return self.robot.kind
