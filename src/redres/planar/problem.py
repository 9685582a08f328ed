r"""The planar arm's problem (the paper's eqs. 4-6): per-axis pose errors and circle clearance.

At pose i, with the previous configuration :math:`q_{i-1}` and the target
:math:`x_{d,i} = (x_d, y_d, \varphi_d)`, the step problem is

.. math::

    \min_q \; \|q - q_{i-1}\|_p \quad \text{s.t.} \quad
    |x - x_d| \le \varepsilon_x,\; |y - y_d| \le \varepsilon_y,\;
    |\mathrm{wrap}(\varphi - \varphi_d)| \le \varepsilon_\varphi,\;
    d_{kl}(q) \ge d_0,\; q_{lo} \le q \le q_{hi},\; |q - q_{i-1}| \le \Delta\theta.

The nonlinear constraints are returned as :math:`c(q) \le 0` in their natural units, as a
MATLAB user writes them for ``patternsearch``: :math:`|e_j| - \varepsilon_j` ([m], [m], [rad])
for the task and :math:`d_0 - d_{kl}` [m] for the clearance. (Dividing each by its tolerance
was tried: it makes the multipliers three orders of magnitude smaller than the augmented
Lagrangian's initial estimate of 1, and the pattern search then stalls far from the optimum.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from redres.core.angles import wrap_to_pi
from redres.core.problem import Problem
from redres.core.robot import FloatArray, Robot
from redres.planar import scalar_check
from redres.planar.obstacles import PlanarObstacle
from redres.planar.reachability import wrist_shortfall
from redres.planar.robot import PlanarRobot
from redres.planar.scenario import PlanarScenario
from redres.scenario.model import Norm


@dataclass(frozen=True)
class PlanarProblem(Problem):
    """A planar arm's whole-path problem: robot, targets ``(N, 3)``, start, tolerances,
    obstacles, box.

    Attributes:
        robot: the robot model.
        targets: poses 1..N, shape ``(N, 3)`` ``(x [m], y [m], phi [rad])``.
        initial_joints: configuration before pose 1 [rad].
        tolerance: per-component task tolerance ``(3,)`` ([m], [m], [rad]).
        min_distance: clearance d0 [m].
        control_points: ``(k, 2)`` ``[link, fraction]`` rows.
        clearance_links: links (from 1) whose segment must keep d0.
        obstacles: the obstacles (:mod:`redres.planar.obstacles`), each owning its clearance
            and gradient.
        norm: step norm p.
        step_bounds: per-step box half-widths :math:`\\Delta\\theta` [rad] or ``None``.
        name: scenario name.
    """

    kind: ClassVar[str] = "planar"
    robot: Robot
    targets: FloatArray
    initial_joints: FloatArray
    tolerance: FloatArray
    min_distance: float
    control_points: FloatArray
    clearance_links: tuple[int, ...]
    obstacles: tuple[PlanarObstacle, ...]
    norm: Norm
    step_bounds: FloatArray | None
    name: str = ""
    max_step: FloatArray | None = None

    @property
    def has_clearance(self) -> bool:
        return len(self.obstacles) > 0 and (
            self.control_points.shape[0] > 0 or len(self.clearance_links) > 0
        )

    def pose_errors(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Absolute task errors ``(..., 3)``: |dx| [m], |dy| [m], |wrapped dphi| [rad]."""
        pose = self.robot.end_effector_pose(q)
        diff = pose - target
        return np.abs(np.concatenate([diff[..., :2], wrap_to_pi(diff[..., 2:])], axis=-1))

    def task_errors(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Position error [m] and orientation error [rad] ``(..., 2)``, as :meth:`task_tolerances`.

        For a planar arm the position error is the larger per-axis error.
        """
        return self._task_from_pose(self.pose_errors(q, target))

    @staticmethod
    def _task_from_pose(errors: FloatArray) -> FloatArray:
        return np.stack([np.max(errors[..., :2], axis=-1), errors[..., 2]], axis=-1)

    @property
    def task_tolerances(self) -> tuple[float, float]:
        """Tolerances of :meth:`task_errors`: position [m], orientation [rad]."""
        return float(self.tolerance[0]), float(self.tolerance[2])

    def packed_circles(self) -> tuple[FloatArray, FloatArray] | None:
        """Centres ``(o, 2)`` and radii ``(o,)`` [m] of the obstacles for the compiled kernels,
        when every obstacle packs as a circle (``None`` otherwise)."""
        memo: dict[str, tuple[FloatArray, FloatArray] | None] = self.__dict__.setdefault(
            "_packed_circles", {}
        )
        if "circles" not in memo:  # asked at every check of one configuration: remember it
            packed = [obstacle.packed_circle for obstacle in self.obstacles]
            rows = np.array(packed if None not in packed else [], dtype=float).reshape(-1, 3)
            memo["circles"] = (
                None
                if None in packed
                else (np.ascontiguousarray(rows[:, :2]), np.ascontiguousarray(rows[:, 2]))
            )
        return memo["circles"]

    def _link_ends(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        joints = self.robot.joint_positions(q)
        links = np.array(self.clearance_links)
        return joints[..., links - 1, :], joints[..., links, :]

    def clearances(self, q: FloatArray) -> FloatArray:
        """Clearance of every control point, then every link, from every obstacle,
        ``(..., c)`` [m], point-major (one entry per obstacle within a point or link)."""
        if not self.obstacles or not (self.control_points.shape[0] or self.clearance_links):
            return np.zeros(np.shape(q)[:-1] + (0,))
        parts = []
        if self.control_points.shape[0]:
            points = self.robot.control_points(q, self.control_points)
            parts.append(np.stack([o.point_clearance(points) for o in self.obstacles], axis=-1))
        if self.clearance_links:
            start, end = self._link_ends(q)
            parts.append(
                np.stack([o.segment_clearance(start, end) for o in self.obstacles], axis=-1)
            )
        return np.concatenate([p.reshape(p.shape[:-2] + (-1,)) for p in parts], axis=-1)

    def task_residual(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Signed task error :math:`x_d - f(q)` ``(3,)``, the angle wrapped to [-pi, pi)."""
        diff = np.asarray(target, dtype=float) - self.robot.end_effector_pose(q)
        return np.concatenate([diff[:2], wrap_to_pi(diff[2:])])

    def task_jacobian(self, q: FloatArray, target: FloatArray | None = None) -> FloatArray:
        """Jacobian ``(3, n)`` of the pose, paired with :meth:`task_residual`."""
        return self.robot.jacobian(q)

    def clearance_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        r"""Clearances ``(c,)`` [m] and their Jacobian ``(c, n)`` [m/rad] at one configuration.

        The rows are in the order of :meth:`clearances`. A point's row is
        :math:`\nabla_p \rho^\top J_p` (the obstacle's gradient through the control point's
        Jacobian); a link's is that of the point at the nearest fraction :math:`t^*`
        (envelope theorem, :mod:`redres.planar.obstacles.base`).
        """
        q = np.asarray(q, dtype=float)
        robot = self.robot
        values = self.clearances(q)
        n = robot.n_joints
        if values.size == 0:
            return values, np.zeros((0, n))
        rows = []
        if self.control_points.shape[0]:
            rows.append(self._point_rows(q))
        if self.clearance_links:
            start, end = self._link_ends(q)
            links = np.array(self.clearance_links)
            t = np.stack([o.segment_fraction(start, end) for o in self.obstacles], axis=1)
            spec = np.column_stack([np.repeat(links, len(self.obstacles)), t.reshape(-1)])
            points = robot.control_points(q, spec).reshape(len(links), len(self.obstacles), -1)
            jac = robot.control_point_jacobian(q, spec).reshape(
                len(links), len(self.obstacles), -1, n
            )
            unit = np.stack(
                [o.point_gradient(points[:, j]) for j, o in enumerate(self.obstacles)], axis=1
            )
            rows.append(np.einsum("lod,lodn->lon", unit, jac).reshape(-1, n))
        return values, np.concatenate(rows, axis=0)

    def clearance_jacobians(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`clearance_jacobian` of configurations ``(N, n)``: clearances ``(N, c)`` [m]
        and Jacobians ``(N, c, n)`` [m/rad], the same numbers; control points in one
        vectorised pass (a clearance link's nearest fraction differs per configuration, so
        with links each configuration is done alone)."""
        q = np.asarray(q, dtype=float)
        n = self.robot.n_joints
        if self.clearance_links or not self.obstacles or not self.control_points.shape[0]:
            pairs = [self.clearance_jacobian(row) for row in q]
            values = np.array([v for v, _ in pairs], dtype=float).reshape(q.shape[0], -1)
            grads = np.array([g for _, g in pairs], dtype=float).reshape(q.shape[0], -1, n)
            return values, grads
        return self.clearances(q), self._point_rows(q)

    def _point_rows(self, q: FloatArray) -> FloatArray:
        r"""The control points' clearance Jacobian rows ``(..., k o, n)`` of ``q`` ``(..., n)``:
        :math:`\nabla_p \rho^\top J_p` per point and obstacle, point-major."""
        robot = self.robot
        points = robot.control_points(q, self.control_points)  # (..., k, 2)
        jac = robot.control_point_jacobian(q, self.control_points)  # (..., k, 2, n)
        unit = np.stack([o.point_gradient(points) for o in self.obstacles], axis=-2)
        rows = np.einsum("...kod,...kdn->...kon", unit, jac)
        return rows.reshape(np.shape(q)[:-1] + (-1, robot.n_joints))

    def constraints(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Nonlinear constraints ``c(q) <= 0``, shape ``(..., 3 + c)`` (module docstring)."""
        return self.check(q, target)[2]

    def check(self, q: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`task_errors`, :meth:`clearances` and :meth:`constraints` of ``q`` at once.

        Each of the kinematics is computed once (the three methods alone would compute the
        pose errors twice and the clearances twice), with the same numbers.
        """
        if scalar_check.applies(self, q):  # one planar configuration: the same numbers, faster
            return scalar_check.check_one(self, q, target)
        pose = self.pose_errors(q, target)
        clearances = self.clearances(q)
        constraints = np.concatenate(
            [pose - self.tolerance, self.min_distance - clearances], axis=-1
        )
        return self._task_from_pose(pose), clearances, constraints

    def clearance_pair_names(self) -> list[str]:
        """``control point 1 (link 2 at 0.5) and obstacles[0]``, ... per entry of
        :meth:`clearances`."""
        from redres.planar.clearance_report import clearance_pair_names

        return clearance_pair_names(self)

    def reach_shortfall(self, target: FloatArray) -> float:
        """How far [m] the target's wrist point lies outside the arm's reach (0 if inside).

        For a planar arm the tool link is fixed by the orientation, so the target is reachable
        exactly when its wrist point :math:`w = p - l_n(\\cos\\varphi, \\sin\\varphi)` lies in
        the annulus the first n - 1 links sweep around the base:
        :math:`\\max(0, 2\\max_j l_j - \\sum_j l_j) \\le \\|w - b\\| \\le \\sum_j l_j`.
        Other robots report 0 (unknown).
        """
        robot = self.robot
        if not isinstance(robot, PlanarRobot):
            return 0.0
        return float(wrist_shortfall(robot.link_lengths, robot.base, np.asarray(target)[:3]))


def build_planar_problem(scenario: PlanarScenario) -> PlanarProblem:
    """Turn a planar scenario into its problem (the robot model built from its spec)."""
    spec = scenario.robot
    limits = None if spec.joint_limits is None else np.array(spec.joint_limits, dtype=float)
    robot = PlanarRobot(np.array(spec.link_lengths), np.array(spec.base), limits)
    step_bounds = scenario.solver.step_bounds
    return PlanarProblem(
        robot=robot,
        targets=np.asarray(scenario.targets, dtype=float),
        initial_joints=scenario.initial_joints(),
        tolerance=np.array(
            [
                scenario.tolerance.position,
                scenario.tolerance.position,
                scenario.tolerance.orientation,
            ]
        ),
        min_distance=scenario.clearance.min_distance,
        control_points=np.array(scenario.clearance.control_points, dtype=float).reshape(-1, 2),
        clearance_links=scenario.clearance.links,
        obstacles=scenario.obstacles,
        norm=scenario.solver.norm,
        step_bounds=None if step_bounds is None else np.array(step_bounds),
        name=scenario.name,
        max_step=scenario.solver.max_step_array(),
    )
