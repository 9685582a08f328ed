"""What the pictures show, computed from a trajectory and its scenario alone.

A :class:`RunGeometry` holds the forward kinematics of every configuration (eq. 9: absolute
link angles are cumulative sums of the joint angles), the control points (joint ``link - 1``
plus ``fraction`` of the way to joint ``link``, links numbered from 1), the clearances and the
pose errors. It is built with the numerical core (:func:`redres.build_problem`); the core never
imports this package.
"""

from __future__ import annotations

import functools
import importlib
import math
import os
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from redres.core.kinds import kind_of
from redres.core.problem import Problem
from redres.core.robot import FloatArray
from redres.errors import RedresError
from redres.planar.problem import PlanarProblem, build_planar_problem
from redres.planar.scenario import PlanarScenario
from redres.scenario.model import Scenario

TIGHT_MARGIN_M = 1e-3
"""A pose is "tight" when its smallest clearance is within this of d0 [m]."""


@dataclass(frozen=True)
class ClearanceGroup:
    """Clearance rows that share one d0: ``label`` (``"to obstacles"``, ``"between links"``),
    ``d0`` [m] and ``clearance`` ``(k + 1,)`` their smallest value per pose [m]."""

    label: str
    d0: float
    clearance: FloatArray = field(repr=False)


@dataclass(frozen=True)
class RunGeometry:
    """A trajectory with everything the pictures need.

    Attributes:
        scenario: the scenario the trajectory solves.
        trajectory: ``(k + 1, n)`` joints [rad]; row 0 the initial joints, row i pose i.
        method: method name (from the summary, or ``""``).
        summary: the run's ``summary.json`` (may be empty).
        joints: ``(k + 1, n + 1, 2)`` base, joint and tool-tip positions [m].
        control_points: ``(k + 1, c, 2)`` control point positions [m].
        clearance: ``(k + 1,)`` smallest clearance of control points and links [m]
            (``inf`` when nothing is checked).
        point_clearance: ``(k + 1, c)`` clearance of each control point from its nearest
            obstacle [m].
        errors: ``(k, 3)`` |dx| [m], |dy| [m], |wrapped dphi| [rad] of poses 1..k.

    For a spatial arm ``joints`` is ``(k + 1, n + 2, 3)`` (frames 0..n+1), ``control_points``
    ``(k + 1, c, 3)`` and ``errors`` ``(k, 2)``: distance [m] and angle [rad] (see
    ``_spatial_geometry``).
    """

    scenario: Scenario
    trajectory: FloatArray
    method: str
    summary: dict[str, Any]
    joints: FloatArray = field(repr=False)
    control_points: FloatArray = field(repr=False)
    clearance: FloatArray = field(repr=False)
    point_clearance: FloatArray = field(repr=False)
    errors: FloatArray = field(repr=False)
    clearance_groups: tuple[ClearanceGroup, ...] = field(default=(), repr=False)
    """Pairs with their own d0 (a spatial arm's self-collision pairs beside its obstacle
    pairs): each group's smallest clearance per pose against its d0; empty when every
    clearance row has the scenario's d0."""
    weld_errors: FloatArray | None = field(default=None, repr=False)
    """A welder's tolerance: ``(k, w)`` |travel|, |work| (and |twist|) angles [rad] of poses
    1..k, which replace the orientation angle's check; ``None`` otherwise."""

    def weld_limits(self) -> tuple[float, ...]:
        """The limits [rad] of :attr:`weld_errors`' columns (travel, work, twist)."""
        tol = self.scenario.tolerance
        names = ("travel_angle", "work_angle", "twist_angle")
        limits = [getattr(tol, name, None) for name in names]
        return tuple(float(v) for v in limits if v is not None)

    @functools.cached_property
    def link_clearance(self) -> FloatArray | None:
        """``(k + 1,)`` smallest clearance of the whole links of a planar arm [m], whatever the
        run constrained (:func:`redres.planar.clearance_report.whole_link_clearance`); ``None``
        for a spatial arm or without obstacles."""
        if self.joints.shape[-1] != 2 or not self.scenario.obstacles:
            return None
        from redres.planar.clearance_report import whole_link_clearance

        return whole_link_clearance(self.joints, cast(PlanarScenario, self.scenario).obstacles)

    @property
    def points_only(self) -> bool:
        """A planar run that keeps d0 at control points only (no whole link is constrained)."""
        clearance = self.scenario.clearance
        return self.joints.shape[-1] == 2 and bool(clearance.control_points) and not clearance.links

    @property
    def n_solved(self) -> int:
        """Number k of poses in the trajectory (rows after the initial one)."""
        return int(self.trajectory.shape[0] - 1)

    @property
    def d0(self) -> float:
        """Clearance d0 [m]."""
        return self.scenario.clearance.min_distance

    @property
    def total_l1(self) -> float:
        r""":math:`\sum_i \sum_j |\Delta q_{ij}|` [rad]."""
        return float(np.sum(np.abs(np.diff(self.trajectory, axis=0))))

    def unmet(self) -> FloatArray:
        """``(k,)`` bool: pose i + 1 misses its tolerance or d0 (by more than 1e-9)."""
        tol = self.scenario.tolerance
        limits = np.array([tol.position, tol.position, tol.orientation])
        if self.errors.shape[-1] == 2:  # a spatial arm: distance [m] and angle [rad]
            limits = np.array([tol.position, tol.orientation])
        bad_pose = np.any(self.errors > limits + 1e-9, axis=-1)
        if self.weld_errors is not None:  # the welder's angles replace the orientation angle
            angles = np.any(self.weld_errors > np.array(self.weld_limits()) + 1e-9, axis=-1)
            bad_pose = (self.errors[:, 0] > tol.position + 1e-9) | angles
        bad_clearance = self.clearance_margin()[1:] < -1e-9
        return np.asarray(bad_pose | bad_clearance)

    def clearance_margin(self) -> FloatArray:
        """``(k + 1,)`` smallest clearance above its own d0 per pose [m] (each group of
        :attr:`clearance_groups` against its d0, else ``clearance - d0``)."""
        if not self.clearance_groups:
            return np.asarray(self.clearance - self.d0, dtype=float)
        margins = [group.clearance - group.d0 for group in self.clearance_groups]
        return np.asarray(np.min(margins, axis=0), dtype=float)

    def tightest_pose(self) -> int | None:
        """Pose index (1..k) with the smallest clearance, or ``None`` if nothing is checked."""
        if self.n_solved == 0 or not np.isfinite(self.clearance[1:]).any():
            return None
        if self.clearance_groups:  # the pose nearest to (or deepest past) its own d0
            return int(np.argmin(self.clearance_margin()[1:])) + 1
        return int(np.argmin(self.clearance[1:])) + 1

    def tight_poses(self, margin_m: float = TIGHT_MARGIN_M) -> NDArray[np.intp]:
        """Pose indices (1..k) whose smallest clearance is within ``margin_m`` [m] of d0."""
        if not self.scenario.obstacles:
            return np.zeros(0, dtype=int)
        return np.flatnonzero(self.clearance_margin()[1:] < margin_m) + 1

    def title(self) -> str:
        """``scenario - method: k/N poses, sum|dq| = ... rad``."""
        method = f" - {self.method}" if self.method else ""
        return (
            f"{self.scenario.name}{method}: {self.n_solved}/{self.scenario.n_poses} poses, "
            f"\u03a3|\u0394q| = {self.total_l1:.3f} rad"
        )


