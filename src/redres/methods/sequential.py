"""The iterative strategy of the paper's Figure 1: solve pose after pose from the last solution.

A :class:`StepSolver` solves one :class:`~redres.core.problem.StepProblem`; :func:`solve_sequential`
chains them, records each pose, and stops at the first pose that cannot be met (unless
``keep_going``), keeping everything solved so far.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from redres.core.problem import Problem, StepProblem
from redres.core.result import Result, Status, StepRecord, all_met_message
from redres.core.robot import FloatArray


@dataclass(frozen=True)
class StepOutcome:
    """A step solver's answer: configuration, effort and a message."""

    q: FloatArray
    evaluations: int
    iterations: int
    message: str = ""


class StepSolver(Protocol):
    """Solves one pose of the sequential strategy."""

    def solve_step(self, step: StepProblem) -> StepOutcome:
        """Return the configuration for ``step`` (started from ``step.q_prev``)."""
        ...


def solve_sequential(
    problem: Problem,
    solver: StepSolver,
    method: str,
    *,
    keep_going: bool = False,
    use_box: bool = True,
    on_step: Callable[[Result], None] | None = None,
) -> Result:
    """Run ``solver`` pose after pose from ``problem.initial_joints``.

    Args:
        problem: the whole-path problem.
        solver: the per-pose solver.
        method: name recorded in the result.
        keep_going: carry on past a pose that cannot be met, from the best configuration found
            (the pose is recorded as not met and the result is not a success).
        use_box: impose the per-step box ``q_prev ± step_bounds``.
        on_step: called with the partial result after every pose (for checkpoints).
    """
    start = time.perf_counter()
    # The trajectory grows in a preallocated array, so reporting the partial result after a
    # pose costs a view, not a copy of everything solved so far (which made runs quadratic).
    initial = np.asarray(problem.initial_joints, dtype=float)
    joints = np.empty((problem.n_poses + 1, initial.shape[0]))
    joints[0] = initial
    solved = 0  # rows 1..solved of ``joints`` hold poses
    records: list[StepRecord] = []
    evaluations = 0
    failed: int | None = None
    status, message = Status.SUCCESS, all_met_message(problem.n_poses)

    def result(rows: FloatArray) -> Result:
        return Result(
            method=method,
            trajectory=rows,
            steps=tuple(records),
            status=status,
            message=message,
            n_poses=problem.n_poses,
            failed_pose=failed,
            function_evaluations=evaluations,
            wall_time_s=time.perf_counter() - start,
        )

    try:
        for index in range(1, problem.n_poses + 1):
            t0 = time.perf_counter()
            step = problem.step(index, joints[solved], use_box=use_box)
            outcome = solver.solve_step(step)
            record = describe_step(step, outcome, time.perf_counter() - t0)
            if not record.met:
                if failed is None:  # the message names the first pose that was not met
                    failed = index
                    message = f"pose {index}: {record.message}"
                status = Status.INFEASIBLE
                if not keep_going:
                    records.append(record)
                    evaluations += record.evaluations
                    break
            joints[solved + 1] = np.asarray(outcome.q, dtype=float)
            solved += 1
            records.append(record)
            evaluations += record.evaluations
            if on_step is not None:
                on_step(result(joints[: solved + 1]))
    except KeyboardInterrupt:
        # The interrupt may land between a pose's row and its record: keep the poses with both.
        solved = min(solved, len(records))
        del records[solved:]
        evaluations = sum(r.evaluations for r in records)
        status = Status.INTERRUPTED
        message = f"interrupted after {solved} of {problem.n_poses} poses"
    if status is Status.INFEASIBLE and keep_going:
        unmet = sum(not r.met for r in records)
        message = f"{unmet} poses not met, first {message}"
    return result(joints[: solved + 1].copy())


