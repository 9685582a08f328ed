r"""The planar kind's numeric IK of one pose, for start configurations (``scenario.start``).

Damped Newton on :math:`r = (x_d - x, y_d - y, \mathrm{wrap}(\varphi_d - \varphi))` from many
starts at once, each result moved to the 2π-equivalent nearest its start's seed (every joint
is revolute).
"""

from __future__ import annotations

import numpy as np

from redres.core.robot import FloatArray
from redres.planar.problem import build_planar_problem
from redres.planar.scenario import PlanarScenario
from redres.planar.self_motion import make_continuous


def pose_ik(scenario: PlanarScenario, starts: FloatArray, target: FloatArray) -> FloatArray:
    """Configurations ``(B, n)`` reached from ``starts`` (row 0 the seed) towards ``target``
    ``(3,)``, or each start towards its own ``(B, 3)``."""
    robot = build_planar_problem(scenario).robot
    q = np.array(starts, dtype=float)
    limits = robot.joint_limits
    for _ in range(100):
        pose = robot.end_effector_pose(q)
        residual = target - pose
        residual[:, 2] = np.remainder(residual[:, 2] + np.pi, 2 * np.pi) - np.pi
        if np.max(np.abs(residual)) < 1e-13:
            break
        jac = robot.jacobian(q)
        lhs = jac @ np.swapaxes(jac, -1, -2) + 1e-8 * np.eye(3)
        q += (np.swapaxes(jac, -1, -2) @ np.linalg.solve(lhs, residual[..., None]))[..., 0]
        if limits is not None:
            q = np.clip(q, limits[:, 0], limits[:, 1])
    return np.array([make_continuous(row, starts[0], limits) for row in q])
