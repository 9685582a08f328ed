"""A free start (``initial_joints = "free"`` or none): the solution's own configuration at
pose 1, recorded in the result's ``scenario.toml``; the step to pose 1 is nil, so the total is
the sum of the steps between poses 1..N; the verifier, the timed trajectory and the result
folder take it as any start."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from redres.cli import main
from redres.runner import load_result_dir, run_scenario
from redres.scenario.file import builtin_text, parse_scenario
from redres.scenario.start import meets_pose_1
from tests.helpers import paper_text

GIVEN = "initial_joints = [0.72, 5.49, 5.55, 3.93]  # [rad], relative angles, eq. (7)"


def free_text(steps: int = 10, value: str | None = '"free"', extra: str = "") -> str:
    text = paper_text(steps=steps, extra=extra)
    assert GIVEN in text
    line = "" if value is None else f"initial_joints = {value}"
    return text.replace(GIVEN + "\n", line + "\n" if line else "")


@pytest.mark.parametrize("value", ['"free"', None], ids=["free", "absent"])
def test_a_free_start_meets_pose_1_and_the_text_records_it(value: str | None) -> None:
    scenario = parse_scenario(free_text(value=value))
    assert scenario.start == "free"
    assert meets_pose_1(scenario, scenario.robot.initial_joints)
    line = [row for row in scenario.text.splitlines() if "initial_joints" in row]
    assert len(line) == 1
    assert ("free start" if value is None else 'was "free"') in line[0]
    again = parse_scenario(scenario.text)  # the copy starts where the run did
    assert again.start == "given"
    assert again.robot.initial_joints == scenario.robot.initial_joints


def test_ik_keeps_its_meaning_and_finds_the_same_configuration() -> None:
    ik = parse_scenario(free_text(value='"ik"'))
    free = parse_scenario(free_text(value='"free"'))
    assert ik.start == "ik" and free.start == "free"
    assert ik.robot.initial_joints == free.robot.initial_joints


@pytest.mark.parametrize(
    "method",
    [
        "pattern_search",
        "reduced_pattern_search",
        "self_motion",
        "slsqp",
        "gradient_projection",
        "extended_jacobian",
    ],
)
def test_per_pose_methods_take_no_step_to_pose_1(method: str) -> None:
    run = run_scenario(parse_scenario(free_text()), method)
    assert run.result.success and run.verification.ok
    trajectory = np.asarray(run.result.trajectory)
    assert np.max(np.abs(trajectory[1] - trajectory[0])) <= 1e-12
    between = float(np.sum(np.abs(np.diff(trajectory[1:], axis=0))))
    assert run.summary["total_displacement_l1"] == pytest.approx(between, rel=1e-12, abs=1e-15)
    assert run.summary["start"] == "free"


def test_the_result_folder_and_the_timed_trajectory_take_a_free_start(tmp_path: Path) -> None:
    pytest.importorskip("toppra")
    timing = "\n[timing]\nmax_joint_velocity = 1.0\nmax_joint_acceleration = [4, 4, 4, 4]\n"
    path = tmp_path / "free.toml"
    path.write_text(free_text(value=None, extra=timing))
    out = tmp_path / "out"
    assert main(["run", str(path), "--method", "pattern_search", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verified"] and summary["start"] == "free"
    assert summary["duration_s"] is not None and summary["duration_s"] > 0.0
    scenario, trajectory, _ = load_result_dir(out)  # the copy names the start it took
    assert scenario.start == "given"
    assert np.allclose(trajectory[0], scenario.robot.initial_joints, atol=0.0, rtol=0.0)
    assert "initial_joints = [" in (out / "scenario.toml").read_text()


def test_a_spatial_free_start_runs_and_verifies() -> None:
    pytest.importorskip("yourdfpy")
    text = builtin_text("panda-circle")
    start = next(row for row in text.splitlines() if row.startswith("initial_joints"))
    scenario = parse_scenario(text.replace(start, 'initial_joints = "free"'))
    scenario = dataclasses.replace(scenario, targets=scenario.targets[:4])
    assert scenario.start == "free"
    run = run_scenario(scenario, "pattern_search")
    assert run.result.success and run.verification.ok
    trajectory = np.asarray(run.result.trajectory)
    assert np.max(np.abs(trajectory[1] - trajectory[0])) <= 1e-12
