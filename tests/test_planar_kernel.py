"""The compiled planar kernel: same constraints as the problem, same results compiled or not."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import redres
from redres.core.compiled import COMPILED
from redres.solvers.pattern_search import kernel
from redres.solvers.pattern_search.kernel_driver import pack_step

from .helpers import paper_text


@pytest.mark.parametrize("norm", [1, 2, "inf"])
def test_kernel_evaluates_the_problem_constraints(norm, rng) -> None:
    text = paper_text(steps=5).replace(
        "control_points = [[2, 0.5], [3, 0.5]]",
        "control_points = [[2, 0.5], [3, 0.25]]\nlinks = [1, 4]",
    )
    text += "\n[[obstacles]]\ncenter = [0.1, 0.15]\nradius = 0.02\n"
    problem = dataclasses.replace(redres.build_problem(redres.parse_scenario(text)), norm=norm)
    step = problem.step(2, problem.initial_joints + 0.01)
    data_f, data_i = pack_step(step)
    buffer = kernel.constraint_buffer(data_i)
    m = kernel.constraint_count(data_i)
    assert m == 3 + (2 + 2) * 2
    for q in rng.uniform(-np.pi, np.pi, size=(50, 4)):
        f = kernel.evaluate(q, data_f, data_i, buffer)
        np.testing.assert_allclose(buffer[:m], step.constraints(q), rtol=0, atol=1e-14)
        assert f == pytest.approx(float(step.objective(q)), abs=1e-14)


def test_kernel_and_numpy_backends_both_meet_the_poses() -> None:
    problem = redres.build_problem(redres.parse_scenario(paper_text(steps=6)))
    fast = redres.resolve(problem, options={"backend": "auto"})
    slow = redres.resolve(problem, options={"backend": "numpy"})
    assert fast.success and slow.success
    assert fast.total_displacement_l1 == pytest.approx(slow.total_displacement_l1, rel=0.02)


@pytest.mark.parametrize(
    "options",
    [
        {"poll_method": "gps_np1"},
        {"poll_order": "success"},
        {"complete_poll": True},
        {"vectorized": False},
        {"max_mesh_size": 0.01},
        {"mesh_tolerance": 1e-4},
    ],
    ids=lambda o: next(iter(o)),
)
def test_kernel_options_keep_poses_met(options) -> None:
    problem = redres.build_problem(redres.parse_scenario(paper_text(steps=3)))
    result = redres.resolve(problem, options=options)
    assert result.success, result.message
    scenario = redres.parse_scenario(paper_text(steps=3))
    assert redres.verify_trajectory(scenario, result.trajectory).ok


@pytest.mark.skipif(not COMPILED, reason="numba (the 'fast' extra) is not installed")
def test_compiled_and_interpreted_kernels_give_identical_bytes(tmp_path: Path) -> None:
    scenario = tmp_path / "s.toml"
    scenario.write_text(paper_text(steps=3))
    outputs = []
    for disable in ("0", "1"):
        out = tmp_path / f"out{disable}"
        env = dict(os.environ, NUMBA_DISABLE_JIT=disable)
        subprocess.run(
            [sys.executable, "-m", "redres", "run", str(scenario), "--out", str(out)],
            check=True,
            env=env,
            capture_output=True,
        )
        outputs.append((out / "trajectory.csv").read_bytes())
    assert outputs[0] == outputs[1]
