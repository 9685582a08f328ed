"""Pattern search on planar step problems through the compiled kernel of
:mod:`~redres.solvers.pattern_search.kernel`."""

from __future__ import annotations

from typing import cast

import numpy as np

from redres.core.compiled import COMPILED
from redres.core.problem import NORM_CODES, StepProblem
from redres.core.robot import FloatArray
from redres.planar.problem import PlanarProblem
from redres.planar.robot import PlanarRobot
from redres.solvers.pattern_search import kernel as k
from redres.solvers.pattern_search.alps import AlpsResult, drive_restarts
from redres.solvers.pattern_search.options import PatternSearchOptions


def kernel_applies(step: StepProblem, options: PatternSearchOptions) -> bool:
    """Whether the kernel can solve this step (planar arm, no random poll order)."""
    if options.backend == "numpy" or options.poll_order == "random":
        return False
    problem = step.problem
    # The kernel computes a planar arm's kinematics and circles' clearances in closed form.
    return isinstance(problem.robot, PlanarRobot) and problem.packed_circles() is not None


class _KernelBest:
    """The kernel's best-feasible record ``[f, c_max, seen, x...]`` seen as a BestRecord."""

    def __init__(self, n: int) -> None:
        self.array = np.zeros(3 + n)
        self.array[0] = np.inf

    @property
    def x(self) -> FloatArray | None:
        return self.array[3:].copy() if self.array[2] > 0 else None

    @property
    def f(self) -> float:
        return float(self.array[0])

    @property
    def c_max(self) -> float:
        return float(self.array[1])


def settings_arrays(options: PatternSearchOptions, n: int) -> tuple[FloatArray, np.ndarray]:
    """Options as the kernel's float and integer settings arrays."""
    settings_f = np.zeros(11)
    settings_f[k.F_MESH0] = options.initial_mesh_size
    settings_f[k.F_EXPAND] = options.mesh_expansion
    settings_f[k.F_CONTRACT] = options.mesh_contraction
    settings_f[k.F_MAX_MESH] = options.max_mesh_size
    settings_f[k.F_MESH_TOL] = options.mesh_tolerance
    settings_f[k.F_FUN_TOL] = options.function_tolerance
    settings_f[k.F_STEP_TOL] = options.step_tolerance
    settings_f[k.F_CON_TOL] = options.constraint_tolerance
    settings_f[k.F_TIGHTEN] = options.constraint_tolerance + options.constraint_margin
    settings_f[k.F_PENALTY0] = options.initial_penalty
    settings_f[k.F_PENALTY_FACTOR] = options.penalty_factor
    settings_i = np.zeros(7, dtype=np.int64)
    settings_i[k.I_POLL_NP1] = options.poll_method == "gps_np1"
    settings_i[k.I_SUCCESS_ORDER] = options.poll_order == "success"
    settings_i[k.I_COMPLETE] = options.complete_poll
    settings_i[k.I_VECTORIZED] = options.vectorized
    settings_i[k.I_MAX_ITER] = options.iteration_budget(n)
    settings_i[k.I_MAX_EVALS] = options.evaluation_budget(n)
    return settings_f, settings_i


def pack_step(
    step: StepProblem, *, reduced: bool = False, branch: int = 1, use_box: bool = False
) -> tuple[FloatArray, np.ndarray]:
    """The kernel's data arrays for a planar step problem."""
    problem = cast(PlanarProblem, step.problem)  # kernel_applies() checked its robot
    robot = cast(PlanarRobot, problem.robot)
    circles = problem.packed_circles()
    assert circles is not None
    return k.pack_problem(
        robot.link_lengths,
        robot.base,
        step.target,
        problem.tolerance,
        problem.min_distance,
        step.q_prev,
        problem.control_points,
        problem.clearance_links,
        circles[0],
        circles[1],
        NORM_CODES[problem.norm],
        reduced=reduced,
        branch=branch,
        step_bounds=problem.step_box(use_box),
    )


def kernel_minimize(
    data_f: FloatArray,
    data_i: np.ndarray,
    x0: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    options: PatternSearchOptions,
    rng: np.random.Generator,
) -> AlpsResult:
    """The augmented Lagrangian pattern search of the kernel from ``x0``, with restarts."""
    dimension = x0.size
    settings_f, settings_i = settings_arrays(options, dimension)
    best = _KernelBest(dimension)
    totals = np.zeros(3, dtype=np.int64)
    lower = np.ascontiguousarray(lower, dtype=float)
    upper = np.ascontiguousarray(upper, dtype=float)

    def run(x: FloatArray) -> AlpsResult:
        reason = k.alps_run(
            x, lower, upper, settings_f, settings_i, data_f, data_i, best.array, totals
        )
        c = k.constraint_buffer(data_i)
        f = k.evaluate(x, data_f, data_i, c)
        c_max = float(np.max(c[: k.constraint_count(data_i)]))
        return AlpsResult(x, float(f), False, c_max, 0, 0, 0, k.REASONS[reason])

    def restore(x: FloatArray) -> FloatArray:
        k.restore(x, lower, upper, settings_f, settings_i, data_f, data_i, best.array, totals)
        return x

    return drive_restarts(run, restore, best, x0, lower, upper, options, rng, totals)


def serial_kernel_data(
    step: StepProblem, options: PatternSearchOptions
) -> tuple[FloatArray, np.ndarray] | None:
    """The compiled kernel's arrays for a spatial step, or None where it does not apply.

    It applies with numba only (interpreted, its scalar loops would be slower than the batched
    NumPy path), for spheres and capsules (:func:`~.serial_kernel.pack_serial`), and not with
    ``backend = "numpy"`` or the random poll order.
    """
    from redres.solvers.pattern_search import serial_kernel

    if options.backend == "numpy" or options.poll_order == "random":
        return None
    if not step.problem.serial_chain_packable or not COMPILED:
        return None
    return serial_kernel.pack_serial(step)


def alps_minimize_planar(
    step: StepProblem, options: PatternSearchOptions, rng: np.random.Generator
) -> AlpsResult:
    """:func:`~redres.solvers.pattern_search.alps.alps_minimize` for a planar step problem."""
    data_f, data_i = pack_step(step)
    return kernel_minimize(data_f, data_i, step.q_prev, step.lower, step.upper, options, rng)
