"""A whole path's result: each pose checked as a sequential method checks its own, the first
pose not met (or not reached) named, and a stopped run said to be stopped."""

from __future__ import annotations

import time

import numpy as np
import pytest

import redres
from redres.core.result import Status
from redres.methods.path_result import path_result


@pytest.fixture(scope="module")
def solved(paper_problem: redres.Problem) -> redres.Result:
    return redres.resolve(paper_problem, "gradient_projection")


def test_a_sequential_path_gives_the_sequential_records(
    paper_problem: redres.Problem, solved: redres.Result
) -> None:
    assert solved.success
    found = path_result(
        paper_problem, "again", solved.trajectory, use_box=False, start_time=time.perf_counter()
    )
    assert found.status is Status.SUCCESS and found.failed_pose is None
    assert found.message == solved.message
    assert [r.pose for r in found.steps] == list(range(1, paper_problem.n_poses + 1))
    for mine, theirs in zip(found.steps, solved.steps, strict=True):
        assert mine.met and mine.position_error_m == theirs.position_error_m
        assert mine.min_clearance_m == theirs.min_clearance_m


def test_a_pose_off_its_target_is_the_failed_pose(
    paper_problem: redres.Problem, solved: redres.Result
) -> None:
    moved = solved.trajectory.copy()
    moved[5, 0] += 0.3  # pose 5 misses its target by far more than the tolerance
    found = path_result(paper_problem, "m", moved, use_box=False, start_time=time.perf_counter())
    assert found.status is Status.INFEASIBLE and found.failed_pose == 5
    assert found.message.startswith("pose 5: target")
    assert not found.steps[4].met and all(r.met for r in found.steps[:4])


def test_a_short_path_names_the_pose_it_did_not_reach(
    paper_problem: redres.Problem, solved: redres.Result
) -> None:
    found = path_result(
        paper_problem,
        "m",
        solved.trajectory[:8],
        use_box=False,
        start_time=time.perf_counter(),
        evaluations=11,
        unreached="no sample reaches it",
        info={"figure": 1.0},
    )
    assert found.failed_pose == 8 and found.message == "pose 8: no sample reaches it"
    assert len(found.steps) == 7 and found.function_evaluations == 11
    assert found.info == {"figure": 1.0}


def test_an_attempt_record_is_kept_after_the_path(
    paper_problem: redres.Problem, solved: redres.Result
) -> None:
    whole = path_result(paper_problem, "m", solved.trajectory[:9], use_box=False, start_time=0.0)
    shifted = solved.trajectory[8].copy()
    shifted[0] += 0.3
    start = time.perf_counter()
    attempt = path_result(
        paper_problem,
        "m",
        np.vstack([solved.trajectory[:8], shifted]),
        use_box=False,
        start_time=start,
    ).steps[-1]
    found = path_result(
        paper_problem,
        "m",
        solved.trajectory[:8],
        use_box=False,
        start_time=start,
        attempt=attempt,
        unreached="never used: the attempt's own message names the pose",
    )
    assert whole.steps[-1].met and not attempt.met
    assert found.failed_pose == 8 and found.steps[-1] is attempt
    assert found.message == f"pose 8: {attempt.message}"


def test_a_stopped_run_is_interrupted_without_a_failed_pose(
    paper_problem: redres.Problem, solved: redres.Result
) -> None:
    found = path_result(
        paper_problem,
        "m",
        solved.trajectory[:3],
        use_box=False,
        start_time=time.perf_counter(),
        times_s=[0.5, 0.25],
        interrupted="stopped by the user",
    )
    assert found.status is Status.INTERRUPTED and found.failed_pose is None
    assert found.message == "stopped by the user"
    assert [r.wall_time_s for r in found.steps] == [0.5, 0.25]
