r"""A bound for any arm: the tool must move, and each joint moves it by at most its lever arm.

Along step i the arm goes from :math:`q_{i-1}` to :math:`q_i` (each joint by its wrapped
difference :math:`\Delta q_j`). On the straight joint-space segment between them the tool point
moves at speed :math:`\le \sum_j R_j |\dot q_j|`, with :math:`R_j` an upper bound of the
distance from joint j's axis to the tool point (1 for a prismatic joint), and the tool frame
turns by at most :math:`\sum_{j\ \mathrm{revolute}} |\Delta q_j|` (the angle of a product of
rotations is at most the sum of their angles). With the targets' tolerances ε (pose 0 is the
initial joints' own pose, met exactly), the achieved poses are within ε of the targets, so

.. math::

    \sum_j R_j |\Delta q_j| \ge \max(0, \|t_i - t_{i-1}\| - \varepsilon_{p,i} - \varepsilon_{p,i-1})
    = B_i,\qquad
    \sum_j |\Delta q_j| \ge \max(0, \angle(t_i, t_{i-1}) - \varepsilon_{o,i} - \varepsilon_{o,i-1})
    = A_i,

and the least :math:`\sum_j |\Delta q_j|` meeting both is :math:`\max(A_i, B_i / \max_j R_j)`
(put all the motion on the joint with the longest lever). Summed over the steps it bounds every
trajectory that meets every pose within its tolerance, whatever the clearance and the limits
(they only remove trajectories). The angle is the whole rotation's for a full orientation and
the tool axis's for a free tool axis; for a planar arm it is the wrapped change of φ, which
:math:`\varphi = \sum_j q_j` makes exact, and the position tolerance is a per-axis box, so its
radius is :math:`\sqrt 2\,\varepsilon`. The verifier's rounding slack is added to every ε.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from redres.core.angles import wrap_to_pi
from redres.core.problem import Problem
from redres.core.robot import FloatArray
from redres.planar.problem import PlanarProblem
from redres.planar.robot import PlanarRobot
from redres.verify.verdict import SLACK


def _combine(position: FloatArray, lever: float, angle: FloatArray) -> FloatArray:
    """Per-step bound ``max(A_i, B_i / R)`` from the clipped displacements [rad]."""
    moved = np.maximum(position, 0.0) / lever if lever > 0.0 else np.zeros_like(position)
    return np.maximum(np.maximum(angle, 0.0), moved)


def planar_steps(problem: PlanarProblem) -> FloatArray:
    """The per-step bounds ``(N,)`` [rad] of a planar arm (module docstring)."""
    robot = problem.robot
    start_pose = robot.end_effector_pose(np.asarray(problem.initial_joints, dtype=float))
    poses = np.vstack([start_pose, problem.targets])
    tol = np.asarray(problem.tolerance, dtype=float) + SLACK
    eps_p = np.concatenate([[0.0], np.full(problem.n_poses, np.sqrt(2.0) * max(tol[0], tol[1]))])
    eps_o = np.concatenate([[0.0], np.full(problem.n_poses, tol[2])])
    moved = np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1)
    turned = np.abs(wrap_to_pi(np.diff(poses[:, 2])))
    assert isinstance(robot, PlanarRobot)
    lever = float(np.sum(robot.link_lengths))  # joint 1 to the tool: at most every link
    return _combine(moved - eps_p[1:] - eps_p[:-1], lever, turned - eps_o[1:] - eps_o[:-1])


def spatial_steps(problem: Problem) -> FloatArray:
    """The per-step bounds ``(N,)`` [rad] of a URDF arm (module docstring)."""
    from redres.spatial.problem import SpatialProblem
    from redres.spatial.rotations import axis_angle_between, rotation_angle

    problem = cast(SpatialProblem, problem)
    chain = problem.spatial_chain
    rot0, pos0 = chain.tip_transform(np.asarray(problem.initial_joints, dtype=float))
    rotations = np.concatenate([rot0[None], problem.target_rotation(problem.targets)])
    positions = np.vstack([pos0, problem.targets[:, :3]])
    eps_p = np.concatenate([[0.0], np.full(problem.n_poses, problem.position_tolerance + SLACK)])
    # a welder's angles: the largest angle their box allows (the bound must relax, not tighten)
    eps_o = np.concatenate([[0.0], np.full(problem.n_poses, problem.orientation_radius)])
    eps_o[1:] += SLACK
    moved = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    if problem.free_axis:
        turned = axis_angle_between(rotations[1:, :, 2], rotations[:-1, :, 2])
    else:
        turned = rotation_angle(rotations[:-1], rotations[1:])
    # Prismatic joints do not turn the tool: the revolute ones' sum, at most the whole sum.
    angle = turned - eps_o[1:] - eps_o[:-1]
    return _combine(moved - eps_p[1:] - eps_p[:-1], _longest_lever(chain), angle)


def _longest_lever(chain: object) -> float:
    r"""An upper bound of every joint's lever arm to the tool point [m] (1 for a prismatic
    joint, whose speed is its own): joint 1's origin is fixed, and from it the tool point is
    the sum of the rigid offsets plus each prismatic joint's travel (``reach_ball``), so no
    joint axis is farther from the tool than that radius."""
    _, radius = chain.reach_ball()  # type: ignore[attr-defined]
    prismatic = any(t != "revolute" for t in chain.joint_types)  # type: ignore[attr-defined]
    return max(float(radius), 1.0 if prismatic else 0.0)


def displacement_bound(problem: Problem) -> float:
    r""":math:`\sum_i \max(A_i, B_i / R)` [rad]: a bound of every trajectory that meets the
    problem's poses within their tolerances (module docstring)."""
    if problem.kind == "planar":
        return float(np.sum(planar_steps(cast(PlanarProblem, problem))))
    steps = spatial_steps(problem)
    return float(np.sum(steps))
