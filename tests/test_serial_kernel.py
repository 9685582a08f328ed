"""The compiled pattern search on spatial arms: one evaluation equals the problem's own numbers.

The serial-chain evaluation of :mod:`redres.solvers.pattern_search.serial_kernel` is checked
against :meth:`SpatialProblem.check` (batched NumPy chain, :mod:`redres.spatial.distances`) at
seeded random configurations, with a sphere and a capsule obstacle, a free tool axis and a
prismatic joint; then a few poses solved through the kernel against the NumPy pattern search.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import redres
from redres.core.compiled import COMPILED
from redres.solvers.pattern_search import kernel as k
from redres.solvers.pattern_search import serial_kernel
from redres.spatial.obstacles import BoxObstacle, CapsuleObstacle, SphereObstacle
from redres.spatial.problem import SpatialProblem, build_spatial_problem
from redres.spatial.urdf import load_chain


def panda(free_axis: bool = False, tip: str = "panda_hand_tcp") -> SpatialProblem:
    scenario = redres.load_scenario("panda-circle")
    problem = build_spatial_problem(scenario)  # type: ignore[arg-type]
    obstacles = (
        SphereObstacle(center=(0.25, 0.18, 0.56), radius=0.05),
        CapsuleObstacle(start=(0.3, -0.2, 0.3), end=(0.4, 0.1, 0.7), radius=0.03),
    )
    chain = problem.spatial_chain
    if tip != "panda_hand_tcp":
        chain = load_chain(scenario.robot.urdf_path, "panda_link0", tip)  # type: ignore[attr-defined]
        links = np.minimum(problem.capsule_links, chain.n_joints)  # type: ignore[arg-type]
        problem = dataclasses.replace(problem, capsule_links=links)
        problem = dataclasses.replace(
            problem,
            robot=chain,
            chain=chain,
            initial_joints=np.append(problem.initial_joints, 0.02),
            step_bounds=None,
        )
    return dataclasses.replace(problem, obstacles=obstacles, free_axis=free_axis)


@pytest.mark.parametrize(
    ("free_axis", "tip"),
    [(False, "panda_hand_tcp"), (True, "panda_hand_tcp"), (False, "panda_leftfinger")],
    ids=["full", "free-axis", "prismatic"],
)
def test_one_evaluation_equals_the_problem_check(free_axis: bool, tip: str) -> None:
    problem = panda(free_axis, tip)
    chain = problem.spatial_chain
    step = problem.step(3, problem.initial_joints, use_box=False)
    packed = serial_kernel.pack_serial(step)
    assert packed is not None
    data_f, data_i = packed
    rng = np.random.default_rng(16)
    c = k.constraint_buffer(data_i)
    m = k.constraint_count(data_i)
    assert m == 2 + problem.capsule_radii.size * 2  # type: ignore[union-attr]
    for q in rng.uniform(chain.limits[:, 0], chain.limits[:, 1], (30, chain.n_joints)):
        f = k.evaluate(q, data_f, data_i, c)
        expected = problem.constraints(q[None], step.target)[0]
        np.testing.assert_allclose(c[:m], expected, rtol=0, atol=1e-12)
        assert f == pytest.approx(float(step.objective(q)), abs=1e-12)


def test_boxes_are_left_to_the_numpy_path() -> None:
    problem = dataclasses.replace(
        panda(), obstacles=(BoxObstacle(center=(0.3, 0.0, 0.3), size=(0.1, 0.1, 0.1)),)
    )
    assert serial_kernel.pack_serial(problem.step(1, problem.initial_joints)) is None


@pytest.mark.skipif(not COMPILED, reason="the kernel runs compiled only")
def test_kernel_and_numpy_pattern_search_agree_on_a_few_poses() -> None:
    scenario = redres.load_scenario("panda-circle")
    problem = build_spatial_problem(scenario)  # type: ignore[arg-type]
    problem = dataclasses.replace(problem, targets=problem.targets[:3])
    fast = redres.resolve(problem, "pattern_search")
    slow = redres.resolve(problem, "pattern_search", {"backend": "numpy"})
    assert fast.success and slow.success
    assert fast.total_displacement_l1 == pytest.approx(slow.total_displacement_l1, abs=1e-9)
    from redres.verify import verify_trajectory

    check = verify_trajectory(scenario, fast.trajectory, expect_complete=False)
    assert check.ok and check.poses_checked == 3


def test_a_problem_the_kernel_does_not_state_takes_the_numpy_path(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    problem = panda()
    step = problem.step(2, problem.initial_joints)
    assert serial_kernel.pack_serial(step) is not None
    original = SpatialProblem.constraints

    def with_an_extra_term(self: SpatialProblem, q: np.ndarray, target: np.ndarray) -> np.ndarray:
        c = original(self, q, target)
        return np.concatenate([c, -np.ones(c.shape[:-1] + (1,))], axis=-1)

    monkeypatch.setattr(SpatialProblem, "constraints", with_an_extra_term)
    assert serial_kernel.pack_serial(step) is None
