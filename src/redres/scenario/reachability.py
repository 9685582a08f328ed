r"""Reachability of every pose, checked before the solve, ignoring obstacles.

A pose :math:`x_{d,i}` is *reachable* when some configuration within the joint limits meets it
within the tolerance: :math:`\exists q,\; q_{lo} \le q \le q_{hi},\; e(q, x_{d,i}) \le
\epsilon`, with the problem's task errors and tolerances
(:meth:`~redres.core.problem.Problem.task_errors`: position [m], orientation [rad]).
Clearance is not part of it, so a reachable pose may still be blocked by an obstacle. Per
pose, the check minimises the pose error inside the joint limits with the kind's bounded
numeric IK
(:attr:`redres.core.kinds.RobotKind.pose_ik`: damped least squares clipped into the limits,
:func:`redres.spatial.ik.pose_ik`, :func:`redres.planar.ik.pose_ik`):

0. the poses the kind proves reachable in closed form
   (:attr:`~redres.core.kinds.RobotKind.reachable_poses`; a planar arm without joint limits:
   the wrist point inside the annulus of the first n − 1 links,
   :mod:`redres.planar.reachability`) need nothing more;
1. every other pose at once, each started from the start configuration (``initial_joints``, else
   the middle of the limits): a path's poses lie near each other, so one batch of a few
   Newton steps meets almost every pose;
2. only where that misses: from the previous pose's nearest configuration (a long path may
   have moved far from the start);
3. only where that misses too: from every analytic branch of the pose
   (:attr:`~redres.core.kinds.RobotKind.pose_branches`, EAIK where installed) and
   :data:`FALLBACK_STARTS` seeded starts drawn within the limits
   (:func:`redres.scenario.start.ik_candidates`).

The nearest configuration is the candidate of least normalised error
:math:`\max(e_p/\epsilon_p,\, e_o/\epsilon_o)`. A pose is refused only when none meets it;
what stops the nearest configuration is named: the joints at a limit, or the reach of the arm
(:meth:`~redres.core.problem.Problem.reach_shortfall`, closed form for planar arms: the wrist
point outside the annulus of the first n − 1 links).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from redres.core.kinds import build_problem, kind_of
from redres.core.problem import Problem
from redres.core.robot import FloatArray
from redres.scenario.model import Scenario
from redres.scenario.start import default_seed, ik_candidates

FALLBACK_STARTS = 24
"""Seeded numeric starts of a pose the warm starts miss (besides the analytic branches)."""
AT_LIMIT = 1e-6
"""A joint within this of a limit [rad] (or [m]) is at it: the IK clips onto the limit."""
BATCH = 4096
"""Poses solved in one batch of the numeric IK (bounds its memory on a long path)."""
FALLBACK_GRID = 12
"""Values of the redundant coordinates at which the analytic branches are taken."""


@dataclass(frozen=True)
class PoseReach:
    """How near the nearest configuration found comes to a pose no configuration found meets.

    Attributes:
        pose: the pose, 1-based.
        q: the nearest configuration found [rad], within the joint limits.
        position_error_m, orientation_error_rad: its pose errors as the problem measures them.
        at_limits: names of the joints at a limit in ``q``.
        shortfall_m: how far the target lies outside the arm's reach [m] (0: inside, or not
            known for the kind).
    """

    pose: int
    q: tuple[float, ...]
    position_error_m: float
    orientation_error_rad: float
    at_limits: tuple[str, ...] = ()
    shortfall_m: float = 0.0

    def cause(self) -> str:
        """What stops the nearest configuration from meeting the pose."""
        if self.shortfall_m > 0.0:
            return f"the target is {self.shortfall_m * 1e3:.3f} mm beyond the arm's reach"
        if self.at_limits:
            joints = ", ".join(self.at_limits)
            return f"{joints} at {'its limit' if len(self.at_limits) == 1 else 'their limits'}"
        return "out of the arm's reach in this orientation (no joint at a limit)"

    def describe(self) -> str:
        """``pose 154: nearest 1.08 mm, 0.19° away; panda_joint5 at its limit``."""
        return (
            f"pose {self.pose}: nearest {self.position_error_m * 1e3:.3f} mm, "
            f"{math.degrees(self.orientation_error_rad):.3f}° away; {self.cause()}"
        )

    def as_dict(self) -> dict[str, Any]:
        """For ``summary.json``."""
        return {
            "pose": self.pose,
            "position_error_m": self.position_error_m,
            "orientation_error_deg": math.degrees(self.orientation_error_rad),
            "at_limits": list(self.at_limits),
            "shortfall_m": self.shortfall_m,
            "message": self.describe(),
        }


@dataclass(frozen=True)
class Reachability:
    """The check of every pose: the refused ones, the nearest configurations found, the
    tolerance and the CPU time it took.

    Attributes:
        refused: the poses no configuration found meets, in path order.
        q: the nearest configuration found per pose ``(N, n)`` [rad], NaN for a pose the kind
            proves reachable in closed form.
        errors: their position [m] and orientation [rad] errors ``(N, 2)`` (0 where proven).
        tolerance: position [m] and orientation [rad] tolerances the errors are held to.
        cpu_time_s: CPU time of the check [s].
    """

    refused: tuple[PoseReach, ...]
    q: FloatArray = field(repr=False)
    errors: FloatArray = field(repr=False)
    tolerance: tuple[float, float]
    cpu_time_s: float = 0.0

    @property
    def n_poses(self) -> int:
        return int(self.q.shape[0])

    @property
    def ok(self) -> bool:
        return not self.refused

    def message(self) -> str:
        """One line: how many poses are unreachable, the first of them and the tolerance."""
        refused = self.refused
        if not refused:
            return f"every pose is reachable ignoring obstacles ({self.n_poses} poses)"
        position, orientation = self.tolerance
        others = f" (and {len(refused) - 1} more)" if len(refused) > 1 else ""
        return (
            f"unreachable ignoring obstacles: {refused[0].describe()}{others}; tolerance "
            f"{position * 1e3:g} mm, {math.degrees(orientation):g}°"
        )

    def as_dict(self) -> dict[str, Any]:
        """The ``reachability`` entry of ``summary.json``."""
        return {
            "checked_poses": self.n_poses,
            "unreachable_poses": [p.pose for p in self.refused],
            "unreachable": [p.as_dict() for p in self.refused[:MAX_LISTED]],
            "ignores_obstacles": True,
            "cpu_time_s": self.cpu_time_s,
        }


MAX_LISTED = 100
"""Unreachable poses ``summary.json`` describes one by one (all are numbered)."""


def _task_met(problem: Problem, q: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Task errors ``(B, 2)`` and whether they are within the tolerances and ``q`` inside the
    limits ``(B,)``. The errors and tolerances are the problem's own
    (:meth:`~redres.core.problem.Problem.task_errors`, ``task_tolerances``); no clearance is
    computed (a collision model's would cost more than the rest of the check)."""
    errors = np.atleast_2d(problem.task_errors(q, target))
    met = np.all(errors <= np.array(problem.task_tolerances), axis=-1)
    limits = problem.robot.joint_limits
    if limits is not None:
        met &= np.all((q >= limits[:, 0]) & (q <= limits[:, 1]), axis=-1)
    return np.atleast_2d(errors), np.atleast_1d(met)