def describe_step(step: StepProblem, outcome: StepOutcome, wall_time_s: float) -> StepRecord:
    """Record of a pose: errors, clearance and whether every constraint holds strictly."""
    q = np.asarray(outcome.q, dtype=float)
    errors, clearance, met = step.check(q)
    min_clearance = float(clearance.min()) if clearance.size else float("inf")
    pair = step.problem.binding_pair(clearance)
    message = outcome.message
    jump = _absurd_step(step, q)
    if not met:
        reason = why_unmet(step, q, errors, min_clearance, pair)
        message = reason + (f" ({message})" if message else "")
        message += f"; {jump}" if jump else ""
    elif jump:  # every constraint holds modulo 2π, but no pose needs such a step
        met = False
        message = f"target {describe_target(step.target)} not met: {jump}"
    return StepRecord(
        pose=step.index,
        met=met,
        position_error_m=float(errors[0]),
        orientation_error_rad=float(errors[1]),
        min_clearance_m=min_clearance,
        step_l1=float(np.abs(q - step.q_prev).sum()),
        evaluations=outcome.evaluations,
        iterations=outcome.iterations,
        wall_time_s=wall_time_s,
        message=message,
        clearance_pair=pair,
    )


def _absurd_step(step: StepProblem, q: FloatArray) -> str:
    """Why the step into ``q`` is more than any pose needs, or ``""``.

    A continuous joint reaches any angle within half a turn, a limited one within its range:
    a larger step is a method diverging (a gain too large), not a way to meet the pose.
    """
    delta = np.abs(q - np.asarray(step.q_prev, dtype=float))
    largest = _largest_steps(step.problem)
    within = delta <= largest + 1e-9  # a NaN step is over too
    if within.all():
        return ""
    over = np.flatnonzero(~within)
    j = int(over[0])
    return (
        f"joint {j + 1} stepped {delta[j]:.4g} rad, more than the {largest[j]:.4g} rad any pose "
        "needs (the method diverged: a smaller gain or step may help)"
    )


def _largest_steps(problem: Problem) -> FloatArray:
    """Per joint, the largest step any pose needs [rad]: π, or a limited joint's range;
    remembered on the (frozen) problem, which is asked at every pose's record."""
    memo: dict[str, FloatArray] = problem.__dict__.setdefault("_largest_steps_memo", {})
    if "largest" not in memo:
        largest = np.full(problem.n_joints, np.pi)
        limits = problem.robot.joint_limits
        if limits is not None:
            span = np.asarray(limits, dtype=float)
            finite = np.isfinite(span).all(axis=1)
            largest[finite] = span[finite, 1] - span[finite, 0]
        memo["largest"] = largest
    return memo["largest"]


def describe_target(target: FloatArray) -> str:
    """A pose target with its units: planar ``(x, y, phi)``, spatial position + quaternion."""
    values = [float(v) for v in target]
    if len(values) == 3:
        x, y, phi = values
        return f"(x {x:.4f} m, y {y:.4f} m, phi {phi:.4f} rad)"
    if len(values) == 7:
        position = ", ".join(f"{v:.4f}" for v in values[:3])
        quaternion = ", ".join(f"{v:.4f}" for v in values[3:])
        return f"(position {position} m, quaternion w, x, y, z {quaternion})"
    return "(" + ", ".join(f"{v:.4f}" for v in values) + ")"


def _bounds_reason(step: StepProblem, q: FloatArray) -> str:
    """Which bound ``q`` breaks: a joint limit (named, with its range) or the per-step box."""
    limits = step.problem.robot.joint_limits
    if limits is not None:
        outside = np.flatnonzero((q < limits[:, 0]) | (q > limits[:, 1]))
        if outside.size:
            j = int(outside[0])
            return (
                f"joint {j + 1} = {q[j]:.4g} rad outside its limits "
                f"[{limits[j, 0]:.4g}, {limits[j, 1]:.4g}]"
            )
    limit = step.problem.max_step
    if limit is not None:
        size = np.abs(np.asarray(q, dtype=float) - np.asarray(step.q_prev, dtype=float))
        over = np.flatnonzero(~(size <= np.asarray(limit) + 1e-12))
        if over.size:
            j = int(over[0])
            return (
                f"joint {j + 1} would step {np.degrees(size[j]):.4g} deg > max_step_deg "
                f"{np.degrees(limit[j]):g}"
            )
    return "outside the per-step box"


def _at_step_limit(step: StepProblem, q: FloatArray) -> str:
    """``"held by the step limit ..."`` when a joint of ``q`` sits on ``max_step_deg``."""
    limit = step.problem.max_step
    if limit is None:
        return ""
    size = np.abs(np.asarray(q, dtype=float) - np.asarray(step.q_prev, dtype=float))
    at = np.flatnonzero(size >= np.asarray(limit) * (1.0 - 1e-6))
    if not at.size:
        return ""
    j = int(at[0])
    return f"held by the step limit: joint {j + 1} at max_step_deg {np.degrees(limit[j]):g}"


