r"""Batched damped-Newton inverse kinematics of a spatial chain, some joints held fixed.

For every configuration of a batch, the free joints :math:`q_F` are updated by damped least
squares (Levenberg-Marquardt; Wampler 1986, Nakamura & Hanafusa 1986)

.. math::

    \Delta q_F = J_F^\top (J_F J_F^\top + \lambda^2 I)^{-1} r, \qquad
    r = (p_d - p,\; e_R),

with :math:`J_F` the geometric Jacobian's columns of the free joints and :math:`e_R` the
rotation vector from the tool to the target (with a free tool axis: the angle between the
tool axes times the unit normal of both, and the angular rows projected off the tool axis).
Free joints are clipped into their limits after every step. The joints not free (the
redundant ones a sampler fixes) keep their values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from redres.core.robot import FloatArray
from redres.spatial.chain import SerialChain
from redres.spatial.rotations import axis_angle_between, rotation_angle, rotation_error_vector


@dataclass(frozen=True)
class IkResult:
    """Solutions ``(B, n)``, their position [m] and orientation [rad] errors ``(B,)``, the
    iterations spent and the number of forward-kinematics evaluations (per configuration)."""

    q: FloatArray
    position_error: FloatArray
    orientation_error: FloatArray
    iterations: int
    evaluations: int


def task_residuals(
    chain: SerialChain,
    q: FloatArray,
    p_d: FloatArray,
    r_d: FloatArray,
    free_axis: bool,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Residuals ``(..., 6)``, Jacobians ``(..., 6, n)``, position and orientation errors."""
    frames = chain.frames(q)
    rot, pos = frames[0][..., -1, :, :], frames[1][..., -1, :]
    jac = chain.tip_jacobian_from_frames(*frames)
    e_p = p_d - pos
    if free_axis:
        z, zd = rot[..., :, 2], r_d[..., :, 2]
        normal = np.cross(z, zd)
        norm = np.linalg.norm(normal, axis=-1, keepdims=True)
        angle = axis_angle_between(z, zd)
        e_r = np.where(norm > 1e-15, normal / np.where(norm > 1e-15, norm, 1.0), 0.0)
        e_r = e_r * angle[..., None]
        projector = np.eye(3) - z[..., :, None] * z[..., None, :]
        jac = np.concatenate([jac[..., :3, :], projector @ jac[..., 3:, :]], axis=-2)
    else:
        e_r = rotation_error_vector(rot, r_d)
        angle = rotation_angle(rot, r_d)
    residual = np.concatenate([e_p, e_r], axis=-1)
    return residual, jac, np.linalg.norm(e_p, axis=-1), angle


def damped_step(jf: FloatArray, residual: FloatArray, damping: FloatArray | float) -> FloatArray:
    r"""The damped least-squares step :math:`J^\top (J J^\top + \lambda^2 I)^{-1} r` of a batch.

    Args:
        jf: Jacobians ``(B, m, k)`` of the moving joints.
        residual: residuals ``(B, m)``.
        damping: λ, one value or one per configuration ``(B,)``.

    Never raises: a system LAPACK finds singular in floating point (λ² lost against
    :math:`J J^\top` at a singular configuration) is solved by the pseudo-inverse instead,
    and configurations whose Jacobian or residual is not finite get a zero step.
    """
    jt = np.swapaxes(jf, -1, -2)
    m = jf.shape[-2]
    lam2 = np.asarray(damping, dtype=float) ** 2
    lam2 = lam2.reshape(lam2.shape + (1, 1)) if lam2.ndim else lam2
    lhs = jf @ jt + lam2 * np.eye(m)
    finite = np.asarray(np.isfinite(lhs).all(axis=(-1, -2)) & np.isfinite(residual).all(axis=-1))
    lhs = np.where(finite[..., None, None], lhs, np.eye(m))
    rhs = np.where(finite[..., None], residual, 0.0)[..., None]
    try:
        solved = np.linalg.solve(lhs, rhs)
    except np.linalg.LinAlgError:
        solved = np.linalg.pinv(lhs) @ rhs
    step = (jt @ solved)[..., 0]
    return np.where(finite[..., None] & np.isfinite(step), step, 0.0)


def solve_ik(
    chain: SerialChain,
    q0: FloatArray,
    p_d: FloatArray,
    r_d: FloatArray,
    free: FloatArray | None = None,
    *,
    free_axis: bool = False,
    damping: float = 1e-4,
    max_iterations: int = 30,
    position_tolerance: float = 1e-10,
    orientation_tolerance: float = 1e-10,
) -> IkResult:
    """Solve the pose ``(p_d, r_d)`` from starts ``q0`` ``(B, n)``, moving only ``free`` joints.

    Args:
        chain: the robot.
        q0: start configurations ``(B, n)``.
        p_d: target position ``(3,)`` [m].
        r_d: target rotation ``(3, 3)``.
        free: boolean mask ``(n,)`` of the joints the solver moves (default all).
        free_axis: rotation about the tool z-axis is free.
        damping: λ [m] of the damped least squares.
        max_iterations: Newton steps at most.
        position_tolerance, orientation_tolerance: stop once every configuration is within
            both [m, rad].
    """
    q = np.array(q0, dtype=float, ndmin=2)
    mask = np.ones(chain.n_joints, bool) if free is None else np.asarray(free, bool)
    lo, hi = chain.limits[mask, 0], chain.limits[mask, 1]
    evaluations = 0
    iterations = 0
    for iterations in range(max_iterations + 1):  # noqa: B007
        residual, jac, e_pos, e_rot = task_residuals(chain, q, p_d, r_d, free_axis)
        evaluations += 1
        done = (e_pos <= position_tolerance) & (e_rot <= orientation_tolerance)
        # Newton converges quadratically: configurations still far off after a few steps are
        # on no branch near their start, and more steps would only cost time.
        stuck = (iterations >= 3) & (e_pos > 1e3 * position_tolerance + 1e-4)
        if np.all(done | stuck) or iterations == max_iterations:
            break
        step = damped_step(jac[..., mask], residual, damping)
        step = np.where(done[:, None], 0.0, step)
        q[:, mask] = np.clip(q[:, mask] + step, lo, hi)
    return IkResult(q, e_pos, e_rot, iterations, evaluations)


START_ROUNDS = 40
"""Rounds of three damped-Newton steps each in :func:`pose_ik`."""
START_DAMPING = 1e-2
"""λ [m] of :func:`pose_ik`: far from a solution, small steps converge from more starts."""


def pose_ik(scenario: Any, starts: FloatArray, target: FloatArray) -> FloatArray:
    """Configurations ``(B, n)`` reached from ``starts`` towards the pose ``target`` ``(7,)``,
    or each start towards its own ``(B, 7)`` (the URDF kind's IK of one pose, for
    :mod:`redres.scenario.start` and :mod:`redres.scenario.reachability`)."""
    from redres.spatial.problem import build_spatial_problem
    from redres.spatial.rotations import quaternion_to_matrix

    chain = build_spatial_problem(scenario).spatial_chain
    rotation = quaternion_to_matrix(target[..., 3:])
    q = starts
    # Rounds of a few steps each: solve_ik gives up on starts still far off after three steps
    # (right when tracking a path from the last pose, not from random starts).
    for _ in range(START_ROUNDS):
        result = solve_ik(
            chain,
            q,
            target[..., :3],
            rotation,
            free_axis=scenario.tolerance.free_axis,
            damping=START_DAMPING,
            max_iterations=3,
        )
        q = result.q
        if np.all(result.position_error < 1e-10):
            break
    return q