def _nearest(problem: Problem, q: FloatArray, target: FloatArray) -> tuple[int, FloatArray, bool]:
    """The row of ``q`` ``(B, n)`` that meets ``target`` or comes nearest, its errors, met."""
    finite = np.all(np.isfinite(q), axis=-1)
    q = np.where(finite[:, None], q, 0.0)
    errors, met = _task_met(problem, q, target)
    tolerances = np.array(problem.task_tolerances, dtype=float)
    score = np.max(errors / tolerances, axis=-1)
    score = np.where(finite, np.where(met, -1.0, score), np.inf)
    best = int(np.argmin(score))
    return best, errors[best], bool(met[best] and finite[best])


def _at_limits(problem: Problem, q: FloatArray) -> tuple[str, ...]:
    limits = problem.robot.joint_limits
    if limits is None:
        return ()
    names = getattr(problem.robot, "joint_names", None)
    near = (np.abs(q - limits[:, 0]) <= AT_LIMIT) | (np.abs(q - limits[:, 1]) <= AT_LIMIT)
    return tuple(
        str(names[j]) if names is not None else f"joint {j + 1}" for j in np.flatnonzero(near)
    )


_MEMORY: dict[tuple[Any, ...], Reachability] = {}


def _key(scenario: Scenario, starts: int) -> tuple[Any, ...]:
    """What a check depends on: the file's text and the values read from it (a caller may
    replace the targets or the robot of a loaded scenario)."""
    targets = np.asarray(scenario.targets, dtype=float)
    return (
        scenario.source,
        scenario.text,
        targets.tobytes(),
        targets.shape,
        repr(scenario.robot),
        repr(scenario.tolerance),
        scenario.seed,
        starts,
    )


