r"""Calls the compiled stages of :mod:`~.kernel` for :class:`~.samples.PoseSampler`.

:func:`evaluate` runs the whole evaluation of the default chart (closed form included);
:func:`evaluate_configurations` the part after the closed form, for configurations any chart
computed with NumPy. Both give the NumPy path's numbers to the last bit (:mod:`~.kernel`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from redres.core.compiled import COMPILED as HAVE_NUMBA
from redres.core.problem import NORM_CODES
from redres.core.robot import FloatArray
from redres.planar.problem import PlanarProblem
from redres.planar.robot import PlanarRobot
from redres.planar.scalar_check import MAX_JOINTS
from redres.planar.self_motion import REACH_SLACK, SelfMotion
from redres.solvers.self_motion import kernel
from redres.solvers.self_motion.kernel import continuous, sample, score

ENABLED = HAVE_NUMBA
"""Whether :class:`~.samples.PoseSampler` uses the kernels (tests switch it to compare)."""

TIE_CODE = {"none": 0, "redundant_joints": 1, "euclidean": 2}


def applies(motion: SelfMotion, problem: PlanarProblem, reference: FloatArray) -> bool:
    """Whether :func:`evaluate_configurations` applies: a planar arm of at most
    :data:`MAX_JOINTS` joints, one reference configuration."""
    robot = motion.robot
    return (
        ENABLED
        and isinstance(robot, PlanarRobot)
        and robot.n_joints <= MAX_JOINTS
        and problem.robot is robot
        and problem.packed_circles() is not None  # the kernels' obstacles are circles
        and np.shape(reference) == (robot.n_joints,)
    )


def supported(
    motion: SelfMotion, problem: PlanarProblem, target: FloatArray, reference: FloatArray
) -> bool:
    """Whether :func:`evaluate` applies: as :func:`applies`, in the default chart (the last
    three joints free), target poses ``(..., 3)``."""
    n = motion.robot.n_joints
    return (
        applies(motion, problem, reference)
        and motion.free_joints == (n - 3, n - 2, n - 1)
        and np.shape(target)[-1:] == (3,)
    )


@dataclass(frozen=True)
class PackedProblem:
    """What the kernels need of a problem (the arguments of :func:`~.kernel.score`)."""

    limits: FloatArray
    has_limits: bool
    data: FloatArray
    geometry_i: np.ndarray
    geometry_f: FloatArray
    codes: np.ndarray
    redundancy: int


@dataclass(frozen=True)
class PackedPose:
    """What the kernels need of a sampler: its problem's constants and its own."""

    problem: PackedProblem
    reference: FloatArray
    bounds: FloatArray
    wrist: FloatArray
    r"""``(..., 3)``: :math:`x - l_n\cos\varphi`, :math:`y - l_n\sin\varphi`, φ per target."""


def pack_problem(
    motion: SelfMotion, problem: PlanarProblem, tie_break: str, tie_weight: float
) -> PackedProblem:
    """The problem's constants, remembered on the (frozen) problem: a sampler is built for
    every pose, and packing costs more than a pose's kernel calls."""
    memo: dict[tuple[Any, ...], PackedProblem] = problem.__dict__.setdefault(
        "_self_motion_kernel_memo", {}
    )
    key = (motion.free_joints, tie_break, tie_weight)
    found = memo.get(key)
    if found is not None:
        return found
    robot = motion.robot
    limits = robot.joint_limits
    circles = problem.packed_circles()
    assert circles is not None  # applies() checked it
    centers, radii = circles
    points = np.asarray(problem.control_points, dtype=float).reshape(-1, 2)
    links = [int(link) for link in problem.clearance_links]
    used = [int(link) for link in points[:, 0]] + links
    lengths = robot.link_lengths
    data = [robot.base[0], robot.base[1], problem.min_distance, tie_weight]
    data += [lengths[-3], lengths[-2], 1.0 + REACH_SLACK]  # links a and b of the default chart
    tie = TIE_CODE[tie_break] if problem.norm != 2 else 0
    codes = [NORM_CODES[problem.norm], tie, motion.redundancy]
    codes += [max(used, default=0) if radii.size else 0, radii.size]
    found = PackedProblem(
        limits=np.zeros((robot.n_joints, 2)) if limits is None else np.array(limits, dtype=float),
        has_limits=limits is not None,
        data=np.concatenate([data, lengths]).astype(float),
        geometry_i=np.array(
            [points.shape[0], len(links), *points[:, 0].astype(np.int64), *links], dtype=np.int64
        ),
        geometry_f=np.concatenate([points[:, 1], centers.ravel(), radii]).astype(float),
        codes=np.array(codes, dtype=np.int64),
        redundancy=motion.redundancy,
    )
    memo[key] = found
    return found


