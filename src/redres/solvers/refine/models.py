r"""Each pose's linear model :math:`A\delta \le b` for the refinement, planar and spatial.

**Planar** (tolerance a box per component): with the signed task error
:math:`e = x_d - f(q)` and :math:`J = \partial f/\partial q`, :math:`|e - J\delta| \le \epsilon`
componentwise; clearances :math:`d + G\delta \ge d_0` (:mod:`~redres.solvers.baselines.gradients`).

**Spatial** (tolerance balls): with the residual :math:`r = (p_d - p, e_R)` of
:meth:`~redres.spatial.problem.SpatialProblem.task_residual` (its rotation part's norm is the
orientation error, also with a free tool axis) and :math:`\dot r = -J\dot q`, the balls
:math:`\|r_p - J_p\delta\| \le \varepsilon_p`, :math:`\|r_R - J_R\delta\| \le \varepsilon_\theta`
are replaced by the polytopes :math:`u_k^\top(r - J\delta) \le \rho\,\varepsilon` over
:data:`DIRECTIONS` (a Fibonacci sphere), with :math:`\rho = \cos\theta_c` for their covering
angle :math:`\theta_c`, which lie inside the balls. With a welder's angles
(:mod:`redres.spatial.weld_angles`) the rotation part of r is :math:`-(\alpha, \beta, \gamma)`
and its tolerance a box: :math:`|r_k - J_k\delta| \le` the angle's limit, row by row. Every
right-hand side is at least 0, so :math:`\delta = 0` is always a solution of the model (a pose
already past a facet may not go further past it). The true constraints decide in the end
(:meth:`feasible`).
"""

from __future__ import annotations

from typing import cast

import numpy as np

from redres.core.angles import wrap_to_pi
from redres.core.problem import Problem
from redres.core.robot import FloatArray
from redres.planar.problem import PlanarProblem
from redres.planar.robot import PlanarRobot
from redres.solvers.baselines.gradients import clearance_jacobian, task_error, task_jacobian


