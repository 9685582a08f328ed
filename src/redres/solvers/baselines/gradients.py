r"""First-order model of a step problem, and the linear algebra the baselines build on it.

The Jacobian-based baselines (GPM, EJM) and SLSQP need derivatives of what
:class:`~redres.core.problem.Problem` evaluates: every problem states its own first-order model
(:meth:`~redres.core.problem.Problem.task_residual` r ``(m,)`` and
:meth:`~redres.core.problem.Problem.task_jacobian` J ``(m, n)``, paired so that
:math:`\dot r = -J \dot q`, and :meth:`~redres.core.problem.Problem.clearance_jacobian`), so the
baselines see one model whatever the arm: the planar one per axis with each obstacle's own
gradient (:mod:`redres.planar.obstacles`), the spatial one with a 6-vector pose residual and
capsule clearances.
"""

from __future__ import annotations

import numpy as np

from redres.core.problem import Problem
from redres.core.robot import FloatArray


def first_order(
    problem: Problem, q: FloatArray, target: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """:func:`task_error`, :func:`task_jacobian` and :func:`clearance_jacobian` at one q, in
    one pass where the problem has one (:meth:`~redres.core.problem.Problem.first_order`)."""
    return problem.first_order(q, target)


def task_error(problem: Problem, q: FloatArray, target: FloatArray) -> FloatArray:
    """Signed task residual ``(m,)`` of the problem's first-order model
    (:meth:`~redres.core.problem.Problem.task_residual`)."""
    return problem.task_residual(q, target)


def task_jacobian(problem: Problem, q: FloatArray, target: FloatArray | None = None) -> FloatArray:
    """Jacobian ``(m, n)`` paired with :func:`task_error` at pose ``target`` (needed where the
    residual is measured in the pose's frame: a welder's angles)
    (:meth:`~redres.core.problem.Problem.task_jacobian`)."""
    return problem.task_jacobian(q, target)


def clearance_jacobian(problem: Problem, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Clearances ``(c,)`` [m] and their Jacobian ``(c, n)`` [m/rad] at one configuration,
    in the order of :meth:`~redres.core.problem.Problem.clearances`."""
    return problem.clearance_jacobian(q)


def pseudo_inverse(jac: FloatArray, damping: float = 0.0) -> FloatArray:
    r"""Moore-Penrose pseudo-inverse, or the damped least-squares inverse when ``damping > 0``.

    :math:`J^+ = J^\top (J J^\top + \lambda^2 I)^{-1}` (Nakamura & Hanafusa 1986; Wampler 1986);
    with :math:`\lambda = 0` it is computed by SVD, dropping singular values below 1e-12 times
    the largest, which is :math:`J^\top (J J^\top)^{-1}` away from singularities.
    """
    if damping == 0.0:
        return np.asarray(np.linalg.pinv(jac, rcond=1e-12), dtype=np.float64)
    m = jac.shape[0]
    return jac.T @ np.linalg.solve(jac @ jac.T + damping**2 * np.eye(m), np.eye(m))


def null_space_projector(jac: FloatArray) -> FloatArray:
    r"""Orthogonal projector on the null space of J: :math:`N = I - J^+ J` ``(n, n)``."""
    return np.eye(jac.shape[1]) - pseudo_inverse(jac) @ jac
