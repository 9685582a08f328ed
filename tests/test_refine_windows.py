"""The refinement of a long path, window after window: never worse than its start, every pose
still accepted by the verifier, and the whole-path refinement itself when the path fits one
window."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import redres
from redres.solvers.global_path.spatial import refine_in_windows
from redres.solvers.refine import refine_within_tolerance
from redres.verify import verify_trajectory

DATA = Path(__file__).resolve().parents[1] / "benchmarks" / "data"


def test_windows_lower_the_total_and_every_pose_stays_verified() -> None:
    scenario = redres.load_scenario(str(DATA / "ur5-torch-cell.toml"))
    problem = redres.build_problem(scenario).first_poses(16)
    start = redres.resolve(problem, method="slsqp").trajectory[1:]
    refined = refine_in_windows(problem, start, 60, False, window=5, ahead=2, whole=0)
    # poses 1-7 (5 kept), 6-12 (5 kept), 11-16: the last window takes the rest
    assert refined.message.startswith("3 windows of 5 poses (+2 ahead)")
    assert refined.total < refined.start_total
    q0 = np.asarray(problem.initial_joints, dtype=float)
    motion = np.sum(np.abs(np.diff(np.vstack([q0, refined.trajectory]), axis=0)))
    assert motion == refined.total
    check = verify_trajectory(
        scenario, np.vstack([q0, refined.trajectory]), check_box=False, expect_complete=False
    )
    assert check.ok, check.failures


def test_a_path_that_fits_one_window_is_refined_whole() -> None:
    scenario = redres.load_scenario(str(DATA / "ur5-torch-cell.toml"))
    problem = redres.build_problem(scenario).first_poses(8)
    start = redres.resolve(problem, method="slsqp").trajectory[1:]
    whole = refine_within_tolerance(problem, start, 60, False)
    fits = refine_in_windows(problem, start, 60, False, window=6, ahead=2, whole=0)
    np.testing.assert_array_equal(fits.trajectory, whole.trajectory)
    assert fits.message == whole.message


def test_a_path_up_to_the_whole_path_length_is_refined_whole_whatever_the_window() -> None:
    scenario = redres.load_scenario(str(DATA / "ur5-torch-cell.toml"))
    problem = redres.build_problem(scenario).first_poses(8)
    start = redres.resolve(problem, method="slsqp").trajectory[1:]
    whole = refine_within_tolerance(problem, start, 60, False)
    small_windows = refine_in_windows(problem, start, 60, False, window=3, ahead=1, whole=8)
    np.testing.assert_array_equal(small_windows.trajectory, whole.trajectory)
    assert "windows" not in small_windows.message
