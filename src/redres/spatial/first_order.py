r"""The first-order model of one spatial configuration in one pass: residual, Jacobians, clearances.

A per-pose solver (SLSQP, GPM, EJM) asks at every iterate for the task residual r, its Jacobian,
the clearances and their Jacobian. Computed one by one through batched NumPy calls, each costs
tens of microseconds of call overhead on arrays of 3 to 7 numbers. Here one
:meth:`~redres.spatial.chain.SerialChain.state` (pinocchio's C++ where installed: frames and the
world Jacobian together) serves all of them, and the rotation error is computed on the 3×3
numbers directly.

With tip rotation R, position p, target :math:`(p_d, R_d)` and world Jacobian columns
:math:`(v_j, \omega_j)`:

.. math::

    r = \begin{pmatrix} p_d - p \\ e_R \end{pmatrix}, \qquad
    J = \begin{pmatrix} v_j + \omega_j \times p \\ P\,\omega_j \end{pmatrix},

with :math:`e_R = \theta \hat u` the rotation vector of :math:`R_d R^\top` (P = I), or, with a
free tool axis, :math:`e_R = \theta\,\widehat{z \times z_d}` with
:math:`\theta = \angle(z, z_d)` and :math:`P = I - z z^\top` (no motion about the tool axis
counts). With a welder's angles the rotation rows are those of
:meth:`~redres.spatial.weld_angles.WeldTolerance.residual_jacobian`, which need the pose.
These are the numbers of :meth:`SpatialProblem.task_residual` and
:meth:`SpatialProblem.task_jacobian`, to rounding.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from redres.core.robot import FloatArray
from redres.spatial.rotations import rotation_error_vector

if TYPE_CHECKING:
    from redres.spatial.problem import SpatialProblem

_NEAR_PI_SIN = 1e-6


def skew(u: FloatArray) -> FloatArray:
    r""":math:`[u]_\times` ``(3, 3)``, so that :math:`[u]_\times v = u \times v`."""
    x, y, z = u.tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _rotation_error(rot: FloatArray, desired: FloatArray) -> FloatArray:
    """:func:`~redres.spatial.rotations.rotation_error_vector` of one pair, on plain floats."""
    rel = (desired @ rot.T).tolist()
    sx = 0.5 * (rel[2][1] - rel[1][2])
    sy = 0.5 * (rel[0][2] - rel[2][0])
    sz = 0.5 * (rel[1][0] - rel[0][1])
    sin = math.sqrt(sx * sx + sy * sy + sz * sz)
    cos = 0.5 * (rel[0][0] + rel[1][1] + rel[2][2] - 1.0)
    if sin < _NEAR_PI_SIN and cos < 0:  # the axis comes from the symmetric part: rare
        return np.asarray(rotation_error_vector(rot, desired), dtype=float)
    angle = math.atan2(sin, cos)
    scale = angle / sin if sin > 1e-12 else 1.0
    return np.array([sx * scale, sy * scale, sz * scale])


def tip_jacobian(
    problem: SpatialProblem, q: FloatArray, target: FloatArray | None = None
) -> FloatArray:
    """The Jacobian ``(6, n)`` paired with :func:`residual` (module docstring)."""
    chain = problem.spatial_chain
    rot, pos, world = chain.state(q)
    angular = world[3:]
    linear = world[:3] - skew(pos[-1]) @ angular  # v_j + ω_j × p = v_j - [p]× ω_j
    if problem.weld is not None:
        if target is None:
            raise ValueError("a welder's angles: the task Jacobian needs the pose (target)")
        desired = problem.target_rotation(target)
        _, rows = problem.weld.residual_jacobian(rot[-1], desired, target, angular)
        return np.concatenate([linear, rows], axis=0)
    if problem.free_axis:
        z = rot[-1][:, 2]
        angular = angular - np.outer(z, z @ angular)
    return np.concatenate([linear, angular], axis=0)


def residual(problem: SpatialProblem, q: FloatArray, target: FloatArray) -> FloatArray:
    """The signed task residual ``(6,)`` [m, rad] of one configuration (module docstring)."""
    rot_all, pos, _ = problem.spatial_chain.state(q)
    rot = rot_all[-1]
    desired = problem.target_rotation(target)
    if problem.weld is not None:
        e_rot = problem.weld.residual_jacobian(rot, desired, target, np.zeros((3, 0)))[0]
    elif problem.free_axis:
        z, zd = rot[:, 2].tolist(), desired[:, 2].tolist()
        ax = z[1] * zd[2] - z[2] * zd[1]
        ay = z[2] * zd[0] - z[0] * zd[2]
        az = z[0] * zd[1] - z[1] * zd[0]
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        angle = math.atan2(norm, z[0] * zd[0] + z[1] * zd[1] + z[2] * zd[2])
        scale = angle / norm if norm > 1e-15 else 0.0
        e_rot = np.array([ax * scale, ay * scale, az * scale])
    else:
        e_rot = _rotation_error(rot, desired)
    return np.concatenate([np.asarray(target[:3], dtype=float) - pos[-1], e_rot])


def first_order(
    problem: SpatialProblem, q: FloatArray, target: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Residual, its Jacobian, clearances ``(c,)`` [m] and their Jacobian ``(c, n)``, one pass."""
    q = np.asarray(q, dtype=float)
    clearance, jac_c = problem.clearance_jacobian(q)
    return residual(problem, q, target), tip_jacobian(problem, q, target), clearance, jac_c
