"""One planar configuration's check in Python floats: the NumPy path's numbers, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import redres
from redres.planar import scalar_check
from tests.helpers import needs_libm_trig, paper_text


def problems() -> list[redres.Problem]:
    paper = redres.build_problem(redres.load_scenario("paper-circle"))
    text = paper_text(steps=5).replace(
        "control_points = [[2, 0.5], [3, 0.5]]",
        "control_points = [[1, 0.0], [2, 0.5], [3, 0.25]]\nlinks = [1, 4]",
    )
    text += "\n[[obstacles]]\ncenter = [0.1, 0.15]\nradius = 0.02\n"
    links = redres.build_problem(redres.parse_scenario(text))
    bare = dataclasses.replace(paper, obstacles=())
    seven = redres.PlanarRobot(np.linspace(0.05, 0.11, 7), np.array([0.01, -0.02]))
    return [paper, links, bare, dataclasses.replace(links, robot=seven)]


@needs_libm_trig
def test_scalar_check_gives_the_numpy_paths_bits(monkeypatch) -> None:
    rng = np.random.default_rng(8)
    for problem in problems():
        n = problem.n_joints
        for _ in range(300):
            q = rng.uniform(-8.0, 8.0, n) * rng.choice([1.0, 1e-3])
            target = problem.targets[rng.integers(problem.n_poses)]
            assert scalar_check.applies(problem, q)
            fast = problem.check(q, target)
            with monkeypatch.context() as patch:
                patch.setattr(scalar_check, "applies", lambda *_: False)
                slow = problem.check(q, target)
                assert np.array_equal(problem.constraints(q, target), slow[2])
            for a, b in zip(fast, slow, strict=True):
                assert a.shape == b.shape and a.dtype == b.dtype
                assert np.array_equal(a, b)


@pytest.mark.parametrize(
    "q", [np.array([0.1, np.nan, 0.2, 0.3]), np.zeros((2, 4)), np.zeros(4, dtype=np.float32)]
)
def test_other_inputs_take_the_numpy_path(paper_problem, q) -> None:
    assert not scalar_check.applies(paper_problem, q)
