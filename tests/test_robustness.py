"""Honest failures, nothing lost: unreachable poses, impossible clearance, keep-going, kills."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from redres.cli import main
from redres.results.trajectory import read_trajectory
from redres.scenario.file import load_scenario
from redres.verify import verify_trajectory

from .helpers import paper_text

FAST = "max_function_evaluations = 600\nrestarts = 1"


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def unreachable_text() -> str:
    # Pose 3 of an explicit list is 1 m away: far outside the 0.39 m reach.
    base = paper_text(options=FAST)
    section = base[base.index("[path]") : base.index("[tolerance]")]
    circle = [
        [0.2 + 0.03 * math.cos(a), 0.03 * math.sin(a), 5 * math.pi + float(a)]
        for a in np.radians([3.0, 6.0, 9.0, 12.0])
    ]
    circle[2] = [1.2, 0.0, circle[2][2]]
    return base.replace(section, f'[path]\nkind = "poses"\nposes = {circle!r}\n\n')


def test_unreachable_pose_stops_there_and_keeps_the_rest(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    # the method's own stop at the pose: the check before the solve would refuse the run
    # (tests/test_reachability.py)
    argv = ["run", str(write(tmp_path, unreachable_text())), "--out", str(out)]
    code = main([*argv, "--no-check-reachability"])
    printed = capsys.readouterr().out
    assert code == 1
    assert (
        "pose 3: target (x 1.2000 m, y 0.0000 m, phi 15.8650 rad) not met: out of reach by"
        in printed
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is False and summary["failed_pose"] == 3
    assert summary["solved_poses"] == 2
    traj = read_trajectory(out / "trajectory.csv")
    assert traj.shape == (3, 4)  # initial joints + poses 1 and 2
    scenario = load_scenario(out / "scenario.toml")
    assert verify_trajectory(scenario, traj, expect_complete=False).ok


def test_keep_going_marks_the_failed_pose_and_carries_on(tmp_path: Path) -> None:
    out = tmp_path / "out"
    code = main(
        ["run", str(write(tmp_path, unreachable_text())), "--out", str(out), "--keep-going"]
    )
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    # Pose 3 is unmet; pose 4 starts from the best configuration found for it, which may lie
    # too far away for the per-step box, so it may be unmet too: each row says which.
    assert summary["unmet_poses"][0] == 3 and summary["failed_pose"] == 3
    assert summary["solved_poses"] == 2
    assert read_trajectory(out / "trajectory.csv").shape == (5, 4)
    steps = (out / "steps.csv").read_text().splitlines()
    assert [row.split(",")[1] for row in steps[1:]] == [
        "0" if pose in summary["unmet_poses"] else "1" for pose in (1, 2, 3, 4)
    ]


def test_impossible_clearance_names_the_best_clearance(tmp_path: Path, capsys) -> None:
    text = paper_text(steps=3, options=FAST).replace("min_distance = 0.015", "min_distance = 0.2")
    code = main(["run", str(write(tmp_path, text)), "--out", str(tmp_path / "out")])
    assert code == 1
    assert "pose 1: " in capsys.readouterr().out
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert "best clearance" in summary["message"] and "< d0 0.2 m" in summary["message"]


def test_same_input_same_bytes(tmp_path: Path) -> None:
    path = write(tmp_path, "seed = 7\n" + paper_text(steps=4))
    outputs = []
    for k in range(2):
        out = tmp_path / f"out{k}"
        assert main(["run", str(path), "--out", str(out)]) == 0
        outputs.append((out / "trajectory.csv").read_bytes())
    assert outputs[0] == outputs[1]


def test_a_killed_run_leaves_complete_consistent_outputs(tmp_path: Path) -> None:
    out = tmp_path / "out"
    # The NumPy backend is slow enough (~40 s) to be killed mid-way.
    scenario = write(tmp_path, paper_text(steps=120, options='backend = "numpy"'))
    process = subprocess.Popen(
        [sys.executable, "-m", "redres", "run", str(scenario), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not (out / "summary.json").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(1.5)  # let a few more poses and at least one checkpoint pass
    process.send_signal(signal.SIGTERM)
    stdout, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert summary["success"] is False
    assert "interrupted after" in summary["message"]
    traj = read_trajectory(out / "trajectory.csv")
    assert (
        traj.shape[0] - 1
        == summary["solved_poses"]
        == len((out / "steps.csv").read_text().splitlines()) - 1
    )
    assert 0 < summary["solved_poses"] < 120
    check = verify_trajectory(load_scenario(out / "scenario.toml"), traj, expect_complete=False)
    assert check.ok, check.failures
    total = float(np.sum(np.abs(np.diff(traj, axis=0))))
    assert total == pytest.approx(summary["total_displacement_l1"], rel=1e-12)
    assert not list(out.glob(".*.tmp"))  # no half-written temporary files left behind


def test_keep_going_message_names_the_first_unmet_pose(tmp_path: Path) -> None:
    out = tmp_path / "out"
    main(["run", str(write(tmp_path, unreachable_text())), "--out", str(out), "--keep-going"])
    summary = json.loads((out / "summary.json").read_text())
    assert "first pose 3:" in summary["message"]


def test_an_interrupted_compare_keeps_the_methods_that_finished(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    scenario = write(tmp_path, paper_text(steps=120, options='backend = "numpy"'))
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "redres",
            "compare",
            str(scenario),
            "--out",
            str(out),
            "--methods",
            "reduced_pattern_search,pattern_search",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 90
    while not (out / "pattern_search" / "summary.json").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    process.send_signal(signal.SIGTERM)
    stdout, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    rows = json.loads((out / "compare.json").read_text())["rows"]
    assert [row["method"] for row in rows] == ["reduced_pattern_search", "pattern_search"]
    assert rows[0]["success"] is True
    assert rows[1]["status"] == "interrupted"
