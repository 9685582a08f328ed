"""Registers ``self_motion`` (exact sequential optimum) and ``dynamic_programming`` (global).

Both use the closed-form self-motion of planar arms, meet the task exactly, and do not impose
the per-step box unless ``use_step_box`` is set (so the verifier does not check it).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.core.problem import StepProblem
from redres.core.result import Result, Status, StepRecord
from redres.core.robot import FloatArray
from redres.extras import FAST_SELF_MOTION, IK
from redres.methods.memory import dynamic_programming_bytes, require_memory
from redres.methods.path_result import path_result
from redres.methods.registry import Method, RunSettings, register, sequential_method, when_asked
from redres.methods.sequential import StepOutcome, describe_step, solve_sequential
from redres.planar.problem import PlanarProblem
from redres.planar.self_motion import SelfMotion, planar_self_motion
from redres.solvers.self_motion.grid import points_per_joint
from redres.solvers.self_motion.options import DynamicProgrammingOptions, SelfMotionOptions

if TYPE_CHECKING:  # the graph search (scipy's LP, Viterbi kernels) loads only when used
    from redres.solvers.global_path.planar import PathOutcome
    from redres.solvers.self_motion.planar import SelfMotionStepSolver


def _self_motion_solver(
    problem: PlanarProblem, options: SelfMotionOptions, rng: np.random.Generator
) -> SelfMotionStepSolver:
    """Per pose, the global minimiser of the step cost over the pose's self-motion."""
    # Imported here, as in the functions below: the compiled kernels (numba) load with the
    # first method that uses them, not with redres.
    from redres.solvers.self_motion.planar import SelfMotionStepSolver

    return SelfMotionStepSolver(planar_self_motion(problem.robot, "self_motion"), options, rng)


def _check_memory(
    problem: PlanarProblem, motion: SelfMotion, options: DynamicProgrammingOptions
) -> None:
    """Refuse, before any work, a path whose samples would not fit in memory."""
    r = motion.redundancy
    # r = 1: one chart per joint, each sampled at ``samples`` points, both elbow branches.
    n = problem.n_joints
    states = 2 * (n * options.samples if r == 1 else points_per_joint(r, options.samples) ** r)
    needed = dynamic_programming_bytes(problem.n_poses, states, n)
    hint = "use fewer poses or samples, or a sequential method (self_motion)"
    require_memory(f"dynamic_programming over {problem.n_poses:,} poses", needed, hint)


