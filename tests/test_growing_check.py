"""Checkpoint verification: a growing trajectory checked pose by pose gives the verdict of a
complete verification, checks each pose once, and starts again when old rows change."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import redres
import redres.runner as runner_module
from redres.spatial.verify_distances import CapsuleClearance
from redres.verify import GrowingCheck, verify_trajectory

DATA = Path(__file__).resolve().parents[1] / "benchmarks" / "data"


def _same(ours: redres.Verification, complete: redres.Verification) -> None:
    """Equal verdicts and failures; figures equal to rounding (the verifier's yourdfpy scene
    graph, updated pose after pose, can differ in the last bit from a fresh one)."""
    assert (ours.ok, ours.poses_checked, ours.failures) == (
        complete.ok,
        complete.poses_checked,
        complete.failures,
    )
    for name in ("max_position_error_m", "max_orientation_error_rad", "min_clearance_m"):
        assert getattr(ours, name) == pytest.approx(getattr(complete, name), rel=1e-12, abs=1e-15)
    assert ours.max_step_ratio == complete.max_step_ratio
    np.testing.assert_allclose(
        ours.per_pose_clearance_m, complete.per_pose_clearance_m, rtol=1e-12, atol=1e-15
    )


@pytest.mark.parametrize("name", ["paper-circle", str(DATA / "ur5-torch-cell.toml")])
def test_prefixes_checked_incrementally_match_complete_checks(name: str) -> None:
    scenario = redres.load_scenario(name)
    problem = redres.build_problem(scenario)
    short = problem.first_poses(12)
    result = redres.resolve(short, method="slsqp" if scenario.kind == "urdf" else "pattern_search")
    trajectory = result.trajectory.copy()
    trajectory[7, 0] += 0.3  # pose 7 misses its target: failures must be kept across calls
    growing = GrowingCheck(scenario)
    for rows in (2, 3, 6, 9, 13):
        ours = growing(trajectory[:rows], check_box=True, expect_complete=False)
        complete = verify_trajectory(scenario, trajectory[:rows], expect_complete=False)
        _same(ours, complete)
    assert not ours.ok and any(f.startswith("pose 7:") for f in ours.failures)


def test_each_pose_is_checked_once_and_changed_rows_are_checked_again(monkeypatch) -> None:
    scenario = redres.load_scenario(str(DATA / "ur5-torch-cell.toml"))
    problem = redres.build_problem(scenario).first_poses(10)
    trajectory = redres.resolve(problem, method="slsqp").trajectory
    calls = []  # one pose's clearance measured per call
    original = CapsuleClearance.smallest
    monkeypatch.setattr(
        CapsuleClearance, "smallest", lambda *args: calls.append(1) or original(*args)
    )
    growing = GrowingCheck(scenario)
    growing(trajectory[:5], expect_complete=False)
    assert len(calls) == 4
    growing(trajectory, expect_complete=False)
    assert len(calls) == 10  # poses 5..10 only
    changed = trajectory.copy()
    changed[2, 1] -= 0.2
    calls.clear()
    revised = growing(changed, expect_complete=False)
    assert len(calls) == 10  # all again
    _same(revised, verify_trajectory(scenario, changed, expect_complete=False))


def test_a_run_with_a_checkpoint_after_every_pose_reports_the_complete_verdict(
    tmp_path: Path, monkeypatch
) -> None:
    import itertools
    import time
    import types

    # A clock ten times later at each reading: every pose is past the next checkpoint time,
    # however long the previous checkpoint seemed to take.
    readings = (10.0**k for k in itertools.count())
    clock = types.SimpleNamespace(monotonic=lambda: next(readings), perf_counter=time.perf_counter)
    monkeypatch.setattr(runner_module, "time", clock)
    scenario = redres.load_scenario(str(DATA / "ur5-torch-cell.toml"))
    scenario = dataclasses.replace(scenario, targets=scenario.targets[:8])
    checks = []
    original = GrowingCheck.__call__

    def spy(self, trajectory, **kwargs):
        checks.append(np.asarray(trajectory).shape[0] - 1)
        return original(self, trajectory, **kwargs)

    monkeypatch.setattr(GrowingCheck, "__call__", spy)
    run = redres.run_scenario(scenario, "slsqp", out_dir=tmp_path / "run")
    assert checks == list(range(1, 9))  # a checkpoint after every pose
    complete = verify_trajectory(scenario, run.result.trajectory)
    _same(run.verification, complete)
    assert run.verification.ok
