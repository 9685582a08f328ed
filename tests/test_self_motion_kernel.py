"""The compiled kernels of ``self_motion`` and ``dynamic_programming``: the same bits as the
NumPy paths, compiled or not."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import redres
from redres.core.problem import Problem
from redres.planar.self_motion import SelfMotion
from redres.solvers.global_path import graph as viterbi
from redres.solvers.self_motion import fast_samples, zoom
from redres.solvers.self_motion.options import SelfMotionOptions
from redres.solvers.self_motion.planar import SelfMotionStepSolver
from redres.solvers.self_motion.samples import PoseSampler, Samples
from tests.helpers import needs_libm_trig, paper_text

FIELDS = ("q", "cost", "feasible", "reachable", "clearance")


def variants() -> Iterator[tuple[str, Problem]]:
    """paper-circle, and variants that reach every branch of the kernels."""
    paper = redres.build_problem(redres.load_scenario("paper-circle"))
    yield "paper", paper
    text = paper_text(steps=5).replace(
        "control_points = [[2, 0.5], [3, 0.5]]",
        "control_points = [[2, 0.5], [3, 0.25]]\nlinks = [1, 4]",
    )
    text += "\n[[obstacles]]\ncenter = [0.1, 0.15]\nradius = 0.02\n"
    links = redres.build_problem(redres.parse_scenario(text))
    for norm in (1, 2, "inf"):
        yield f"links-norm{norm}", dataclasses.replace(links, norm=norm)
    limits = np.array([[-3.0, 3.0], [-2.5, 6.0], [-np.inf, np.inf], [-1.0, 7.0]])
    limited = dataclasses.replace(paper.robot, limits=limits)
    yield "limits", dataclasses.replace(paper, robot=limited)
    yield (
        "no-obstacles",
        dataclasses.replace(paper, obstacles=()),
    )
    five = redres.PlanarRobot(np.array([0.12, 0.1, 0.1, 0.08, 0.05]))
    targets = five.end_effector_pose(np.random.default_rng(5).uniform(-3, 3, (6, 5)))
    yield (
        "five-joints",
        dataclasses.replace(paper, robot=five, targets=targets, initial_joints=np.full(5, 0.3)),
    )


def evaluated(sampler: PoseSampler, enabled: bool, rng: np.random.Generator) -> list[Samples]:
    """Both entry points of the sampler on random samples, with the kernels on or off."""
    fresh = dataclasses.replace(sampler)  # a new instance: the kernel choice is cached
    n = sampler.motion.robot.n_joints
    default = sampler.motion.free_joints == (n - 3, n - 2, n - 1)
    assert (fresh._packed is not None) == (enabled and default)
    assert (fresh._constants is not None) == enabled
    r = sampler.motion.redundancy
    params = sampler.reference[:r] + rng.uniform(-np.pi, np.pi, (3, 40, r))
    branch = rng.integers(0, 2, (3, 1))
    # (M, r) takes the scan's flat path, (..., M, r) the general broadcasting one.
    pairs, general = fresh.both_branches(params[0]), fresh.both_branches(params)
    return [pairs, general, fresh.one_branch(params, branch)]


@needs_libm_trig
@pytest.mark.parametrize("tie_break", ["none", "redundant_joints", "euclidean"])
def test_kernels_give_the_numpy_paths_bits(tie_break, monkeypatch) -> None:
    rng = np.random.default_rng(11)
    feasible = infeasible = 0
    for name, problem in variants():
        n = problem.n_joints
        for trial in range(8):
            # The default chart (the whole evaluation compiled), then others (after the
            # closed form).
            free = [(n - 3, n - 2, n - 1), (0, 1, 2), (0, 2, n - 1), (1, 2, n - 1)][trial % 4]
            motion = SelfMotion(problem.robot).chart(free)
            reference = problem.initial_joints + rng.normal(size=n)
            target = problem.targets[trial % problem.n_poses]
            limits = problem.robot.joint_limits
            lower = np.full(n, -np.inf) if limits is None else limits[:, 0].copy()
            upper = np.full(n, np.inf) if limits is None else limits[:, 1].copy()
            if trial % 2:  # the per-step box
                lower = np.maximum(lower, reference - 0.5)
                upper = np.minimum(upper, reference + 0.5)
            sampler = PoseSampler(motion, problem, target, reference, lower, upper, tie_break)
            seed = int(rng.integers(1 << 30))
            runs = []
            for enabled in (True, False):
                monkeypatch.setattr(fast_samples, "ENABLED", enabled)
                runs.append(evaluated(sampler, enabled, np.random.default_rng(seed)))
            for fast, slow in zip(*runs, strict=True):
                feasible += int(np.count_nonzero(slow.feasible))
                infeasible += int(np.count_nonzero(~slow.feasible))
                for field in FIELDS:
                    a, b = getattr(fast, field), getattr(slow, field)
                    assert a.shape == b.shape and a.dtype == b.dtype, (name, field)
                    assert np.array_equal(a, b, equal_nan=True), (name, field)
    assert feasible > 200 and infeasible > 200  # both outcomes were compared


def test_other_robots_and_long_arms_take_the_numpy_path(paper_problem) -> None:
    q0 = paper_problem.initial_joints
    eight = redres.PlanarRobot(np.full(8, 0.05))
    problem = dataclasses.replace(paper_problem, robot=eight)
    sampler = PoseSampler(SelfMotion(eight), problem, problem.targets[0], np.zeros(8), q0, q0)
    assert sampler._packed is None and sampler._constants is None


@needs_libm_trig
def test_kernels_give_the_numpy_paths_bits_for_all_poses_at_once(monkeypatch) -> None:
    """As dynamic_programming samples: targets ``(N, 1, 3)``, parameters per pose or shared."""
    rng = np.random.default_rng(4)
    for name, problem in variants():
        motion, n = SelfMotion(problem.robot), problem.n_joints
        r = n - 3
        start = problem.initial_joints
        sampler = PoseSampler(
            motion, problem, problem.targets[:, None, :], start, np.full(n, -9.0), np.full(n, 9.0)
        )
        shared = start[:r] + rng.uniform(-np.pi, np.pi, (30, r))
        per_pose = start[:r] + rng.uniform(-np.pi, np.pi, (problem.n_poses, 30, r))
        branches = rng.integers(0, 2, (problem.n_poses, 1))
        runs = []
        for enabled in (True, False):
            monkeypatch.setattr(fast_samples, "ENABLED", enabled)
            fresh = dataclasses.replace(sampler)
            assert (fresh._packed is not None) == enabled
            runs.append([fresh.both_branches(shared), fresh.one_branch(per_pose, branches)])
        for fast, slow in zip(*runs, strict=True):
            for field in FIELDS:
                a, b = getattr(fast, field), getattr(slow, field)
                assert a.shape == b.shape and a.dtype == b.dtype, (name, field)
                assert np.array_equal(a, b, equal_nan=True), (name, field)


def run_bytes(tmp_path: Path, name: str, env: dict[str, str]) -> bytes:
    scenario = tmp_path / "s.toml"
    scenario.write_text(paper_text(steps=4))
    out = tmp_path / name
    subprocess.run(
        [sys.executable, "-m", "redres", "run", str(scenario), "--method", "self_motion"]
        + ["--out", str(out)],
        check=True,
        env=dict(os.environ, **env),
        capture_output=True,
    )
    return (out / "trajectory.csv").read_bytes()


@needs_libm_trig
@pytest.mark.skipif(not fast_samples.HAVE_NUMBA, reason="numba (the 'fast' extra) is not installed")
def test_compiled_kernels_and_the_numpy_path_give_identical_bytes(tmp_path: Path) -> None:
    # Under NUMBA_DISABLE_JIT=1 the self-motion methods take their NumPy path (HAVE_NUMBA).
    compiled = run_bytes(tmp_path, "compiled", {"NUMBA_DISABLE_JIT": "0"})
    assert compiled == run_bytes(tmp_path, "numpy", {"NUMBA_DISABLE_JIT": "1"})


@needs_libm_trig
@pytest.mark.parametrize("method", ["self_motion", "dynamic_programming"])
def test_kernels_and_numpy_path_give_identical_trajectories(method: str, monkeypatch) -> None:
    problem = redres.build_problem(redres.parse_scenario(paper_text(steps=6)))
    fast = redres.resolve(problem, method)
    # Every compiled stage off: samples, zoom brackets and the Viterbi relaxation.
    monkeypatch.setattr(fast_samples, "ENABLED", False)
    monkeypatch.setattr(zoom, "HAVE_NUMBA", False)
    monkeypatch.setattr(viterbi, "COMPILED", False)
    slow = redres.resolve(problem, method)
    assert fast.success and slow.success
    assert np.array_equal(fast.trajectory, slow.trajectory)
    assert fast.function_evaluations == slow.function_evaluations


@pytest.mark.parametrize("norm", [1, 2, "inf"])
@pytest.mark.parametrize("box", [False, True])
def test_compiled_viterbi_gives_the_numpy_paths_bits(norm, box, monkeypatch) -> None:
    rng = np.random.default_rng(3)
    n_poses, n_states, n = 7, 60, 4
    q = rng.uniform(-7.0, 7.0, (n_poses, n_states, n))
    q[:, ::3] = q[:, 1::3] + 1e-3  # near ties
    feasible = rng.random((n_poses, n_states)) < 0.7
    wraps = np.array([True, False, True, True])
    step_box = np.full(n, 2.5) if box else None
    cost = viterbi.StepCost(norm, wraps, step_box)
    table = rng.integers(0, n_states + 1, (n_states, 9))  # n_states: the sentinel
    index = rng.permutation(n_states)
    lo = rng.integers(0, n_states, n_states)
    hi = np.minimum(lo + rng.integers(0, 12, n_states), n_states)  # some lists empty
    ranges = viterbi.NeighbourRanges(index, lo, hi, n_states)
    for neighbours in (None, table, [None] + [table] * (n_poses - 1), [None] + [ranges] * 6):
        solutions = []
        for compiled in (True, False):
            monkeypatch.setattr(viterbi, "COMPILED", compiled)
            solutions.append(viterbi.shortest_path(q[0, 0], q, feasible, cost, neighbours))
        fast, slow = solutions
        assert np.array_equal(fast.states, slow.states)
        assert np.array_equal(fast.step_costs, slow.step_costs)
        assert fast.unreachable_pose == slow.unreachable_pose
        for i in range(1, n_poses):  # every Bellman step, not only the path it leads to
            value = rng.uniform(0.0, 5.0, n_states)
            value[rng.random(n_states) < 0.2] = np.inf
            one = (
                None
                if neighbours is None
                else neighbours[1]
                if isinstance(neighbours, list)
                else table
            )
            relaxed = []
            for compiled, interpreted in ((True, False), (False, False), (True, True)):
                monkeypatch.setattr(viterbi, "COMPILED", compiled)
                if interpreted:  # the kernel as plain Python (it is plain Python without numba)
                    python = getattr(viterbi.relax_kernel, "py_func", viterbi.relax_kernel)
                    monkeypatch.setattr(viterbi, "relax_kernel", python)
                relaxed.append(viterbi._relax(value, q[i - 1], q[i], cost, one, feasible[i]))
                monkeypatch.undo()
            for other in relaxed[1:]:
                for a, b in zip(relaxed[0], other, strict=True):
                    assert a.dtype == b.dtype and np.array_equal(a, b)


def test_compiled_zoom_makes_the_numpy_paths_choices(monkeypatch) -> None:
    rng = np.random.default_rng(9)
    offsets = rng.uniform(-0.3, 0.3, 6)

    def cost(x: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        value = np.abs(np.sin(3.0 * x + offsets[rows, None])) + 0.1 * x * x
        value = np.where(np.cos(40.0 * x) > 0.8, np.inf, value)  # infeasible stripes
        value[rows == 2, ::7] = np.nan
        return value, np.stack([x, 2.0 * x, value], axis=-1)

    centers = rng.uniform(-1.0, 1.0, 6)
    values, payload = cost(centers[:, None], np.arange(6))
    results = []
    for compiled in (True, False):
        monkeypatch.setattr(zoom, "HAVE_NUMBA", compiled)
        results.append(
            zoom.zoom_minimize(cost, centers, values[:, 0], payload[:, 0], 0.05, 1e-9, 9)
        )
    for a, b in zip(*results, strict=True):
        assert np.array_equal(a, b, equal_nan=True)


@needs_libm_trig
@pytest.mark.parametrize("tie_break", ["none", "redundant_joints"])
def test_compiled_scalar_solve_gives_the_numpy_paths_steps(tie_break, monkeypatch) -> None:
    rng = np.random.default_rng(12)
    options = SelfMotionOptions(tie_break=tie_break)
    bounded = solved = unmet = 0
    for name, problem in variants():
        n = problem.n_joints
        if n != 4:  # the scalar solve: one redundant joint
            continue
        solver = SelfMotionStepSolver(SelfMotion(problem.robot), options)
        for trial in range(6):
            reference = problem.initial_joints + rng.normal(size=n)
            target = problem.targets[trial % problem.n_poses]
            limits = problem.robot.joint_limits
            lower = np.full(n, -np.inf) if limits is None else limits[:, 0].copy()
            upper = np.full(n, np.inf) if limits is None else limits[:, 1].copy()
            if trial % 2:  # the per-step box: a grid over the bounds, not a whole turn
                lower = np.maximum(lower, reference - 0.5)
                upper = np.minimum(upper, reference + 0.5)
                bounded += 1
            outcomes = []
            for enabled in (True, False):
                monkeypatch.setattr(fast_samples, "ENABLED", enabled)
                sampler = PoseSampler(
                    solver.motion, problem, target, reference, lower, upper, tie_break
                )
                assert (sampler._packed is not None) == enabled
                outcomes.append(solver._solve_scalar(sampler))
            fast, slow = outcomes
            assert np.array_equal(fast.q, slow.q), (name, trial)
            assert (fast.evaluations, fast.iterations) == (slow.evaluations, slow.iterations)
            assert fast.message == slow.message
            solved += not slow.message
            unmet += bool(slow.message)
    assert bounded and solved >= 10 and unmet  # both outcomes were compared