def run_dynamic_programming(
    problem: PlanarProblem, options: DynamicProgrammingOptions, settings: RunSettings
) -> Result:
    """The whole path at once: graph search over the self-motion samples, then refinement.

    ``keep_going`` has no effect: a global search has no "next pose" to carry on from when a
    pose cannot be reached; the result stops before it, as the sequential methods do.
    """
    from redres.solvers.global_path.planar import solve_path

    motion = planar_self_motion(problem.robot, "dynamic_programming")
    _check_memory(problem, motion, options)
    start = time.perf_counter()
    seed_result = _sequential_seed(problem, motion, options, settings)
    if seed_result is not None and seed_result.status is Status.INTERRUPTED:
        return _stopped(seed_result, "the sequential seed", "the poses it solved", start)
    seed = None if seed_result is None or not seed_result.success else seed_result.trajectory[1:]
    seed_evaluations = 0 if seed_result is None else seed_result.function_evaluations
    phase = "the graph search"
    try:
        path = solve_path(problem, motion, options, options.samples, seed)
        info: dict[str, Any] = {"resolution": _resolution(path, options), "total": path.total}
        info["grid_total"] = path.grid_total
        evaluations = path.evaluations + seed_evaluations
        half = max(4, options.samples // 2)
        r = motion.redundancy
        same = points_per_joint(r, half) == points_per_joint(r, options.samples)
        if options.check_halved and not same:
            phase = "the halved-grid check"
            halved = solve_path(problem, motion, options, half, seed)
            evaluations += halved.evaluations
            info["halved"] = {"resolution": _resolution(halved, options), "total": halved.total}
            info["halved"]["grid_total"] = halved.grid_total
        elif options.check_halved:
            info["halved"] = "same grid: too few samples per joint to halve"
        if options.refine and path.unreachable_pose is None:
            phase = "the refinement"
            path = _refined(problem, path, options, info)
        if options.refine and options.seed_methods:
            phase = "the per-pose seeds"
            path, more = _seeded(problem, path, options, settings, info)
            evaluations += more
    except KeyboardInterrupt:
        # Ctrl-C or SIGTERM: the best complete trajectory there is (the graph search's once it
        # has ended, else the sequential optimum), else the poses the seed solved.
        if phase != "the graph search" and path.unreachable_pose is None:
            best = path_result(
                problem,
                "dynamic_programming",
                path.trajectory,
                use_box=options.use_step_box,
                start_time=start,
                evaluations=seed_evaluations + path.evaluations,
                times_s=0.0,
                info={"resolution": _resolution(path, options), "total": path.total},
            )
            return _stopped(best, phase, "the graph search's path, unrefined", start)
        if seed_result is not None and seed_result.trajectory.shape[0] > 1:
            what = "the sequential optimum" if seed is not None else "the poses it solved"
            return _stopped(seed_result, phase, what, start)
        initial = np.asarray(problem.initial_joints, dtype=float)[None, :]
        nothing = path_result(
            problem, "dynamic_programming", initial, use_box=options.use_step_box, start_time=start
        )
        return _stopped(nothing, phase, "no pose", start)
    result = path_result(
        problem,
        "dynamic_programming",
        path.trajectory,
        use_box=options.use_step_box,
        start_time=start,
        evaluations=evaluations,
        attempt=_unreachable_record(problem, path, options),
        info=info,
    )
    if result.success:
        try:
            bound = _lower_bound(problem, path.trajectory, options, info)
        except KeyboardInterrupt:
            # Ctrl-C in the bound's branch-and-bound: the path is complete, keep it, with the
            # displacement bound (milliseconds).
            bound = _lower_bound(problem, path.trajectory, options, info, 0.0)
            result = dataclasses.replace(result, info={**info, "lower_bound": bound})
            return _stopped(
                result, "the lower bound", "complete, the bound the displacement's", start
            )
        result = dataclasses.replace(result, info={**info, "lower_bound": bound})
    return dataclasses.replace(result, wall_time_s=time.perf_counter() - start)


def _stopped(result: Result, phase: str, what: str, start: float) -> Result:
    """``result`` as the interrupted run's: its message and ``info`` say where it stopped."""
    poses = result.trajectory.shape[0] - 1
    where = f"interrupted during {phase}: the trajectory is {what} ({poses} of {result.n_poses} "
    return dataclasses.replace(
        result,
        method="dynamic_programming",
        status=Status.INTERRUPTED,
        message=where + "poses)",
        failed_pose=None,
        wall_time_s=time.perf_counter() - start,
        info={**result.info, "interrupted_during": phase, "trajectory_from": what},
    )


def _lower_bound(
    problem: PlanarProblem,
    trajectory: FloatArray,
    options: DynamicProgrammingOptions,
    info: dict[str, Any],
    work_per_pose: float | None = None,
) -> dict[str, Any]:
    """The proven bound of the least Σ|Δq| (:mod:`redres.bounds`) against this path's
    (``work_per_pose``: instead of the option's)."""
    from redres.bounds import lower_bound_info

    total = float(np.sum(np.abs(np.diff(trajectory, axis=0))))  # continuous rows: wrapped steps
    exact = info.get("exact_tracking_total", info.get("total")) if problem.norm == 1 else None
    return lower_bound_info(
        problem,
        total,
        options.gap,
        options.bound_time_s,
        exact_total=exact,
        stride=options.bound_stride,
        cells_per_turn=options.bound_cells,
        work=(options.bound_work_per_pose if work_per_pose is None else work_per_pose)
        * problem.n_poses,
    )


def _refined(
    problem: PlanarProblem,
    path: PathOutcome,
    options: DynamicProgrammingOptions,
    info: dict[str, Any],
) -> PathOutcome:
    """The exact-tracking optimum refined inside the pose tolerance (:mod:`redres.solvers.refine`);
    ``info`` keeps the exact-tracking total and the gain."""
    from redres.solvers.refine import refine_within_tolerance

    refined = refine_within_tolerance(
        problem, path.trajectory[1:], options.refine_iterations, options.use_step_box
    )
    info["exact_tracking_total"] = path.total
    info["refinement"] = refined.summary()
    info["refinement_gain"] = path.total - refined.total
    info["total"] = refined.total
    trajectory = np.vstack([path.trajectory[:1], refined.trajectory])
    return dataclasses.replace(path, trajectory=trajectory, total=refined.total)


def _seeded(
    problem: PlanarProblem,
    path: PathOutcome,
    options: DynamicProgrammingOptions,
    settings: RunSettings,
    info: dict[str, Any],
) -> tuple[PathOutcome, int]:
    """The path, or a per-pose method's (``seed_methods``) refined inside the tolerance where
    that is cheaper (:mod:`redres.solvers.refine.seeds`); the evaluations the seeds took."""
    from redres.solvers.refine import refine_within_tolerance
    from redres.solvers.refine.seeds import per_pose_seeds
    from redres.solvers.self_motion.options import seed_method_names

    box = problem.step_box(options.use_step_box)
    seeds, evaluations = per_pose_seeds(
        problem, seed_method_names(options.seed_methods), settings.seed, box
    )
    start = path.trajectory[:1]
    info["seed_totals"] = {}
    for name, seed_path in seeds:
        refined = refine_within_tolerance(
            problem, seed_path, options.refine_iterations, options.use_step_box
        )
        info["seed_totals"][name] = refined.start_total
        complete = path.unreachable_pose is None and path.trajectory.shape[0] == problem.n_poses + 1
        if not complete or refined.total < path.total:
            info["refined_from"] = name
            info["total"] = refined.total
            trajectory = np.vstack([start, refined.trajectory])
            path = dataclasses.replace(
                path, trajectory=trajectory, total=refined.total, unreachable_pose=None
            )
    return path, evaluations


def _sequential_seed(
    problem: PlanarProblem,
    motion: SelfMotion,
    options: DynamicProgrammingOptions,
    settings: RunSettings,
) -> Result | None:
    """The exact sequential optimum (``None`` without ``sequential_seed``): its path, when it
    succeeds, is a candidate start for the refinement. Its poses are reported to
    ``settings.on_step`` as they come, so a run interrupted here keeps them.

    With it the global method is never worse than the sequential one: with r ≥ 2 the grid is
    coarse, and for the ∞-norm the graph search's path can refine to a worse local optimum.
    """
    if not options.sequential_seed:
        return None
    from redres.solvers.self_motion.planar import SelfMotionStepSolver

    solver = SelfMotionStepSolver(
        motion,
        SelfMotionOptions(use_step_box=options.use_step_box),
        np.random.default_rng(settings.seed),
    )
    box = options.use_step_box
    return solve_sequential(
        problem, solver, "dynamic_programming", use_box=box, on_step=settings.on_step
    )


def _resolution(path: PathOutcome, options: DynamicProgrammingOptions) -> dict[str, Any]:
    return {
        "samples_per_pose": path.states_per_pose,
        "feasible_samples_max": path.feasible_states,
        "grid_spacing_deg": math.degrees(path.grid_spacing),
        "band_deg": path.band,
        "tube_levels": path.levels,
        "lp_iterations": path.lp_iterations,
        "refined_from": "sequential optimum" if path.seeded else "graph search",
    }


def _unreachable_record(
    problem: PlanarProblem, path: PathOutcome, options: DynamicProgrammingOptions
) -> StepRecord | None:
    """The record of the pose no path reaches (``None`` when the path is complete), checked
    like the sequential methods' (strict feasibility)."""
    if path.unreachable_pose is None:
        return None
    index = path.unreachable_pose
    step = problem.step(index, path.trajectory[-1], use_box=options.use_step_box)
    record = describe_step(step, _unreachable(problem, step, options), 0.0)
    if record.met:  # feasible off the search's grid: the grid was too coarse for this pose
        record = dataclasses.replace(
            record,
            met=False,
            message=f"no feasible configuration on the search grid ({path.states_per_pose} "
            "samples per pose); more samples may find one",
        )
    return record


def _unreachable(
    problem: PlanarProblem, step: StepProblem, options: DynamicProgrammingOptions
) -> StepOutcome:
    """Why no path reaches a pose: no feasible configuration on a whole-turn scan from the
    last pose reached, or (with the box) none within the box."""
    from redres.solvers.self_motion.samples import PoseSampler, infeasible_outcome

    motion = planar_self_motion(problem.robot, "dynamic_programming")
    sampler = PoseSampler(motion, problem, step.target, step.q_prev, step.lower, step.upper)
    r = motion.redundancy
    per_joint = points_per_joint(r, options.samples)
    axes = [step.q_prev[j] + np.linspace(-np.pi, np.pi, per_joint) for j in range(r)]
    params = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, r)
    samples = sampler.both_branches(params)
    if not np.any(samples.feasible):
        return infeasible_outcome(sampler, samples, samples.feasible.size)
    # Feasible configurations exist, so the path search lost them only through the box.
    best = np.unravel_index(int(np.argmin(samples.cost)), samples.cost.shape)
    within = "the step limit max_step_deg" if problem.max_step is not None else "the per-step box"
    return StepOutcome(samples.q[best], 0, 0, f"no path reaches this pose within {within}")


