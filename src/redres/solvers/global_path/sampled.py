r"""``sampled_dynamic_programming``: global optimum over sampled self-motions of a spatial arm.

A 7-joint arm has one redundant degree of freedom for a full pose (two with a free tool
axis). The method fixes a redundant joint r on a grid :math:`g_1 < \dots < g_S` over its
limits and solves the other joints by batched damped-Newton IK
(:mod:`redres.spatial.ik`), each grid value continued from its own solution at the previous
pose (so a node follows one IK branch along the path). Node s of pose i is kept when the IK
converged, the joints are within their limits and every capsule keeps d0. Then the
shortest path through the layers (Viterbi),

.. math::

    C_i(t) = \min_s \big[C_{i-1}(s) + \|q_{i,t} - q_{i-1,s}\|_p\big],
    \qquad C_0 = 0 \text{ at } q_0,

with edges restricted to the per-step box :math:`|q_{i,t} - q_{i-1,s}| \le \Delta\theta` when
the scenario has one, is the globally least-motion trajectory among the sampled branches.
It is exact on the grid; between grid values and on IK branches the continuation does not
follow it is not, and the reported ``info`` says which joint and grid were used.

Start-up: the nodes of "pose 0" are IK solutions of the initial tool pose with the joint
fixed at each grid value, swept outwards from the initial joints' own value so each starts
from its neighbour's solution.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from redres.core.limits import require_option_cap
from redres.core.result import Result
from redres.core.robot import FloatArray
from redres.errors import OptionError
from redres.extras import URDF
from redres.methods.path_result import path_result
from redres.methods.registry import Method, RunSettings, register
from redres.methods.sequential import StepOutcome
from redres.spatial.rotations import quaternion_to_matrix

if TYPE_CHECKING:  # loaded with the first spatial problem, not with redres
    from redres.spatial.problem import SpatialProblem

_HOMOTOPY_STAGES = 12
_IK_MARGIN = 0.5  # nodes must meet the task to half its tolerance (the rest is rounding slack)
_TUBE = 2.0  # a zoom pass spans +-_TUBE spacings of the previous grid


@dataclass(frozen=True)
class SampledDynamicProgrammingOptions:
    """Settings of the sampled dynamic programming.

    Attributes:
        redundant_joint: the joint sampled on the grid, from 1. Unset (the default): chosen
            automatically: joint 3 first (for 7-joint arms like the Panda or iiwa, the
            upper-arm rotation that swings the elbow), then the last joint (a 6-joint arm's
            spin about a free tool axis), then the others in order; the first whose
            samples meet every pose is kept, else the one that got furthest, and ``info``
            and the message say which were tried.
        samples: grid size S over the joint's limits (or [-π, π] if unlimited).
        ik_iterations: damped-Newton steps per pose and node.
        damping: λ [m] of the damped least squares.
        refinements: zoom passes: each samples ``refine_samples`` values within ±2 grid
            spacings of the last path at every pose (IK from the path's configuration) and
            runs the Viterbi recursion again, shrinking the spacing by
            ``(refine_samples - 1) / 4`` each time.
        refine_samples: samples per pose of a zoom pass.
    """

    redundant_joint: int | None = None
    samples: int = 181
    ik_iterations: int = 8
    damping: float = 1e-4
    refinements: int = 2
    refine_samples: int = 41

    def __post_init__(self) -> None:
        if self.redundant_joint is not None and self.redundant_joint < 1:
            raise OptionError("redundant_joint", self.redundant_joint, "a joint number >= 1")
        if self.samples < 2:
            raise OptionError("samples", self.samples, "an integer >= 2")
        require_option_cap("samples", self.samples, "samples")
        require_option_cap("refine_samples", self.refine_samples, "samples")
        if self.refine_samples < 3:
            raise OptionError("refine_samples", self.refine_samples, "an integer >= 3")


def _feasible(
    problem: SpatialProblem, q: FloatArray, errors: tuple[FloatArray, FloatArray]
) -> np.ndarray:
    eps_p, eps_r = problem.task_tolerances
    ok = (errors[0] <= _IK_MARGIN * eps_p) & (errors[1] <= _IK_MARGIN * eps_r)
    limits = problem.spatial_chain.limits
    ok &= np.all((q >= limits[:, 0]) & (q <= limits[:, 1]), axis=-1)
    clearance = problem.clearances(q)
    if clearance.shape[-1]:
        ok &= np.all(clearance >= problem.clearance_floors, axis=-1)
    return np.asarray(ok & np.all(np.isfinite(q), axis=-1))


def _start_nodes(
    problem: SpatialProblem, grid: FloatArray, r: int, options: SampledDynamicProgrammingOptions
) -> tuple[FloatArray, int]:
    """IK of the initial tool pose at every grid value, by homotopy from the initial joints.

    All grid values at once: joint r is moved from :math:`q_0[r]` to its grid value in
    ``_HOMOTOPY_STAGES`` equal stages, the other joints re-solved after each.
    """
    from redres.spatial.ik import solve_ik  # with the first spatial problem

    chain = problem.spatial_chain
    q0 = np.asarray(problem.initial_joints, dtype=float)
    rot, pos = chain.tip_transform(q0)
    free = np.ones(chain.n_joints, bool)
    free[r] = False
    nodes = np.tile(q0, (grid.size, 1))
    evaluations = 0
    for stage in range(1, _HOMOTOPY_STAGES + 1):
        nodes[:, r] = q0[r] + stage / _HOMOTOPY_STAGES * (grid - q0[r])
        result = solve_ik(
            chain,
            nodes,
            pos,
            rot,
            free,
            damping=options.damping,
            max_iterations=options.ik_iterations,
            free_axis=problem.free_axis,
        )
        nodes = result.q
        evaluations += result.evaluations * grid.size
    return nodes, evaluations


FIRST_CHOICE = 3
"""The joint tried first when ``redundant_joint`` is unset (a 7-joint arm's upper-arm roll)."""


def joint_order(n: int) -> list[int]:
    """The joints (from 1) tried when ``redundant_joint`` is unset: 3, then the last (the spin
    about a free tool axis of a 6-joint arm), then the others in order."""
    first = list(dict.fromkeys(j for j in (FIRST_CHOICE, n) if j <= n))
    return first + [j for j in range(1, n + 1) if j not in first]


def run_sampled_dynamic_programming(
    problem: SpatialProblem, options: SampledDynamicProgrammingOptions, settings: RunSettings
) -> Result:
    """Sample, solve the IK layer by layer, then the Viterbi recursion (module docstring).

    With ``redundant_joint`` unset, each joint of :func:`joint_order` in turn until one meets
    every pose (a UR-like arm with a free tool axis has its redundancy in the wrist: sampling
    joint 3 there stops part-way). Registered for the URDF kind only, so
    :func:`redres.resolve` hands it spatial problems.
    """
    n = problem.spatial_chain.n_joints
    if options.redundant_joint is not None:
        if options.redundant_joint > n:
            raise OptionError("redundant_joint", options.redundant_joint, f"a joint number 1..{n}")
        return _run_with_joint(problem, options, options.redundant_joint)
    start = time.perf_counter()
    tried: list[Result] = []
    for joint in joint_order(n):
        result = _run_with_joint(problem, options, joint)
        tried.append(result)
        if result.success:
            break
    best = max(tried, key=lambda r: (r.success, r.solved_poses, -r.total_displacement_l1))
    reached = ", ".join(
        f"joint {r.info['redundant_joint']}: "
        + ("every pose" if r.success else f"stopped at pose {r.failed_pose}")
        for r in tried
    )
    chosen = best.info["redundant_joint"]
    how = "chosen automatically" if best.success else "the furthest: none met every pose"
    message = f"{best.message} (redundant joint {chosen}, {how}"
    message += f"; tried {reached})" if len(tried) > 1 else ")"
    return dataclasses.replace(
        best,
        message=message,
        function_evaluations=sum(r.function_evaluations for r in tried),
        wall_time_s=time.perf_counter() - start,
        info=best.info | {"redundant_joint_auto": True, "joints_tried": reached},
    )


def _run_with_joint(
    problem: SpatialProblem, options: SampledDynamicProgrammingOptions, joint: int
) -> Result:
    """The method with joint ``joint`` (from 1) on the grid."""
    start = time.perf_counter()
    chain = problem.spatial_chain
    n = chain.n_joints
    r = joint - 1
    lo, hi = chain.limits[r]
    lo, hi = (lo, hi) if np.isfinite(lo) and np.isfinite(hi) else (-np.pi, np.pi)
    grid = np.linspace(lo, hi, options.samples)
    free = np.ones(n, bool)
    free[r] = False
    nodes, evaluations = _start_nodes(problem, grid, r, options)
    layer_q: list[FloatArray] = []
    layer_ok: list[np.ndarray] = []
    layer_time: list[float] = []
    layer_evals: list[int] = []
    for i in range(problem.n_poses):
        t0 = time.perf_counter()
        nodes, ok, ik_evaluations = _pose_layer(problem, i, nodes, free, options)
        layer_q.append(nodes)
        layer_ok.append(ok)
        layer_evals.append(ik_evaluations * options.samples)
        layer_time.append(time.perf_counter() - t0)
        if not ok.any():  # no node meets this pose: the path stops here, whatever follows
            break
    path, last = _viterbi(problem, layer_q, layer_ok)
    spacing = (hi - lo) / (options.samples - 1)
    for _ in range(options.refinements if last == problem.n_poses else 0):
        refined = _refine(problem, layer_q, path, r, spacing, options)
        spacing *= 2.0 * _TUBE / (options.refine_samples - 1)
        fine_path, fine_last = _viterbi(problem, refined[0], refined[1])
        evaluations += refined[2]
        if fine_last < problem.n_poses:  # cannot happen with the old path in the tube
            break
        layer_q, layer_ok, path = refined[0], refined[1], fine_path
    rows = [layer_q[i][s] for i, s in enumerate(path)]
    outcomes = [StepOutcome(q, layer_evals[i], options.ik_iterations) for i, q in enumerate(rows)]
    unreached = ""
    if last < problem.n_poses:
        unreached = (
            f"no sampled configuration of joint {joint} reaches it from pose {last} "
            f"(feasible nodes: {int(layer_ok[last].sum())} of {options.samples})"
        )
    return path_result(
        problem,
        "sampled_dynamic_programming",
        np.array([np.asarray(problem.initial_joints, dtype=float), *rows]),
        use_box=True,
        start_time=start,
        evaluations=evaluations + sum(layer_evals),
        outcomes=outcomes,
        times_s=layer_time[: len(rows)],
        unreached=unreached,
        info={
            "redundant_joint": joint,
            "grid": [float(lo), float(hi), options.samples],
            "feasible_nodes_min": int(min(int(ok.sum()) for ok in layer_ok)),
        },
    )


def _refine(
    problem: SpatialProblem,
    layer_q: list[FloatArray],
    path: list[int],
    r: int,
    spacing: float,
    options: SampledDynamicProgrammingOptions,
) -> tuple[list[FloatArray], list[np.ndarray], int]:
    r"""Layers on a finer grid, :math:`\pm` ``_TUBE`` coarse spacings around the path.

    The chosen node of each pose is kept exactly (it is the tube's centre), so the refined
    path can only cost less.
    """
    chain = problem.spatial_chain
    free = np.ones(chain.n_joints, bool)
    free[r] = False
    offsets = np.linspace(-_TUBE * spacing, _TUBE * spacing, options.refine_samples)
    offsets[np.argmin(np.abs(offsets))] = 0.0
    lo, hi = chain.limits[r]
    new_q, new_ok, evaluations = [], [], 0
    for i, s in enumerate(path):
        centre = layer_q[i][s]
        starts = np.tile(centre, (offsets.size, 1))
        starts[:, r] = np.clip(centre[r] + offsets, lo, hi)
        q, ok, ik_evaluations = _pose_layer(problem, i, starts, free, options)
        q[np.abs(offsets) == 0.0] = centre
        ok[np.abs(offsets) == 0.0] = True
        new_q.append(q)
        new_ok.append(ok)
        evaluations += ik_evaluations * offsets.size
    return new_q, new_ok, evaluations


def _pose_layer(
    problem: SpatialProblem,
    index: int,
    starts: FloatArray,
    free: np.ndarray,
    options: SampledDynamicProgrammingOptions,
) -> tuple[FloatArray, np.ndarray, int]:
    """IK of pose ``index`` (0-based) from every start, the redundant joint held: the layer's
    configurations, which of them meet the pose and keep d0, and IK iterations per start."""
    from redres.spatial.ik import solve_ik  # with the first spatial problem

    target = problem.targets[index]
    result = solve_ik(
        problem.spatial_chain,
        starts,
        target[:3],
        quaternion_to_matrix(target[3:]),
        free,
        free_axis=problem.free_axis,
        damping=options.damping,
        max_iterations=options.ik_iterations,
    )
    ok = _feasible(problem, result.q, (result.position_error, result.orientation_error))
    return result.q, ok, result.evaluations


def _viterbi(
    problem: SpatialProblem, layer_q: list[FloatArray], layer_ok: list[np.ndarray]
) -> tuple[list[int], int]:
    """Least-cost node per layer (:func:`~.graph.layered_path`, no joint wrapped: the grid's
    joints are taken as sampled); returns the path and how many layers it reaches."""
    # Here, not at the top: the method's module is imported with the registry, before numba.
    from redres.solvers.global_path.graph import StepCost, layered_path

    start = np.asarray(problem.initial_joints, dtype=float)
    cost = StepCost(problem.norm, np.zeros(start.size, dtype=bool), problem.step_box(True))
    path = layered_path(start, layer_q, layer_ok, cost)
    return [int(s) for s in path.states], len(path.states)


register(
    Method(
        "sampled_dynamic_programming",
        SampledDynamicProgrammingOptions,
        run_sampled_dynamic_programming,
        "spatial arms: one redundant joint on a grid, IK for the rest, Viterbi over the "
        "samples (global on the grid)",
        kinds=frozenset({"urdf"}),
        extras=(URDF,),
    )
)