def fibonacci_directions(count: int) -> FloatArray:
    """``count`` unit vectors spread evenly over the sphere ``(count, 3)``."""
    k = np.arange(count) + 0.5
    z = 1.0 - 2.0 * k / count
    phi = np.pi * (1.0 + 5.0**0.5) * k
    r = np.sqrt(1.0 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def covering_cosine(directions: FloatArray, samples: int = 20000) -> float:
    """cos of the largest angle from a unit vector to its nearest direction, estimated on a
    dense Fibonacci set (less a margin of 1e-3 for the points between)."""
    probe = fibonacci_directions(samples)
    return float(np.min(np.max(probe @ directions.T, axis=1))) - 1e-3


DIRECTIONS = fibonacci_directions(64)
CLEARANCE_MARGIN = 1e-6
"""[m] kept above d0 by the model: at a vertex with the clearance active the LP lands on d0
exactly and the true (curved) clearance would fall just below it."""
RHO = covering_cosine(DIRECTIONS)
"""Polytope radius as a fraction of the ball's (0.9435 with 64 directions)."""


class PoseModelBase:
    """The per-pose answers of a :class:`~redres.solvers.refine.slp.PoseModel` with a
    per-component box tolerance; :class:`SpatialPoseModel` changes the rows and residual."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        limits = problem.robot.joint_limits
        n = problem.n_joints
        self.lower = np.full(n, -np.inf) if limits is None else limits[:, 0]
        self.upper = np.full(n, np.inf) if limits is None else limits[:, 1]

    def rows(self, index: int, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        problem = self.problem
        target = problem.targets[index]
        e = task_error(problem, q, target)
        jac = task_jacobian(problem, q, target)
        tol = np.asarray(problem.tolerance, dtype=float)
        a = [-jac, jac]
        b = [np.maximum(tol - e, 0.0), np.maximum(tol + e, 0.0)]
        values, grad = clearance_jacobian(problem, q)
        if values.size:
            a.append(-grad)
            b.append(np.maximum(values - problem.min_distance - CLEARANCE_MARGIN, 0.0))
        return np.vstack(a), np.concatenate(b)

    def residual(self, index: int, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Task residual and its Jacobian (r(q + δ) ≈ r - Jδ)."""
        target = self.problem.targets[index]
        return task_error(self.problem, q, target), task_jacobian(self.problem, q, target)

    def correct(self, index: int, q: FloatArray, delta: FloatArray) -> FloatArray:
        r"""Second-order correction of the move: from :math:`q' = q + \delta`, the least-norm
        :math:`c = J(q')^+ (r(q') - (r(q) - J(q)\delta))` so that the task residual at
        :math:`q' + c` is the one the linear model predicted (to second order in c)."""
        r, jac = self.residual(index, q)
        moved = q + delta
        r_new, jac_new = self.residual(index, moved)
        predicted = r - jac @ delta
        step = np.linalg.lstsq(jac_new, r_new - predicted, rcond=1e-10)[0]
        return np.asarray(moved + step)

    def feasible(self, index: int, q: FloatArray) -> bool:
        constraints = self.problem.constraints(q, self.problem.targets[index])
        inside = np.all((q >= self.lower) & (q <= self.upper))
        return bool(np.all(constraints <= 0.0) and inside)


class PlanarPoseModel(PoseModelBase):
    """:class:`~redres.solvers.refine.slp.PoseModel` of a planar problem, with the batched
    answers the refinement asks for every pose at once."""

    def _planar(self) -> tuple[PlanarProblem, PlanarRobot]:
        """The problem and robot as the planar kind's (a box tolerance is the planar kind's)."""
        problem = cast(PlanarProblem, self.problem)
        return problem, cast(PlanarRobot, problem.robot)

    def all_rows(self, path: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`rows` of every pose of ``path`` ``(N, n)`` at once, the same numbers: ``A``
        ``(N, m, n)`` and ``b`` ``(N, m)``; vectorised over the poses for a planar arm (a
        pose's rows cost tens of NumPy calls, and an LP needs every pose's)."""
        problem, robot = self._planar()
        path = np.asarray(path, dtype=float)
        # task_residual per pose: x_d - f(q), the angle wrapped to [-pi, pi).
        diff = problem.targets[: path.shape[0]] - robot.end_effector_pose(path)
        e = np.concatenate([diff[:, :2], wrap_to_pi(diff[:, 2:])], axis=-1)
        jac = robot.jacobian(path)
        tol = np.asarray(problem.tolerance, dtype=float)
        a = [-jac, jac]
        b = [np.maximum(tol - e, 0.0), np.maximum(tol + e, 0.0)]
        values, grad = problem.clearance_jacobians(path)
        if values.shape[-1]:
            a.append(-grad)
            b.append(np.maximum(values - problem.min_distance - CLEARANCE_MARGIN, 0.0))
        return np.concatenate(a, axis=1), np.concatenate(b, axis=1)

    def all_feasible(self, q: FloatArray, poses: np.ndarray) -> np.ndarray:
        """:meth:`feasible` of configurations ``q`` ``(k, n)`` at poses ``poses`` ``(k,)``
        (0-based), ``(k,)``, vectorised for a planar arm."""
        problem, _ = self._planar()
        q = np.asarray(q, dtype=float)
        constraints = problem.constraints(q, problem.targets[poses])
        inside = np.all((q >= self.lower) & (q <= self.upper), axis=-1)
        return np.asarray(np.all(constraints <= 0.0, axis=-1) & inside)

    def all_correct(self, poses: np.ndarray, q: FloatArray, delta: FloatArray) -> FloatArray:
        """:meth:`correct` of configurations ``q`` ``(k, n)`` at poses ``poses`` ``(k,)``
        moved by ``delta``, the same numbers; the kinematics vectorised for a planar arm."""
        problem, robot = self._planar()
        targets = problem.targets[poses]
        moved = q + delta
        both = np.concatenate([q, moved])
        diff = np.concatenate([targets, targets]) - robot.end_effector_pose(both)
        r = np.concatenate([diff[:, :2], wrap_to_pi(diff[:, 2:])], axis=-1)
        jac = robot.jacobian(both)
        k = q.shape[0]
        out = np.empty_like(moved)
        for i in range(k):  # lstsq solves one system at a time
            predicted = r[i] - jac[i] @ delta[i]
            step = np.linalg.lstsq(jac[k + i], r[k + i] - predicted, rcond=1e-10)[0]
            out[i] = moved[i] + step
        return out


class SpatialPoseModel(PoseModelBase):
    """:class:`~redres.solvers.refine.slp.PoseModel` of a spatial problem (module docstring)."""

    def residual(self, index: int, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        problem = self.problem
        target = problem.targets[index]
        return problem.task_residual(q, target), problem.task_jacobian(q, target)

    def rows(self, index: int, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        problem = self.problem
        target = problem.targets[index]
        r = problem.task_residual(q, target)
        jac = problem.task_jacobian(q, target)
        eps_p, eps_r = problem.task_tolerances
        a = [-DIRECTIONS @ jac[:3]]
        b = [np.maximum(RHO * eps_p - DIRECTIONS @ r[:3], 0.0)]
        weld = getattr(problem, "weld", None)
        if weld is None:
            a.append(-DIRECTIONS @ jac[3:])
            b.append(np.maximum(RHO * eps_r - DIRECTIONS @ r[3:], 0.0))
        else:  # the welder's angles are a box: |r_k - J_k δ| <= limit_k, k = travel, work (, twist)
            k = weld.limits.size
            a += [-jac[3 : 3 + k], jac[3 : 3 + k]]
            b += [
                np.maximum(weld.limits - r[3 : 3 + k], 0.0),
                np.maximum(weld.limits + r[3 : 3 + k], 0.0),
            ]
        values, grad = problem.clearance_jacobian(q)
        if values.size:
            a.append(-grad)
            b.append(np.maximum(values - problem.min_distance - CLEARANCE_MARGIN, 0.0))
        return np.vstack(a), np.concatenate(b)
