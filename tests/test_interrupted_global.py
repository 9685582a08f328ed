"""Interrupting ``dynamic_programming`` (Ctrl-C, SIGTERM) leaves a result folder with what it
has: the best complete trajectory there is, else the poses solved so far, and a summary saying
where it stopped (exit 130)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import redres
from redres.cli import main
from redres.solvers.global_path import planar as dynamic_programming
from redres.solvers.self_motion import planar as sequential

from .helpers import paper_text


def _scenario(tmp_path: Path, steps: int = 12) -> Path:
    path = tmp_path / "p.toml"
    path.write_text(paper_text(steps=steps))
    return path


def _summary(out: Path) -> dict[str, object]:
    return json.loads((out / "summary.json").read_text())


def _rows(out: Path) -> int:
    """Rows of trajectory.csv (the start and each pose)."""
    lines = (out / "trajectory.csv").read_text().splitlines()
    return sum(1 for line in lines if line and line[0].isdigit())


def test_ctrl_c_in_the_graph_search_keeps_the_sequential_optimum(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(dynamic_programming, "solve_path", interrupted)
    out = tmp_path / "res"
    argv = ["run", str(_scenario(tmp_path)), "--method", "dynamic_programming", "--out", str(out)]
    assert main(argv) == 130
    summary = _summary(out)
    assert summary["status"] == "interrupted" and summary["verified"]
    assert "during the graph search" in str(summary["message"])
    assert "sequential optimum (12 of 12 poses)" in str(summary["message"])
    assert summary["info"]["interrupted_during"] == "the graph search"  # type: ignore[index]
    assert _rows(out) == 13  # the start and the 12 poses


def test_ctrl_c_in_the_seed_keeps_the_poses_solved_so_far(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = sequential.SelfMotionStepSolver.solve_step
    calls = [0]

    def solve_step(self: object, step: object) -> object:
        calls[0] += 1
        if calls[0] == 6:
            raise KeyboardInterrupt
        return real(self, step)  # type: ignore[arg-type]

    monkeypatch.setattr(sequential.SelfMotionStepSolver, "solve_step", solve_step)
    out = tmp_path / "res"
    argv = ["run", str(_scenario(tmp_path)), "--method", "dynamic_programming", "--out", str(out)]
    assert main(argv) == 130
    summary = _summary(out)
    assert summary["status"] == "interrupted"
    assert 1 <= summary["solved_poses"] == _rows(out) - 1 < 12  # type: ignore[operator]
    assert "during the sequential seed" in str(summary["message"])
    assert summary["method"] == "dynamic_programming"


def test_sigint_once_poses_are_solved_leaves_a_folder_saying_so(
    tmp_path: Path,
) -> None:
    out = tmp_path / "res"
    env = {**os.environ, "PYTHONPATH": str(Path(redres.__file__).parents[1])}
    # Four turns of the paper's circle: the graph search, the refinement and the bound that
    # follow the seed's checkpoint take seconds, so the signal lands during them.
    argv = ["-m", "redres", "run", str(_scenario(tmp_path, 480)), "--method"]
    argv += ["dynamic_programming", "--out", str(out)]
    child = subprocess.Popen([sys.executable, *argv], env=env, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    checkpoint: dict[str, object] = {}
    while checkpoint.get("solved_poses") != 480 and time.monotonic() < deadline:
        time.sleep(0.05)  # the seed's checkpoint: every pose is solved
        if (out / "summary.json").exists():  # written by atomic renames: never half a file
            checkpoint = _summary(out)
    assert child.poll() is None, "the run ended before the signal could land"
    assert checkpoint["status"] == "interrupted" and checkpoint["solved_poses"] == 480
    assert str(checkpoint["message"]).startswith("in progress")
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130, err.decode()[-500:]
    summary = _summary(out)
    assert summary["status"] == "interrupted"
    assert summary["method"] == "dynamic_programming"
    assert "during" in str(summary["message"]), summary["message"]


def test_ctrl_c_in_a_urdf_arms_refinement_keeps_the_searched_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import redres.solvers.refine as refine
    from redres.scenario.file import builtin_text

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(refine, "refine_within_tolerance", interrupted)
    (tmp_path / "panda.toml").write_text(builtin_text("panda-circle"))
    out = tmp_path / "res"
    argv = ["run", str(tmp_path / "panda.toml"), "--method", "dynamic_programming"]
    assert main([*argv, "--set", "samples=24", "--out", str(out)]) == 130
    summary = _summary(out)
    assert summary["status"] == "interrupted" and summary["solved_poses"] == summary["poses"]
    assert "during the refinement" in str(summary["message"])


def test_ctrl_c_while_a_urdf_arms_layers_are_sampled_writes_a_folder_saying_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from redres.scenario.file import builtin_text
    from redres.solvers.global_path import spatial

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(spatial, "sample_layers", interrupted)
    (tmp_path / "panda.toml").write_text(builtin_text("panda-circle"))
    out = tmp_path / "res"
    argv = ["run", str(tmp_path / "panda.toml"), "--method", "dynamic_programming"]
    assert main([*argv, "--set", "samples=24", "--out", str(out)]) == 130
    summary = _summary(out)
    assert summary["status"] == "interrupted" and summary["solved_poses"] == 0
    assert "during the layers' sampling" in str(summary["message"])
    assert _rows(out) == 1  # the start alone