def pack(
    motion: SelfMotion,
    problem: PlanarProblem,
    target: FloatArray,
    reference: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    tie_break: str,
    tie_weight: float,
) -> PackedPose:
    """The constants of one sampler (call only where :func:`supported`)."""
    length = float(motion.robot.link_lengths[-1])
    target = np.asarray(target, dtype=float)
    # The same NumPy expressions as SelfMotion.branch, so the same bits.
    phi = target[..., 2]
    wrist = np.empty(target.shape)  # filled column by column: np.stack costs more, per pose
    wrist[..., 0] = target[..., 0] - length * np.cos(phi)
    wrist[..., 1] = target[..., 1] - length * np.sin(phi)
    wrist[..., 2] = phi
    return PackedPose(
        problem=pack_problem(motion, problem, tie_break, tie_weight),
        reference=np.array(reference, dtype=float),  # a copy, as pack_bounds makes
        bounds=pack_bounds(lower, upper, reference),
        wrist=wrist,
    )


def evaluate(
    packed: PackedPose, params: FloatArray, sign: FloatArray, branch_axis: bool = False
) -> tuple[FloatArray, FloatArray, np.ndarray, np.ndarray, FloatArray]:
    """Samples ``params`` ``(..., r)`` on the branches ``sign`` (±1), all broadcast with the
    targets ``(..., 3)`` (given a last axis of their own if ``branch_axis``): configurations
    ``(..., n)``, cost, feasible, reachable and clearance ``(...)``, bit for bit what
    PoseSampler's NumPy path computes (module docstring)."""
    constants = packed.problem
    r = constants.redundancy
    n = r + 3
    params = np.asarray(params, dtype=float)
    sign = np.asarray(sign, dtype=float)
    wrist = packed.wrist
    if branch_axis and wrist.ndim > 1:
        wrist = wrist[..., None, :]
    # Broadcasting by assignment into fresh arrays: np.broadcast_to costs several µs a call.
    shape = np.broadcast(params[..., 0], sign, wrist[..., 0]).shape
    size = math.prod(shape)
    if wrist.ndim == 1:  # one target: the kernels read it with step 0
        wrist_target, step = wrist[:, None], 0
    else:
        wrist_target, step = np.empty((3, size)), 1
        pad = (1,) * (len(shape) - wrist.ndim + 1)  # the targets' axes align on the right
        moved = np.moveaxis(wrist, -1, 0).reshape((3,) + pad + wrist.shape[:-1])
        wrist_target.reshape((3,) + shape)[...] = moved
    s: FloatArray = np.empty((size, r))
    s.reshape(shape + (r,))[...] = params
    signs: FloatArray = np.empty(size)
    signs.reshape(shape)[...] = sign
    found = _evaluate_flat(packed, s, signs, wrist_target, step)
    return (
        found[0].reshape(shape + (n,)),
        found[1].reshape(shape),
        found[2].reshape(shape),
        found[3].reshape(shape),
        found[4].reshape(shape),
    )


def evaluate_pairs(
    packed: PackedPose, params: FloatArray
) -> tuple[FloatArray, FloatArray, np.ndarray, np.ndarray, FloatArray]:
    """:func:`evaluate` of both branches for one target and parameters ``(M, r)``: arrays
    ``(M, 2, ...)``, branch 0 (θ ≥ 0) first, without the general broadcasting (the scan)."""
    m, r = params.shape
    s = np.repeat(np.asarray(params, dtype=float), 2, axis=0)  # sample (k, b) at 2k + b
    found = _evaluate_flat(packed, s, np.tile([1.0, -1.0], m), packed.wrist[:, None], 0)
    return (
        found[0].reshape(m, 2, -1),
        found[1].reshape(m, 2),
        found[2].reshape(m, 2),
        found[3].reshape(m, 2),
        found[4].reshape(m, 2),
    )


