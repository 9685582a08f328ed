"""The independent verifier: agrees with the robot model, and rejects what it should."""

from __future__ import annotations

import math

import numpy as np
import pytest

from redres.verify import verify_trajectory


def exact_trajectory(scenario, problem) -> np.ndarray:
    """A trajectory that meets every pose exactly (closed-form wrist IK, elbow chosen by q1)."""
    l1, l2, l3, l4 = scenario.robot.link_lengths
    rows = [np.array(scenario.robot.initial_joints)]
    for x, y, phi in scenario.targets:
        q_prev = rows[-1]
        best = None
        for q1 in q_prev[0] + np.linspace(-0.1, 0.1, 401):
            wx, wy = (
                x - l4 * math.cos(phi) - l1 * math.cos(q1),
                y - l4 * math.sin(phi) - l1 * math.sin(q1),
            )
            c3 = (wx * wx + wy * wy - l2 * l2 - l3 * l3) / (2 * l2 * l3)
            if abs(c3) > 1:
                continue
            for sign in (1, -1):
                q3 = math.atan2(sign * math.sqrt(1 - c3 * c3), c3)
                a2 = math.atan2(wy, wx) - math.atan2(l3 * math.sin(q3), l2 + l3 * math.cos(q3))
                q = np.array([q1, a2 - q1, q3, phi - a2 - q3])
                q = q_prev + (q - q_prev + np.pi) % (2 * np.pi) - np.pi
                cost = np.abs(q - q_prev).sum()
                if best is None or cost < best[0]:
                    best = (cost, q)
        rows.append(best[1])
    return np.array(rows)


def test_verifier_fk_agrees_with_the_robot_model(paper_scenario, paper_problem, rng) -> None:
    traj = np.vstack([paper_scenario.initial_joints(), rng.uniform(-3, 3, size=(1, 4))])
    pose = paper_problem.robot.end_effector_pose(traj[1])
    check = verify_trajectory(paper_scenario, traj, check_box=False, expect_complete=False)
    expected = max(
        abs(pose[0] - paper_scenario.targets[0, 0]), abs(pose[1] - paper_scenario.targets[0, 1])
    )
    assert check.max_position_error_m == pytest.approx(expected, abs=1e-12)
    clearance = paper_problem.clearances(traj[1])
    assert check.min_clearance_m == pytest.approx(clearance.min(), abs=1e-12)


def test_rejects_errors_clearance_box_and_missing_poses(paper_scenario, paper_problem) -> None:
    traj = exact_trajectory(paper_scenario, paper_problem)
    ok = verify_trajectory(paper_scenario, traj, check_box=False)
    assert ok.max_position_error_m < 1e-9
    assert ok.max_orientation_error_rad < 1e-9
    moved = traj.copy()
    moved[10, 0] += 0.01  # about 2.4 mm at the tip
    bad = verify_trajectory(paper_scenario, moved, check_box=False)
    assert not bad.ok and any("pose 10: position error" in f for f in bad.failures)
    short = verify_trajectory(paper_scenario, traj[:50], check_box=False)
    assert not short.ok and "only 49 of 120 poses" in short.failures
    partial = verify_trajectory(paper_scenario, traj[:50], check_box=False, expect_complete=False)
    assert partial.poses_checked == 49
    jump = traj.copy()
    jump[5:, 1] += 2 * np.pi  # same poses, but a 360 deg jump of joint 2 between rows 4 and 5
    jumped = verify_trajectory(paper_scenario, jump, check_box=True)
    assert any("step 5: joint 2 moved" in f for f in jumped.failures)
    wrong_start = traj.copy()
    wrong_start[0, 0] += 0.1
    assert (
        "row 0 is not the initial joints"
        in verify_trajectory(paper_scenario, wrong_start, check_box=False).failures
    )