def reachability(
    scenario: Scenario, *, problem: Problem | None = None, starts: int = FALLBACK_STARTS
) -> Reachability:
    """:func:`check_reachability`, remembered in the process (``redres compare`` runs one
    scenario with several methods; the check does not depend on the method)."""
    key = _key(scenario, starts)
    found = _MEMORY.get(key)
    if found is None:
        found = check_reachability(scenario, problem=problem, starts=starts)
        if len(_MEMORY) >= 16:
            _MEMORY.clear()
        _MEMORY[key] = found
    return found


def check_reachability(
    scenario: Scenario, *, problem: Problem | None = None, starts: int = FALLBACK_STARTS
) -> Reachability:
    """Check every pose of ``scenario`` (module docstring); seeded with the scenario's seed.

    Args:
        scenario: the scenario (its targets, tolerance and joint limits; obstacles ignored).
        problem: the scenario's problem when the caller has built it (else built here).
        starts: seeded numeric starts at a pose the warm starts miss.
    """
    cpu = time.process_time()
    problem = build_problem(scenario) if problem is None else problem
    kind = kind_of(scenario)
    rng = np.random.default_rng(scenario.seed)
    targets = np.asarray(scenario.targets, dtype=float)
    given = scenario.initial_joints()
    start = given if np.all(np.isfinite(given)) else default_seed(scenario)
    closed_form = kind.reachable_poses(scenario, targets)
    proven: npt.NDArray[np.bool_] = np.zeros(len(targets), dtype=bool)
    if closed_form is not None:
        proven = np.asarray(closed_form, dtype=bool)
    q = np.repeat(start[None], len(targets), axis=0)
    errors = np.zeros((len(targets), 2))
    met: npt.NDArray[np.bool_] = proven.copy()
    # Every other pose at once from the start: a path's poses lie near each other, so this
    # meets almost all of them in a few Newton steps, in batches of bounded size.
    rest = np.flatnonzero(~proven)
    for chunk in np.array_split(rest, max(1, -(-rest.size // BATCH))):
        if chunk.size:
            q[chunk] = kind.pose_ik(scenario, q[chunk], targets[chunk])
            errors[chunk], met[chunk] = _task_met(problem, q[chunk], targets[chunk])
    refused: list[PoseReach] = []
    for row in np.flatnonzero(~met):  # warm from the previous pose's, then every branch
        previous = q[row - 1] if row > 0 and not proven[row - 1] else start
        target = targets[row]
        best, pose_errors, meets = _search(scenario, problem, target, previous, q[row], starts, rng)
        q[row], errors[row], met[row] = best, pose_errors, meets
        if not meets:
            refused.append(
                PoseReach(
                    pose=int(row) + 1,
                    q=tuple(float(v) for v in best),
                    position_error_m=float(pose_errors[0]),
                    orientation_error_rad=float(pose_errors[1]),
                    at_limits=_at_limits(problem, best),
                    shortfall_m=float(problem.reach_shortfall(target)),
                )
            )
    q[proven] = np.nan
    tolerance = tuple(float(t) for t in problem.task_tolerances)
    return Reachability(
        tuple(refused), q, errors, (tolerance[0], tolerance[1]), time.process_time() - cpu
    )


def _search(
    scenario: Scenario,
    problem: Problem,
    target: FloatArray,
    previous: FloatArray,
    first: FloatArray,
    starts: int,
    rng: np.random.Generator,
) -> tuple[FloatArray, FloatArray, bool]:
    """The nearest configuration of one pose the batch missed: from the previous pose's
    (a path may have moved far from the start), else from every analytic branch and
    ``starts`` seeded starts as well; its errors and whether it meets the pose."""
    kind = kind_of(scenario)
    warm = kind.pose_ik(scenario, np.vstack([previous, first]), target)
    row, errors, meets = _nearest(problem, warm, target)
    if meets:
        return warm[row], errors, True
    pose = dataclasses.replace(scenario, targets=target[None])
    more = ik_candidates(pose, previous, starts, rng, FALLBACK_GRID).q
    q = np.vstack([warm[row : row + 1], more])
    row, errors, meets = _nearest(problem, q, target)
    return q[row], errors, meets
