"""The result of a whole path (a graph search's, a refinement's): every pose checked as the
sequential strategy checks its own (:func:`~redres.methods.sequential.describe_step`)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from redres.core.problem import Problem
from redres.core.result import Result, Status, StepRecord, all_met_message
from redres.core.robot import FloatArray
from redres.methods.sequential import StepOutcome, describe_step


def path_result(
    problem: Problem,
    method: str,
    trajectory: FloatArray,
    *,
    use_box: bool,
    start_time: float,
    evaluations: int = 0,
    outcomes: Sequence[StepOutcome] | None = None,
    times_s: Sequence[float] | float | None = None,
    attempt: StepRecord | None = None,
    unreached: str = "",
    interrupted: str = "",
    info: dict[str, Any] | None = None,
) -> Result:
    """The :class:`~redres.core.result.Result` of ``trajectory``.

    Args:
        problem: the whole-path problem.
        method: name recorded in the result.
        trajectory: ``(k + 1, n)`` [rad]: the initial joints, then poses 1..k (k ≤ N).
        use_box: check every step against the per-step box.
        start_time: ``time.perf_counter()`` when the method started.
        evaluations: the method's function evaluations, all poses together.
        outcomes: per pose 1..k, its evaluations, iterations and message (default: none).
        times_s: per pose wall time [s], or one figure for every pose; ``None``: an equal
            share of the wall time so far.
        attempt: the record of the best configuration found for pose k + 1 when k < N (not
            met; it is not in the trajectory, as with a sequential method that stops).
        unreached: why pose k + 1 was not reached when k < N and no record is unmet
            (the message reads ``pose {k + 1}: {unreached}``).
        interrupted: the message of a run the user stopped (status ``INTERRUPTED``, no failed
            pose: the trajectory holds what was found before).
        info: method-specific figures.
    """
    full = np.asarray(trajectory, dtype=float)
    poses = full.shape[0] - 1
    if times_s is None:
        times_s = (time.perf_counter() - start_time) / max(problem.n_poses, 1)
    shares = [times_s] * poses if isinstance(times_s, float | int) else list(times_s)
    records: list[StepRecord] = []
    for index in range(1, poses + 1):
        step = problem.step(index, full[index - 1], use_box=use_box)
        outcome = StepOutcome(full[index], 0, 0) if outcomes is None else outcomes[index - 1]
        records.append(describe_step(step, outcome, float(shares[index - 1])))
    if attempt is not None:
        records.append(attempt)
    failed = next((r.pose for r in records if not r.met), None)
    message = all_met_message(problem.n_poses)
    if failed is not None:
        message = f"pose {failed}: {records[failed - 1].message}"
    elif poses < problem.n_poses:
        failed = poses + 1
        message = f"pose {failed}: {unreached}"
    status = Status.SUCCESS if failed is None else Status.INFEASIBLE
    if interrupted:
        status, message, failed = Status.INTERRUPTED, interrupted, None
    return Result(
        method=method,
        trajectory=full,
        steps=tuple(records),
        status=status,
        message=message,
        n_poses=problem.n_poses,
        failed_pose=failed,
        function_evaluations=evaluations,
        wall_time_s=time.perf_counter() - start_time,
        info={} if info is None else info,
    )
