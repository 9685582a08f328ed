r"""First-order model of a step problem: signed task error and the clearances' Jacobian.

The Jacobian-based baselines (GPM, EJM) and SLSQP need derivatives of what
:class:`~redres.problem.Problem` evaluates. Everything here is built on the robot's analytic
:meth:`~redres.robots.base.Robot.jacobian` and
:meth:`~redres.robots.base.Robot.control_point_jacobian`.

Clearance of a point p from a circle (c, r) is :math:`\rho = \|p - c\| - r`, so
:math:`\nabla_q \rho = \hat u^\top J_p` with :math:`\hat u = (p - c)/\|p - c\|`. For a link
segment the closest point sits at a fraction t* of the link; by the envelope theorem (t* is a
minimiser, or a clipped end that does not move along the link) the gradient is that of the
control point at fraction t*, so the same formula applies with ``points = [[link, t*]]``.

A problem may bring its own first-order model instead (:class:`FirstOrderModel`: a spatial
arm's :class:`~redres.spatial.problem.SpatialProblem` does, with a 6-vector pose residual and
capsule clearances); the functions here then delegate to it, so the baselines see one model
whatever the arm. The planar path is unchanged.
"""

from __future__ import annotations

from typing import Protocol, TypeGuard, runtime_checkable

import numpy as np

from redres.problem import Problem, wrap_angle
from redres.robots.base import FloatArray


@runtime_checkable
class FirstOrderModel(Protocol):
    r"""A problem that states its own signed task residual, its Jacobian and clearance gradients.

    The residual r ``(m,)`` and Jacobian J ``(m, n)`` pair so that :math:`\dot r = -J \dot q`
    (moving by :math:`J^+ r` reduces r); ``problem.tolerance`` bounds each component of r.
    """

    def task_residual(self, q: FloatArray, target: FloatArray) -> FloatArray: ...

    def task_jacobian(self, q: FloatArray) -> FloatArray: ...

    def clearance_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]: ...


_MODEL_CLASSES: dict[type, bool] = {}


def has_model(problem: Problem) -> TypeGuard[FirstOrderModel]:
    """Whether ``problem`` is a :class:`FirstOrderModel`, checked once per class: the protocol
    check on an instance walks its attributes each time (tens of us at every evaluation)."""
    kind = type(problem)
    found = _MODEL_CLASSES.get(kind)
    if found is None:
        found = _MODEL_CLASSES[kind] = issubclass(kind, FirstOrderModel)
    return found


def first_order(
    problem: Problem, q: FloatArray, target: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """:func:`task_error`, :func:`task_jacobian` and :func:`clearance_jacobian` at one q.

    A problem with a ``first_order`` method (a spatial arm's) computes the four in one pass.
    """
    combined = getattr(problem, "first_order", None)
    if combined is not None:
        return combined(q, target)
    clearance, jac_c = clearance_jacobian(problem, q)
    return task_error(problem, q, target), task_jacobian(problem, q), clearance, jac_c


def task_error(problem: Problem, q: FloatArray, target: FloatArray) -> FloatArray:
    """Signed task error :math:`x_d - f(q)` ``(m,)``, angles wrapped to [-pi, pi) [m, rad].

    Components from index 2 on are angles, as in :meth:`Problem.pose_errors`; a
    :class:`FirstOrderModel` gives its ``task_residual`` instead.
    """
    if has_model(problem):
        return problem.task_residual(q, target)
    diff = np.asarray(target, dtype=float) - problem.robot.end_effector_pose(q)
    return np.concatenate([diff[:2], wrap_angle(diff[2:])])


def task_jacobian(problem: Problem, q: FloatArray) -> FloatArray:
    """Jacobian ``(m, n)`` paired with :func:`task_error`: the robot's, or the model's own."""
    if has_model(problem):
        return problem.task_jacobian(q)
    return problem.robot.jacobian(q)


def _unit_rows(points: FloatArray, centers: FloatArray) -> FloatArray:
    """Unit vectors from every centre to every point, ``(k, o, d)``."""
    diff = points[:, None, :] - centers[None, :, : points.shape[-1]]
    norm = np.linalg.norm(diff, axis=-1, keepdims=True)
    # A point exactly at a centre has no defined direction; any unit vector is a subgradient.
    return diff / np.where(norm > 0.0, norm, 1.0)


def clearance_jacobian(problem: Problem, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Clearances ``(c,)`` [m] and their Jacobian ``(c, n)`` [m/rad] at one configuration.

    The rows are in the order of :meth:`Problem.clearances`: control points (point-major, one
    row per obstacle), then clearance links; a :class:`FirstOrderModel` gives its own.
    """
    if has_model(problem):
        return problem.clearance_jacobian(q)
    q = np.asarray(q, dtype=float)
    robot = problem.robot
    centers = problem.obstacle_centers
    values = problem.clearances(q)
    n = robot.n_joints
    if values.size == 0:
        return values, np.zeros((0, n))
    rows = []
    if problem.control_points.shape[0]:
        points = robot.control_points(q, problem.control_points)
        jac = robot.control_point_jacobian(q, problem.control_points)
        unit = _unit_rows(points, centers)
        rows.append(np.einsum("kod,kdn->kon", unit, jac).reshape(-1, n))
    if problem.clearance_links:
        joints = robot.joint_positions(q)
        links = np.array(problem.clearance_links)
        a, b = joints[links - 1], joints[links]
        ab = b - a
        ac = centers[None, :, :] - a[:, None, :]
        length2 = np.sum(ab * ab, axis=-1)[:, None]
        t = np.sum(ac * ab[:, None, :], axis=-1) / np.where(length2 > 0, length2, 1.0)
        t = np.clip(t, 0.0, 1.0)  # (l, o): fraction of the closest point on each link
        spec = np.column_stack([np.repeat(links, centers.shape[0]), t.reshape(-1)])
        points = robot.control_points(q, spec).reshape(len(links), -1, ab.shape[-1])
        jac = robot.control_point_jacobian(q, spec).reshape(len(links), centers.shape[0], -1, n)
        diff = points - centers[None, :, :]
        norm = np.linalg.norm(diff, axis=-1, keepdims=True)
        unit = diff / np.where(norm > 0.0, norm, 1.0)
        rows.append(np.einsum("lod,lodn->lon", unit, jac).reshape(-1, n))
    return values, np.concatenate(rows, axis=0)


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
