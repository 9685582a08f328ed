"""What a verification reports, and the bookkeeping every robot kind's verifier shares.

Each kind (:mod:`redres.core.kinds`) has its own independent verifier, which computes forward
kinematics and distances from the trajectory and the scenario alone; they share this module's
:class:`Verification` record, the row checks, the step-box check and the running figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

# Rounding slack of the comparisons: far below any tolerance a user can mean (1 nm, 1e-9 rad).
SLACK = 1e-9


@dataclass(frozen=True)
class Verification:
    """Per-pose figures and the verdict.

    Attributes:
        ok: every checked pose within tolerance, clearance, bounds and box, and no pose missing.
        poses_checked: number of trajectory rows after the initial one.
        max_position_error_m: largest per-axis position error over the poses [m].
        max_orientation_error_rad: largest wrapped orientation error [rad].
        min_clearance_m: smallest clearance of control points (and links) [m].
        max_step_ratio: largest |Δq_j| / Δθ_j over steps and joints (≤ 1 inside the box).
        failures: one line per violated check.
        per_pose_clearance_m: smallest clearance at each pose.
        max_travel_angle_rad, max_work_angle_rad: largest |travel| and |work| angle of the
            torch [rad], where the scenario's tolerance is a welder's angles (None otherwise).
        max_twist_angle_rad: largest |twist| about the torch axis [rad] where it is bounded.
    """

    ok: bool
    poses_checked: int
    max_position_error_m: float
    max_orientation_error_rad: float
    min_clearance_m: float
    max_step_ratio: float
    failures: tuple[str, ...] = ()
    per_pose_clearance_m: tuple[float, ...] = field(default=(), repr=False)
    max_travel_angle_rad: float | None = None
    max_work_angle_rad: float | None = None
    max_twist_angle_rad: float | None = None


def check_step_box(
    trajectory: np.ndarray, bounds: tuple[float, ...] | None
) -> tuple[float, list[str]]:
    """Largest |Δq_j| / Δθ_j over the steps, and a line per violation (the first five).

    Args:
        trajectory: joint rows ``(k + 1, n)`` [rad].
        bounds: per-step half-widths Δθ [rad], or ``None`` (no box: ratio 0, no failures).
    """
    if bounds is None or trajectory.shape[0] < 2:
        return 0.0, []
    steps = np.abs(np.diff(trajectory, axis=0))
    limit = np.asarray(bounds, dtype=float)
    failures = [
        f"step {i + 1}: joint {j + 1} moved {math.degrees(steps[i, j]):.3g} deg > "
        f"{math.degrees(bounds[j]):g} deg"
        for i, j in np.argwhere(steps > limit + SLACK)[:5]
    ]
    return float(np.max(steps / limit)), failures


def check_step_limit(
    trajectory: np.ndarray,
    max_step: tuple[float, ...] | None,
    limits: tuple[tuple[float, float], ...] | None,
) -> list[str]:
    """A line per step past the step limit ``max_step_deg`` (the first five).

    The limit is a constraint of the problem, checked whatever the method. A continuous joint
    (no finite limits) may take its step mod 2π: its step is the wrapped one, in [-π, π).

    Args:
        trajectory: joint rows ``(k + 1, n)`` [rad].
        max_step: the limit per joint [rad], or ``None`` (nothing to check).
        limits: the joints' ``(lower, upper)``, ±inf for continuous ones.
    """
    if max_step is None or trajectory.shape[0] < 2:
        return []
    steps = np.diff(trajectory, axis=0)
    continuous = np.ones(trajectory.shape[1], dtype=bool)  # no limits at all: every joint
    if limits is not None:
        continuous = np.array([not (math.isfinite(lo) and math.isfinite(hi)) for lo, hi in limits])
    wrapped = (steps + math.pi) % (2.0 * math.pi) - math.pi
    size = np.abs(np.where(continuous, wrapped, steps))
    limit = np.asarray(max_step, dtype=float)
    return [
        f"step {i + 1}: joint {j + 1} moved {math.degrees(size[i, j]):.4g} deg > "
        f"max_step_deg {math.degrees(limit[j]):g}"
        for i, j in np.argwhere(~(size <= limit + SLACK))[:5]
    ]


def largest_steps(n_joints: int, limits: tuple[tuple[float, float], ...] | None) -> np.ndarray:
    """The largest step ``|q_i,j - q_(i-1),j|`` a trajectory can honestly take, per joint [rad].

    A continuous joint (no limits) reaches any angle within half a turn, and the trajectory is
    continuous (no 2π jumps): its step, taken modulo 2π, is the step itself, so at most π. A
    joint with limits cannot move farther than its range ``hi - lo`` in one step.
    """
    largest = np.full(n_joints, math.pi)
    if limits is not None:
        for j, (lo, hi) in enumerate(limits):
            if math.isfinite(lo) and math.isfinite(hi):
                largest[j] = hi - lo
    return largest


def check_step_sizes(
    trajectory: np.ndarray, limits: tuple[tuple[float, float], ...] | None
) -> list[str]:
    """A line per step beyond what the problem allows (the first three), see :func:`largest_steps`.

    A method that diverged (a gain too large: a joint stepping 8.4e9 rad while every pose is
    met modulo 2π) is rejected here, whatever its poses' errors.
    """
    if trajectory.shape[0] < 2 or not np.all(np.isfinite(trajectory)):
        return []
    steps = np.abs(np.diff(trajectory, axis=0))
    largest = largest_steps(trajectory.shape[1], limits)
    failures = []
    for i, j in np.argwhere(steps > largest + SLACK)[:3]:
        allowed = (
            f"its range {largest[j]:.4g}"
            if largest[j] != math.pi
            else "pi, the most a continuous joint needs (no 2π jumps)"
        )
        failures.append(
            f"step {i + 1}: joint {j + 1} moved {steps[i, j]:.4g} rad, more than {allowed}"
        )
    return failures


def unusable(message: str) -> Verification:
    """The verdict on a trajectory that cannot be checked at all (wrong shape)."""
    return Verification(False, 0, math.inf, math.inf, -math.inf, math.inf, (message,))


def row_failures(
    traj: np.ndarray, initial_joints: tuple[float, ...], n_poses: int, expect_complete: bool
) -> list[str]:
    """What is wrong with the rows themselves: non-finite values, row 0, their number."""
    failures = []
    if not np.all(np.isfinite(traj)):
        failures.append("trajectory has non-finite values")
    if np.max(np.abs(traj[0] - np.asarray(initial_joints))) > SLACK:
        failures.append("row 0 is not the initial joints")
    poses = traj.shape[0] - 1
    if poses > n_poses:
        failures.append(f"{poses} poses but the path has {n_poses}")
    elif expect_complete and poses < n_poses:
        failures.append(f"only {poses} of {n_poses} poses")
    return failures


class Tolerance(Protocol):
    """A pose tolerance: planar (per axis) and spatial (distance) scenarios both have one."""

    @property
    def position(self) -> float: ...  # [m]

    @property
    def orientation(self) -> float: ...  # [rad]


@dataclass
class PoseFigures:
    """The running figures of a verification, pose after pose.

    ``poses_done`` counts the poses checked so far: a verifier given figures of poses
    ``1..poses_done`` of the same rows (a checkpoint's, :class:`redres.verify.GrowingCheck`)
    checks only the poses after them.
    """

    failures: list[str]
    max_position_error_m: float = 0.0
    max_orientation_error_rad: float = 0.0
    min_clearance_m: float = math.inf
    per_pose_clearance_m: list[float] = field(default_factory=list)
    poses_done: int = 0
    weld_angles_rad: list[float | None] | None = None  # largest |travel|, |work|, |twist|

    def add_weld_angles(
        self, pose: int, angles_rad: tuple[float, ...], limits_rad: tuple[float | None, ...]
    ) -> None:
        """Record a pose's travel, work and twist angles [rad], and a failure for each outside
        its limit (a limit None: the angle is neither checked nor reported, a free torch axis)."""
        if self.weld_angles_rad is None:
            self.weld_angles_rad = [None if limit is None else 0.0 for limit in limits_rad]
        names = ("travel", "work", "twist")
        for k, (angle, limit) in enumerate(zip(angles_rad, limits_rad, strict=True)):
            largest = self.weld_angles_rad[k]
            if limit is None or largest is None:
                continue
            self.weld_angles_rad[k] = max(largest, abs(angle))
            if abs(angle) > limit + SLACK:
                self.failures.append(
                    f"pose {pose}: {names[k]} angle {math.degrees(angle):.3g} deg outside "
                    f"±{math.degrees(limit):g} deg"
                )

    def add_errors(
        self, pose: int, position_m: float, orientation_rad: float, tolerance: Tolerance
    ) -> None:
        """Record the pose's errors [m, rad], and a failure for each above its tolerance."""
        self.max_position_error_m = max(self.max_position_error_m, position_m)
        self.max_orientation_error_rad = max(self.max_orientation_error_rad, orientation_rad)
        eps_pos, eps_rot = tolerance.position, tolerance.orientation
        if position_m > eps_pos + SLACK:
            self.failures.append(f"pose {pose}: position error {position_m:.3g} m > {eps_pos:g} m")
        if orientation_rad > eps_rot + SLACK:
            self.failures.append(
                f"pose {pose}: orientation error {math.degrees(orientation_rad):.3g} deg > "
                f"{math.degrees(eps_rot):g} deg"
            )

    def add_clearance(self, pose: int, clearance_m: float, d0_m: float) -> None:
        """Record the pose's smallest clearance; a failure if it is below d0."""
        self.per_pose_clearance_m.append(clearance_m)
        self.min_clearance_m = min(self.min_clearance_m, clearance_m)
        if clearance_m < d0_m - SLACK:
            self.failures.append(f"pose {pose}: clearance {clearance_m:.4g} m < d0 {d0_m:g} m")

    def verdict(
        self,
        traj: np.ndarray,
        step_bounds: tuple[float, ...] | None,
        check_box: bool,
        joint_limits: tuple[tuple[float, float], ...] | None = None,
        leading: list[str] | None = None,
        max_step: tuple[float, ...] | None = None,
    ) -> Verification:
        """The verification, with the step box checked when ``check_box``; steps beyond what
        the joints allow (:func:`check_step_sizes`) and past the step limit
        (:func:`check_step_limit`) always fail. ``leading`` failures (those of the rows
        themselves, :func:`row_failures`) come first."""
        ratio, box_failures = check_step_box(traj, step_bounds)
        failures = (leading or []) + self.failures + check_step_sizes(traj, joint_limits)
        failures += check_step_limit(traj, max_step, joint_limits)
        failures += box_failures if check_box else []
        weld = self.weld_angles_rad or [None, None, None]
        return Verification(
            ok=not failures,
            poses_checked=traj.shape[0] - 1,
            max_position_error_m=self.max_position_error_m,
            max_orientation_error_rad=self.max_orientation_error_rad,
            min_clearance_m=self.min_clearance_m,
            max_step_ratio=ratio,
            failures=tuple(failures),
            per_pose_clearance_m=tuple(self.per_pose_clearance_m),
            max_travel_angle_rad=weld[0],
            max_work_angle_rad=weld[1],
            max_twist_angle_rad=weld[2],
        )