START_HINT_TOLERANCES = 10.0
"""An unmet pose 1 names the start's distance when it exceeds this many position tolerances."""
ACTIVE_CLEARANCE_M = 1e-4
"""A clearance within this of its d0 [m] is named as what holds an unmet pose back."""


def why_unmet(
    step: StepProblem, q: FloatArray, errors: FloatArray, min_clearance: float, pair: str = ""
) -> str:
    """Plain-language reason a configuration misses its pose (``errors`` from ``task_errors``;
    ``pair``: the binding clearance pair, named in the reason)."""
    problem = step.problem
    position_tolerance, orientation_tolerance = problem.task_tolerances
    target = describe_target(step.target)
    reasons = []
    shortfall = problem.reach_shortfall(step.target)
    if shortfall > 0:  # planar arms: the tool link is fixed by phi, so reach is the wrist's
        where = "wrist point at the target's phi" if len(step.target) == 3 else "tool point"
        reasons.append(f"out of reach by {shortfall:.4g} m ({where})")
    if errors[0] > position_tolerance:
        reasons.append(
            f"best position error {errors[0]:.4g} m > tolerance {position_tolerance:g} m"
        )
    weld = getattr(problem, "weld", None)
    if weld is not None:  # a welder's angles replace the cone: name the angle that misses
        angles = problem.weld_errors(q, step.target)  # type: ignore[attr-defined]
        names = ("travel", "work", "twist")[: angles.size]
        for name, angle, limit in zip(names, angles, weld.limits, strict=True):
            if angle > limit:
                reasons.append(
                    f"best {name} angle {np.degrees(angle):.4g} deg > tolerance "
                    f"{np.degrees(limit):g} deg"
                )
    elif errors[1] > orientation_tolerance:
        reasons.append(
            f"best orientation error {np.degrees(errors[1]):.4g} deg > tolerance "
            f"{np.degrees(orientation_tolerance):g} deg"
        )
    between = f" between {pair}" if pair else ""
    if pair:  # named pairs, each against its own d0 (problem.clearance_floors)
        clearance = problem.clearances(q)
        floors = problem.clearance_floors
        k = int(np.argmin(clearance - floors))
        d0, value = float(np.broadcast_to(floors, clearance.shape)[k]), float(clearance[k])
        shift = float(np.broadcast_to(problem.clearance_shifts(), clearance.shape)[k])
        d0, value = d0 + shift, value + shift  # the pair's own figures (a tool body's d0)
        if value < d0:
            reasons.append(f"best clearance {value:.4g} m < d0 {d0:g} m{between}")
        elif value < d0 + ACTIVE_CLEARANCE_M and reasons:
            # Missed elsewhere while a pair sits on its d0: say which one holds the pose back.
            reasons.append(f"held at clearance {value:.4g} m (d0 {d0:g} m) by {pair}")
    elif min_clearance < problem.min_distance:
        reasons.append(
            f"best clearance {min_clearance:.4g} m < d0 {problem.min_distance:g} m{between}"
        )
    if not step.in_bounds(q):
        reasons.append(_bounds_reason(step, q))
    elif reasons and (held := _at_step_limit(step, q)):
        reasons.append(held)  # missed while a joint sits on its step limit: that holds it back
    start = _start_distance(step)
    # First when far (ten tolerances): at pose 1 it is then the likely cause of the others; a
    # start a few tolerances off (paper-circle's is 2.6 mm) is no reason to look there.
    if start > START_HINT_TOLERANCES * position_tolerance:
        reasons.insert(
            0,
            f"the initial joints put the tool {start:.3g} m from pose 1; `redres ik` finds a start",
        )
    return f"target {target} not met: " + ("; ".join(reasons) or "constraints violated")


def _start_distance(step: StepProblem) -> float:
    """At pose 1: how far [m] the initial joints put the tool from the target (else 0)."""
    if step.index != 1:
        return 0.0
    d = 3 if len(step.target) == 7 else 2  # spatial (x, y, z, quaternion), planar (x, y, phi)
    pose = step.problem.robot.end_effector_pose(np.asarray(step.q_prev, dtype=float))
    return float(np.linalg.norm(pose[:d] - step.target[:d]))
