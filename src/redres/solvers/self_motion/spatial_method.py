"""Runners of ``self_motion`` and ``dynamic_programming`` for URDF arms.

Plain functions ``(problem, options, settings) -> Result`` so the method registry can name them
for the ``urdf`` robot kind (``Method.kind_runs``): the registry hands them URDF problems only.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from redres.core.result import Result
from redres.core.robot import FloatArray
from redres.methods.path_result import path_result
from redres.methods.registry import RunSettings
from redres.methods.sequential import solve_sequential
from redres.solvers.self_motion.options import (
    DynamicProgrammingOptions,
    SelfMotionOptions,
    parse_locked_joints,
    seed_method_names,
)
from redres.solvers.self_motion.spatial import SpatialSelfMotionStepSolver
from redres.spatial.problem import SpatialProblem
from redres.spatial.self_motion_param import SelfMotion


def _motion(
    problem: SpatialProblem, options: SelfMotionOptions | DynamicProgrammingOptions, seed: int
) -> SelfMotion:
    locked = parse_locked_joints(options.locked_joints)
    return SelfMotion(problem, locked, options.ik_backend, seed)


def run_spatial_self_motion(
    problem: SpatialProblem, options: SelfMotionOptions, settings: RunSettings
) -> Result:
    """Pose after pose, the global minimiser over every IK branch and redundant coordinate."""
    motion = _motion(problem, options, settings.seed)
    solver = SpatialSelfMotionStepSolver(motion, options)
    result = solve_sequential(
        problem,
        solver,
        "self_motion",
        keep_going=settings.keep_going,
        use_box=settings.use_box,
        on_step=settings.on_step,
    )
    info = {
        "ik": motion.backend,
        "locked_joints": motion.locked_summary,
        "redundant_coordinates": [c.name for c in motion.coordinates],
        "ik_calls": solver.ik_calls,
    }
    return dataclasses.replace(result, info={**result.info, **info})


def run_spatial_dynamic_programming(
    problem: SpatialProblem, options: DynamicProgrammingOptions, settings: RunSettings
) -> Result:
    """The whole path: shortest path over branches x samples, then refinement (global_path)."""
    from redres.solvers.global_path.spatial import solve_global_path

    start = time.perf_counter()
    motion = _motion(problem, options, settings.seed)
    phase = "the per-pose seeds"
    try:
        seeds, evaluations = _seeds(problem, motion, options, settings)
        phase = "the layers' sampling and the path search"
        result = solve_global_path(problem, motion, options, settings, seeds)
    except KeyboardInterrupt:
        # Ctrl-C or SIGTERM before the path search ended (it keeps its own path after): no
        # complete trajectory of its own yet, so the folder says so and holds the start.
        return path_result(
            problem,
            "dynamic_programming",
            np.asarray(problem.initial_joints, dtype=float)[None, :],
            use_box=options.use_step_box,
            start_time=start,
            interrupted=f"interrupted during {phase}: no pose solved yet (0 of "
            f"{problem.n_poses} poses)",
            info={"interrupted_during": phase, "trajectory_from": "no pose"},
        )
    return dataclasses.replace(
        result, function_evaluations=result.function_evaluations + evaluations
    )


def _seeds(
    problem: SpatialProblem,
    motion: SelfMotion,
    options: DynamicProgrammingOptions,
    settings: RunSettings,
) -> tuple[tuple[tuple[str, FloatArray], ...], int]:
    """The complete paths of the per-pose methods the options name (``sequential_seed``:
    ``self_motion`` on the same analytic IK, not with the numeric one; ``seed_methods``:
    others by name, default options), each run under the same step box, with the evaluations
    they took. A method that fails gives no seed."""
    from redres.solvers.refine.seeds import per_pose_seeds

    found: list[tuple[str, FloatArray]] = []
    evaluations = 0
    # With the numeric IK a whole sequential optimum costs many times the graph search (every
    # grid value of every pose from dozens of seeded starts): no seed of its own there.
    if options.sequential_seed and motion.backend == "eaik":
        solver = SpatialSelfMotionStepSolver(
            motion, SelfMotionOptions(use_step_box=options.use_step_box)
        )
        run = solve_sequential(problem, solver, "self_motion", use_box=options.use_step_box)
        evaluations += run.function_evaluations
        if run.success:
            found.append(("self_motion", run.trajectory[1:]))
    others, more = per_pose_seeds(
        problem,
        seed_method_names(options.seed_methods),
        settings.seed,
        problem.step_box(options.use_step_box),
    )
    found += others
    evaluations += more
    return tuple(found), evaluations