def _run_spatial_self_motion(
    problem: Any, options: SelfMotionOptions, settings: RunSettings
) -> Result:
    """``self_motion`` on a URDF arm (imported on first use: the spatial modules and their
    extras load only with a spatial run)."""
    from redres.solvers.self_motion.spatial_method import run_spatial_self_motion

    return run_spatial_self_motion(problem, options, settings)


def _run_spatial_dynamic_programming(
    problem: Any, options: DynamicProgrammingOptions, settings: RunSettings
) -> Result:
    """``dynamic_programming`` on a URDF arm (imported on first use, as above)."""
    from redres.solvers.self_motion.spatial_method import run_spatial_dynamic_programming

    return run_spatial_dynamic_programming(problem, options, settings)


def _build_ahead_of_time() -> object:
    """Build the kernels' ahead-of-time module if it is missing (:func:`.aot.ensure_built`)."""
    from redres.solvers.self_motion.aot import ensure_built

    return ensure_built()


register(
    Method(
        "self_motion",
        SelfMotionOptions,
        sequential_method("self_motion", _self_motion_solver),
        "exact sequential optimum: per pose, the best configuration of the whole self-motion",
        kinds=frozenset({"planar", "urdf"}),
        extras=(FAST_SELF_MOTION, IK),
        step_box=when_asked,
        kind_runs={"urdf": _run_spatial_self_motion},
        ahead_of_time=_build_ahead_of_time,
    )
)
register(
    Method(
        "dynamic_programming",
        DynamicProgrammingOptions,
        run_dynamic_programming,
        "global optimum of the total joint motion: graph search over self-motion samples",
        kinds=frozenset({"planar", "urdf"}),
        extras=(FAST_SELF_MOTION, IK),
        step_box=when_asked,
        kind_runs={"urdf": _run_spatial_dynamic_programming},
    )
)