def geometry(
    scenario: Scenario, trajectory: FloatArray, summary: dict[str, Any] | None = None
) -> RunGeometry:
    """Compute a :class:`RunGeometry` for ``trajectory`` ``(k + 1, n)`` [rad]."""
    traj = np.asarray(trajectory, dtype=float)
    if traj.ndim != 2 or traj.shape[0] < 1 or traj.shape[1] != scenario.robot.n_joints:
        raise RedresError(
            f"trajectory of shape {traj.shape} does not fit the "
            f"{scenario.robot.n_joints}-joint robot of scenario {scenario.name!r}"
        )
    drawing = importlib.import_module(kind_of(scenario).drawing)
    built: RunGeometry = drawing.geometry(scenario, traj, dict(summary or {}))
    return built


def planar_geometry(
    scenario: PlanarScenario, traj: FloatArray, summary: dict[str, Any]
) -> RunGeometry:
    """A planar arm's geometry: joints ``(k + 1, n + 1, 2)``, control points, clearances and
    per-axis pose errors."""
    problem = build_planar_problem(scenario)
    joints = problem.robot.joint_positions(traj)
    if joints.shape[-1] != 2:
        raise RedresError("the pictures draw planar arms only")
    k = traj.shape[0] - 1
    errors = (
        problem.pose_errors(traj[1:], problem.targets[:k])
        if k > 0
        else np.zeros((0, problem.targets.shape[1]))
    )
    return RunGeometry(
        scenario=scenario,
        trajectory=traj,
        method=str(summary.get("method", "")),
        summary=summary,
        joints=joints,
        control_points=problem.robot.control_points(traj, problem.control_points),
        clearance=_min_clearance(problem, traj),
        point_clearance=_point_clearance(problem, traj),
        errors=errors,
    )