def _evaluate_flat(
    packed: PackedPose, s: FloatArray, signs: FloatArray, wrist_target: FloatArray, step: int
) -> tuple[FloatArray, FloatArray, np.ndarray, np.ndarray, FloatArray]:
    """:func:`~.kernel.sample` on flat samples ``s`` ``(P, r)`` and ``signs`` ``(P,)``; the
    targets' ``(3, ·)`` columns are read at ``p * step``."""
    constants = packed.problem
    size, r = s.shape
    q, cost = np.empty((size, r + 3)), np.empty(size)
    feasible, reachable = np.empty(size, dtype=bool), np.empty(size, dtype=bool)
    clearance = np.empty(size)
    sample(
        s,
        signs,
        wrist_target,
        step,
        constants.limits,
        constants.has_limits,
        constants.data,
        constants.geometry_i,
        constants.geometry_f,
        packed.bounds,
        constants.codes,
        q,
        cost,
        feasible,
        reachable,
        clearance,
    )
    return q, cost, feasible, reachable, clearance


def scan_and_zoom(
    packed: PackedPose,
    grid: FloatArray,
    window: float,
    periodic: bool,
    candidates: int,
    spacing: float,
    tolerance: float,
    points: int,
) -> tuple[FloatArray | None, int, int, float]:
    """:func:`~.kernel.scan_and_zoom` on the grid of the redundant joint around the
    reference's: the configuration (``None`` if no sample is feasible or no grid point lies
    in the window), the evaluations, the zoom's levels and the last window [rad]."""
    constants = packed.problem
    q = np.empty(constants.redundancy + 3)
    counts = np.zeros(3, dtype=np.int64)
    last = np.empty(1)
    kernel.scan_and_zoom(
        np.ascontiguousarray(grid, dtype=float),
        float(packed.bounds[2, 0]),
        float(window),
        bool(periodic),
        int(candidates),
        float(spacing),
        float(tolerance),
        _zoom_grid(max(5, points | 1)),
        packed.wrist[:, None],
        constants.limits,
        constants.has_limits,
        constants.data,
        constants.geometry_i,
        constants.geometry_f,
        packed.bounds,
        constants.codes,
        q,
        counts,
        last,
    )
    solved = q if counts[2] == 0 else None
    return solved, int(counts[0]), int(counts[1]), float(last[0])


@functools.lru_cache(maxsize=8)
def _zoom_grid(points: int) -> FloatArray:
    """``linspace(-1, 1, points)``, as :func:`~.zoom.zoom_minimize` spaces a level (writable:
    the kernels' compiled signatures take writable arrays; nothing writes it)."""
    return np.linspace(-1.0, 1.0, points)


def pack_bounds(lower: FloatArray, upper: FloatArray, reference: FloatArray) -> FloatArray:
    """``(3, n)``: the bounds and the reference, as :func:`~.kernel.score` reads them [rad]."""
    return np.array([lower, upper, reference], dtype=float)


def evaluate_configurations(
    constants: PackedProblem, bounds: FloatArray, q: FloatArray, reachable: np.ndarray
) -> tuple[FloatArray, FloatArray, np.ndarray, FloatArray]:
    """Configurations ``q`` ``(..., n)`` of any chart (closed form, not yet continuous) and
    their reachability: continuous q, cost, feasible and clearance, as PoseSampler's NumPy
    path computes them after the closed form."""
    shape = q.shape[:-1]
    size, n = math.prod(shape), q.shape[-1]
    flat = np.array(q, dtype=float).reshape(size, n)  # a copy: made continuous in place
    continuous(flat, bounds[2], constants.limits, constants.has_limits)
    reach = np.empty(size, dtype=bool)
    reach.reshape(shape)[...] = reachable
    cost, feasible, clearance = np.empty(size), np.empty(size, dtype=bool), np.empty(size)
    geometry = (constants.geometry_i, constants.geometry_f)
    score(
        flat, reach, constants.data, *geometry, bounds, constants.codes, cost, feasible, clearance
    )
    return (
        flat.reshape(q.shape),
        cost.reshape(shape),
        feasible.reshape(shape),
        clearance.reshape(shape),
    )
