r"""``dynamic_programming`` for URDF arms: the global optimum over branches × samples, refined.

.. math::

    \min_{q_1..q_N} \sum_i \|q_i - q_{i-1}\|_p \quad\text{s.t.}\quad
    q_i \in \{q_k(s) : s \in \text{grid},\ k \text{ a branch}\},\ \text{limits},\ d \ge d_0

1. **Layers**: every pose is sampled on one grid of the redundant coordinates
   (:mod:`~redres.spatial.self_motion_param`: ``samples`` per turn, anchored at the initial
   configuration's coordinates), every IK branch of every sample, infeasible ones kept out.
   The layers are independent: :mod:`~redres.solvers.global_path.layers` spreads them over local
   processes or a dask cluster, with the same bytes as one process.
2. **Shortest path** (:func:`~.graph.layered_path` on a grid band, ``grid.band_table``):
   predecessors within ±``band_deg`` of each coordinate (the first step, from q_0, is free;
   a pose the band cuts off is retried with every transition). Exact over the grid: it
   equals brute force.
3. **Exact-tracking tubes**: around the path, ``2·refine_width·4 + 1`` samples per coordinate
   across ±``refine_width`` spacings, every branch, any-to-any transitions
   (:func:`~.graph.layered_path`, dense); the spacing shrinks 4× a level until
   ``refine_levels`` or ``tolerance``. The old path is in every tube, so the total never rises:
   that is the *exact-tracking optimum* reported in ``Result.info``.
4. **Refinement inside the tolerance** (``refine``, :mod:`redres.solvers.refine`): every pose
   at once, pose tolerance, clearance, limits (and the box) as constraints; never worse,
   never infeasible. Its path is the result. A path longer than ``REFINE_WHOLE`` poses is
   refined window after window (:func:`refine_in_windows`): one linear programme's cost grows
   faster than its pose count, a window's does not grow with the path.
5. **Seeds**: the complete paths of per-pose methods (``sequential_seed``: ``self_motion``'s;
   ``seed_methods``: others, e.g. ``slsqp``) are candidate starts of step 4 beside the
   exact-tracking path, and the cheapest is refined (with ``refine = false`` a seed is the
   result only where the grid found no path). So the total is at most each seed's,
   and a path the grid cannot follow (a step limit finer than its spacing) is still found
   when a per-pose method finds one. ``Result.info`` names the start (``refined_from``) and
   every seed's total.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.core.angles import continuous_path
from redres.core.problem import step_norm
from redres.core.result import Result, Status
from redres.core.robot import FloatArray
from redres.methods.path_result import path_result
from redres.methods.registry import RunSettings
from redres.solvers.global_path.bridge import Found, bridge_path, feasible_nodes
from redres.solvers.global_path.graph import StepCost, layered_path
from redres.solvers.global_path.layers import sample_layers
from redres.solvers.self_motion.grid import band_table
from redres.solvers.self_motion.options import DynamicProgrammingOptions
from redres.spatial.problem import SpatialProblem
from redres.spatial.self_motion_param import SelfMotion, grid_points

if TYPE_CHECKING:
    from redres.solvers.refine import Refinement

_TUBE_FACTOR = 4
"""Spacing ratio between tube levels."""
_TUBE_GAIN = 1e-3
"""[rad]: a tube level that lowers the total by less ends the exact-tracking zoom (the
refinement inside the tolerance follows, so finer exact-tracking digits would not change the
result, only the reported exact-tracking optimum)."""


def solve_global_path(
    problem: SpatialProblem,
    motion: SelfMotion,
    options: DynamicProgrammingOptions,
    settings: RunSettings,
    seeds: tuple[tuple[str, FloatArray], ...] = (),
) -> Result:
    """Steps 1-4 of the module docstring.

    Args:
        seeds: complete feasible paths ``(N, n)`` of per-pose methods, by name (step 5 of the
            module docstring): the refinement starts from the cheapest of them and the
            exact-tracking path, so the result is never worse than any of them.
    """
    start_time = time.perf_counter()
    q0 = np.asarray(problem.initial_joints, dtype=float)
    anchor = motion.coordinates_of(q0, problem.targets[0])
    box = problem.step_box(options.use_step_box)
    axes = motion.grid_axes(options.samples, anchor)
    shape = tuple(a.size for a in axes)
    grid = grid_points(axes)
    t0 = time.perf_counter()
    layers, feasible = sample_layers(problem, motion, options, grid, q0, settings.seed)
    calls_after_sampling = motion.ik_calls
    sampling_s = time.perf_counter() - t0
    cost = StepCost(problem.norm, motion.wrapping, box)
    spacing = [float(a[1] - a[0]) if a.size > 1 else 1.0 for a in axes]
    periodic = tuple(c.periodic for c in motion.coordinates)
    band = tuple(max(1, math.ceil(math.radians(options.band_deg) / h - 1e-9)) for h in spacing)
    t0 = time.perf_counter()
    # Every layer on the same (G, K) states, g·K + k; a pose with fewer branches is padded.
    branches = [layer.shape[1] for layer in layers]
    k = max(branches, default=1)
    states = layers  # padded in place: one copy of the layers in memory, not two
    for i, layer in enumerate(layers):
        states[i] = _padded(layer, k)
    del layers
    masks = [_padded(ok[..., None], k)[..., 0].astype(bool) for ok in feasible]
    path = layered_path(
        q0, states, masks, cost, band_table(shape, periodic, band, k), retry_dense=False
    )
    if path.unreachable_pose is not None:  # the band may cut a pose off: every transition
        full = tuple(m // 2 if p else m - 1 for m, p in zip(shape, periodic, strict=True))
        path = layered_path(
            q0, states, masks, cost, band_table(shape, periodic, full, k), retry_dense=False
        )
    reached = len(path.states)
    coords = np.array([grid[s // k] for s in path.states])
    configs = np.array([states[i][s] for i, s in enumerate(path.states)]).reshape(
        -1, problem.n_joints
    )
    bridge: Found | None = None
    if path.unreachable_pose is not None:  # finer samples where no grid node is reached
        found = bridge_path(
            problem,
            motion,
            feasible_nodes(states, masks, grid, k),
            np.array(spacing),
            cost,
            q0,
            anchor,
            q0,
        )
        bridge = found.found
        if found.reached > reached:
            reached, coords, configs = found.reached, found.coords, found.configs
    search_s = time.perf_counter() - t0
    trajectory = continuous_path(q0, configs, motion.wrapping)[1:]
    grid_total = _total(problem, q0, trajectory)
    info: dict[str, Any] = {
        "ik": motion.backend,
        "locked_joints": motion.locked_summary,
        "redundant_coordinates": [c.name for c in motion.coordinates],
        "grid": {
            "samples_per_coordinate": list(shape),
            "spacing_deg": [math.degrees(h) for h in spacing],
            "branches_max": int(max(branches, default=0)),
            "feasible_states_min": int(min((int(f.sum()) for f in feasible), default=0)),
            "band_deg": options.band_deg,
        },
        "grid_total": grid_total,
    }
    if bridge is not None:
        info["bridge"] = bridge.summary()
    t0 = time.perf_counter()
    tube_levels, phase = 0, "the tubes"
    graph_reached = reached  # the seeds below may complete a path the grid did not
    try:
        if reached == problem.n_poses and options.refine_width > 0 and motion.redundancy:
            trajectory, coords, tube_levels = _tubes(
                problem, motion, options, trajectory, coords, np.array(spacing), cost
            )
        exact_total = _total(problem, q0, trajectory)
        info["exact_tracking_total"] = exact_total
        info["tube_levels"] = tube_levels
        tube_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        phase = "the refinement"
        start_name = "graph search" if reached == problem.n_poses else ""
        start_total = exact_total if start_name else math.inf
        info["seed_totals"] = {}
        for name, seed_path in seeds:  # cheaper than the exact-tracking path: refine it instead
            seed_total = _total(problem, q0, seed_path)
            info["seed_totals"][name] = seed_total
            # Without the refinement the exact-tracking path is the result (``refine = false``
            # asks for it), unless the grid found none.
            if seed_total < start_total and (options.refine or not start_name):
                trajectory, start_name, start_total = np.asarray(seed_path, float), name, seed_total
                reached = problem.n_poses
        info["refined_from"] = start_name or "none (no complete path)"
        if options.refine and reached == problem.n_poses:
            refined = refine_in_windows(
                problem, trajectory, options.refine_iterations, options.use_step_box
            )
            trajectory = refined.trajectory
            info["refinement"] = refined.summary()
            # Measured from the exact-tracking optimum, whichever path the refinement started
            # from.
            base = exact_total if graph_reached == problem.n_poses else start_total
            info["refinement_gain"] = base - _total(problem, q0, trajectory)
    except KeyboardInterrupt:
        # Ctrl-C or SIGTERM after the search: its path (or the tubes' last) is complete.
        evaluations = grid.shape[0] * problem.n_poses + motion.ik_calls - calls_after_sampling
        info.update(interrupted_during=phase, trajectory_from="the last complete path")
        result = _result(problem, options, q0, trajectory, reached, info, start_time, evaluations)
        poses = result.trajectory.shape[0] - 1
        return dataclasses.replace(
            result,
            status=Status.INTERRUPTED,
            failed_pose=None,
            message=f"interrupted during {phase}: the trajectory is the last complete path "
            f"({poses} of {problem.n_poses} poses)",
        )
    info["times_s"] = {
        "sampling": sampling_s,
        "shortest_path": search_s,
        "tubes": tube_s,
        "refinement": time.perf_counter() - t0,
    }
    # IK solves: the sampled layers (perhaps in other processes) and the tubes (here).
    evaluations = grid.shape[0] * problem.n_poses + motion.ik_calls - calls_after_sampling
    result = _result(problem, options, q0, trajectory, reached, info, start_time, evaluations)
    stopped = bridge.unreachable_pose if bridge is not None else None
    if bridge is not None and stopped is not None and stopped == result.failed_pose:
        # The pose the grid stops at is the one the bridges could not pass: say what was tried.
        message = f"{result.message}; finer samples there: {bridge.tried}"
        return dataclasses.replace(result, message=message)
    return result


REFINE_WHOLE = 600
"""Poses up to which a path is refined whole (:func:`refine_in_windows`): one programme over
every pose is never worse than windows and its cost is still minutes at this length (the
longest of TORM's paths is 553 poses); longer paths go window after window."""
REFINE_WINDOW = 200
"""Poses a window of the refinement of a long path keeps (:func:`refine_in_windows`)."""
REFINE_AHEAD = 50
"""Poses a window refines beyond the ones it keeps: they stand for the path after it, which the
window's programme does not see, so the kept poses do not bend towards a free end."""


def refine_in_windows(
    problem: SpatialProblem,
    path: FloatArray,
    iterations: int,
    use_box: bool,
    window: int = REFINE_WINDOW,
    ahead: int = REFINE_AHEAD,
    whole: int = REFINE_WHOLE,
) -> Refinement:
    r"""Step 4 of the module docstring on ``path`` ``(N, n)``, window after window.

    A path of at most ``whole`` (or ``window + ahead``) poses is refined whole
    (:func:`~redres.solvers.refine.refine_within_tolerance`). A longer one: poses
    :math:`a..a+w+h-1` are refined as a problem of their own, starting from the (refined)
    configuration before :math:`a`, and the first w of them are kept (unless the step from
    the last kept pose to pose :math:`a+w`, not yet refined, leaves the step box: then none);
    the next window starts at :math:`a+w`, from the last kept pose. Each kept pose is a
    refined, feasible one; when the steps across the windows' junctions cost more than the
    windows saved, ``path`` is returned, so the result is never worse and never infeasible.
    The linear programmes are at most
    ``window + ahead`` poses long, so the refinement's cost grows linearly with N.
    """
    from redres.solvers.refine import Refinement, refine_within_tolerance
    from redres.solvers.refine.slp import path_total

    n_poses = len(path)
    if n_poses <= max(whole, window + ahead):
        return refine_within_tolerance(problem, path, iterations, use_box)
    q0 = np.asarray(problem.initial_joints, dtype=float)
    given = np.array(path, dtype=float)
    path = given.copy()
    box = problem.step_box(use_box)
    start_total = path_total(q0, path, problem.norm)
    programs = accepted = windows = 0
    first = 0
    while first < n_poses:
        stop = min(first + window + ahead, n_poses)
        keep = stop if stop == n_poses else first + window
        before = path[first - 1] if first else q0
        part = dataclasses.replace(
            problem, targets=problem.targets[first:stop], initial_joints=before
        )
        refined = refine_within_tolerance(part, path[first:stop], iterations, use_box)
        windows += 1
        programs += refined.linear_programs
        accepted += refined.accepted
        # The next window starts from the last kept pose: its step to the first pose not kept
        # (unchanged) must keep the box for that window's start to be feasible.
        if (
            keep == n_poses
            or box is None
            or np.all(np.abs(path[keep] - refined.trajectory[keep - first - 1]) <= box)
        ):
            path[first:keep] = refined.trajectory[: keep - first]
        first = keep
    total = path_total(q0, path, problem.norm)
    message = f"{windows} windows of {window} poses (+{ahead} ahead)"
    if total >= start_total:  # the windows' junctions cost more than they saved
        path, total = given, start_total
        message += ": no lower total, the path is returned unchanged"
    return Refinement(path, start_total, total, programs, accepted, message)


def _padded(layer: np.ndarray, branches: int) -> np.ndarray:
    """``(G, K_i, ...)`` -> ``(G·K, ...)``: the branches padded to K with zeros (infeasible)."""
    g, k_i = layer.shape[:2]
    out = np.zeros((g, branches, *layer.shape[2:]), dtype=layer.dtype)
    out[:, :k_i] = layer
    return out.reshape(g * branches, *layer.shape[2:])


def step_limit_note(problem: SpatialProblem) -> str:
    """``", every step within max_step_deg [...]"`` when the problem has a step limit."""
    if problem.max_step is None:
        return ""
    degrees = sorted({round(math.degrees(v), 6) for v in problem.max_step})
    shown = f"{degrees[0]:g}" if len(degrees) == 1 else str([float(d) for d in degrees])
    return f", every step within max_step_deg {shown}"


def _total(problem: SpatialProblem, q0: FloatArray, trajectory: FloatArray) -> float:
    full = np.vstack([q0, trajectory])
    return float(np.sum(step_norm(np.diff(full, axis=0), problem.norm)))


def _tubes(
    problem: SpatialProblem,
    motion: SelfMotion,
    options: DynamicProgrammingOptions,
    trajectory: FloatArray,
    coords: FloatArray,
    spacing: FloatArray,
    cost: StepCost,
) -> tuple[FloatArray, FloatArray, int]:
    """Step 3 of the module docstring: exact-tracking zoom around the path."""
    q0 = np.asarray(problem.initial_joints, dtype=float)
    r = motion.redundancy
    points = 2 * options.refine_width * _TUBE_FACTOR + 1
    offsets = np.linspace(-1.0, 1.0, points) * options.refine_width
    mesh = np.stack(np.meshgrid(*([offsets] * r), indexing="ij"), axis=-1).reshape(-1, r)
    total = _total(problem, q0, trajectory)
    levels = 0
    h = spacing.copy()
    while levels < options.refine_levels and np.max(h) > options.tolerance:
        levels += 1
        layers, feasible, samples = [], [], []
        for i in range(problem.n_poses):
            s = coords[i] + mesh * h
            states = motion.states(problem.targets[i], s, trajectory[i])
            k = states.q.shape[1]
            # Only feasible states enter the dense search (the others could never be chosen);
            # their order is kept, so ties resolve as over the whole layer.
            keep = np.nonzero(states.feasible.reshape(-1))[0]
            layers.append(states.q.reshape(-1, problem.n_joints)[keep])
            feasible.append(np.ones(keep.size, bool))
            samples.append(np.repeat(s, k, axis=0)[keep])
        path = layered_path(q0, layers, feasible, cost)
        h = h / _TUBE_FACTOR
        if path.unreachable_pose is not None:
            break
        candidate = continuous_path(
            q0, np.array([layers[i][t] for i, t in enumerate(path.states)]), motion.wrapping
        )[1:]
        new_total = _total(problem, q0, candidate)
        if new_total > total:  # rounding only: the old path is in the tube
            break
        gain = total - new_total
        trajectory, total = candidate, new_total
        coords = np.array([samples[i][t] for i, t in enumerate(path.states)])
        if gain < _TUBE_GAIN:
            break
    return trajectory, coords, levels


def _result(
    problem: SpatialProblem,
    options: DynamicProgrammingOptions,
    q0: FloatArray,
    trajectory: FloatArray,
    reached: int,
    info: dict[str, Any],
    start_time: float,
    evaluations: int,
) -> Result:
    unreached = (
        f"no sampled branch reaches it from pose {reached} "
        f"(grid {info['grid']['samples_per_coordinate']}, all transitions tried"
        f"{step_limit_note(problem)})"
    )
    full = np.vstack([q0, trajectory.reshape(-1, problem.n_joints)])
    result = path_result(
        problem,
        "dynamic_programming",
        full,
        use_box=options.use_step_box,
        start_time=start_time,
        evaluations=evaluations,
        unreached=unreached,
        info=info,
    )
    if result.success:
        from redres.bounds import lower_bound_info

        total = result.total_displacement_l1
        bound = lower_bound_info(
            problem,
            total,
            options.gap,
            options.bound_time_s,
            work=options.bound_work_per_pose * problem.n_poses,
        )
        result = dataclasses.replace(result, info={**info, "lower_bound": bound})
    return dataclasses.replace(result, wall_time_s=time.perf_counter() - start_time)