def spatial_geometry(scenario: Any, traj: FloatArray, summary: dict[str, Any]) -> RunGeometry:
    """A spatial arm's geometry: ``joints`` are the origins of frames 0..n+1 ``(k+1, n+2, 3)``
    (base, every joint, tool tip), ``errors`` ``(k, 2)`` the position distance [m] and the
    orientation angle [rad], control points and their clearances those the scenario names."""
    from redres.spatial.problem import build_spatial_problem

    problem = build_spatial_problem(scenario)
    k = traj.shape[0] - 1
    points = scenario.clearance.control_points
    n_points, n_obstacles = len(points), len(scenario.obstacles)
    values = problem.clearances(traj)
    if n_points and n_obstacles:  # the control points are the last capsules
        last = values[:, -n_points * n_obstacles :].reshape(-1, n_points, n_obstacles)
        point_clearance = np.min(last, axis=-1)
    else:
        point_clearance = np.zeros((traj.shape[0], 0))
    return RunGeometry(
        scenario=scenario,
        trajectory=traj,
        method=str(summary.get("method", "")),
        summary=summary,
        joints=problem.spatial_chain.frames(traj)[1],
        control_points=problem.spatial_chain.control_points(traj, np.array(points).reshape(-1, 2)),
        clearance=_min_clearance(problem, traj),
        point_clearance=point_clearance,
        errors=problem.task_errors(traj[1:], problem.targets[:k]) if k else np.zeros((0, 2)),
        clearance_groups=clearance_groups(scenario, problem, values),
        weld_errors=(
            None
            if problem.weld is None
            else problem.weld_errors(traj[1:], problem.targets[:k])
            if k
            else np.zeros((0, problem.weld.limits.size))
        ),
    )


def clearance_groups(scenario: Any, problem: Any, values: FloatArray) -> tuple[ClearanceGroup, ...]:
    """The rows of ``values`` ``(k + 1, pairs)`` grouped by their own d0, when they differ."""
    floors = np.broadcast_to(np.asarray(problem.clearance_floors, dtype=float), values.shape[1:])
    if values.shape[-1] == 0 or np.unique(floors).size < 2:
        return ()
    pair_set = scenario.clearance.collision
    with_obstacle = [pair.with_obstacle for pair in pair_set.pairs]
    if len(with_obstacle) != floors.size:
        with_obstacle = [True] * floors.size  # rows the pair set does not describe
    groups = []
    for d0 in np.unique(floors):
        rows = np.flatnonzero(floors == d0)
        kinds = {with_obstacle[r] for r in rows}
        label = {frozenset({True}): "to obstacles", frozenset({False}): "between links"}.get(
            frozenset(kinds), f"pairs with d0 {d0 * 1e3:g} mm"
        )
        groups.append(ClearanceGroup(label, float(d0), np.min(values[:, rows], axis=-1)))
    return tuple(groups)


def _min_clearance(problem: Problem, traj: FloatArray) -> FloatArray:
    values = problem.clearances(traj)
    if values.shape[-1] == 0:
        return np.full(traj.shape[0], math.inf)
    return np.asarray(np.min(values, axis=-1), dtype=float)


def _point_clearance(problem: PlanarProblem, traj: FloatArray) -> FloatArray:
    """Clearance of each control point from its nearest obstacle, ``(k + 1, c)`` [m]."""
    n_points = problem.control_points.shape[0]
    n_obstacles = len(problem.obstacles)
    if n_points == 0 or n_obstacles == 0:
        return np.zeros((traj.shape[0], 0))
    values = problem.clearances(traj)[:, : n_points * n_obstacles]
    return np.asarray(np.min(values.reshape(-1, n_points, n_obstacles), axis=-1), dtype=float)


def load_geometry(folder: str | os.PathLike[str], default_method: str = "") -> RunGeometry:
    """Read a result folder (``scenario.toml``, ``trajectory.csv``, optional ``summary.json``).

    Args:
        folder: the result folder.
        default_method: method name to show when the folder has no summary naming one.
    """
    from redres.results.folder import ResultFolder

    scenario, trajectory, summary = ResultFolder(folder).read()
    if not summary.get("method") and default_method:
        summary["method"] = default_method
    return geometry(scenario, trajectory, summary)


def drawn_poses(n_solved: int, max_drawn: int = 24) -> list[int]:
    """Every k-th pose index 0..n_solved, k chosen so at most ``max_drawn + 1`` are drawn.

    The first (initial) and the last configuration are always included.
    """
    stride = max(1, math.ceil(n_solved / max_drawn))
    indices = list(range(0, n_solved + 1, stride))
    if indices[-1] != n_solved:
        indices.append(n_solved)
    return indices


def every_kth_label(stride: int, what: str = "arm") -> str:
    """Legend text for ``what`` drawn at every ``stride``-th pose: "arm every 5th pose"."""
    if stride <= 1:
        return f"{what} at every pose"
    suffix = (
        "th" if stride % 100 in (11, 12, 13) else {1: "st", 2: "nd", 3: "rd"}.get(stride % 10, "th")
    )
    return f"{what} every {stride}{suffix} pose"


def runs_of(indices: NDArray[np.intp]) -> list[tuple[int, int]]:
    """Contiguous runs ``(first, last)`` of sorted integer indices."""
    runs: list[tuple[int, int]] = []
    for i in (int(v) for v in indices):
        if runs and i == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], i)
        else:
            runs.append((i, i))
    return runs
