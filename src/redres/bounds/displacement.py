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

**Windows.** The argument holds between any two poses i < k, not only consecutive ones: the
straight segment from :math:`q_i` to :math:`q_k` (wrapped differences) reaches a configuration
of pose k, and :math:`\|q_k - q_i\|_1 \le \sum_{i < m \le k} \|\Delta q_m\|_1` (triangle
inequality). So for any increasing poses :math:`0 = i_0 < i_1 < \dots` the sum of the pair
bounds :math:`w(i_{m-1}, i_m)` bounds every trajectory, and the best such chain (a longest
path over the poses, windows up to :data:`WINDOW` poses long) is the bound. A window pays the
tolerances once where single steps pay them at every pose: on a circle of 4.4 mm steps with a
1 mm tolerance a step keeps 2.4 mm of its motion, a window of 6 steps 24 of 26 mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from redres.core.angles import wrap_to_pi
from redres.core.problem import Problem
from redres.core.robot import FloatArray
from redres.planar.problem import PlanarProblem
from redres.planar.robot import PlanarRobot
from redres.verify.verdict import SLACK

WINDOW = 64
"""Longest window [poses] of the chain (module docstring): the search costs N × WINDOW pairs."""


@dataclass(frozen=True)
class Track:
    """The poses a trajectory must meet, pose 0 the initial joints' own (met exactly).

    Attributes:
        positions: ``(N + 1, d)`` tool positions [m].
        angles: ``(N + 1,)`` tool angles φ [rad] (planar), or ``None``.
        frames: ``(N + 1, 3, 3)`` tool rotations, or ``(N + 1, 3)`` tool axes (free axis);
            ``None`` for a planar arm.
        eps_position: ``(N + 1,)`` position tolerance radii [m] (slack included).
        eps_angle: ``(N + 1,)`` orientation tolerances [rad] (slack included).
        lever: the longest lever arm R [m] of any joint to the tool point.
    """

    positions: FloatArray
    angles: FloatArray | None
    frames: FloatArray | None
    eps_position: FloatArray
    eps_angle: FloatArray
    lever: float

    def pairs(self, lag: int) -> FloatArray:
        """``(N + 1 − lag,)`` the bounds ``max(A, B / R)`` [rad] of poses i to i + lag."""
        a, b = slice(0, self.positions.shape[0] - lag), slice(lag, None)
        moved = np.linalg.norm(self.positions[b] - self.positions[a], axis=1)
        if self.angles is not None:
            turned = np.abs(wrap_to_pi(self.angles[b] - self.angles[a]))
        else:
            from redres.spatial.rotations import axis_angle_between, rotation_angle

            assert self.frames is not None
            if self.frames.ndim == 2:
                turned = axis_angle_between(self.frames[b], self.frames[a])
            else:
                turned = rotation_angle(self.frames[a], self.frames[b])
        # Prismatic joints do not turn the tool: the revolute ones' sum, at most the whole sum.
        position = moved - self.eps_position[a] - self.eps_position[b]
        return _combine(position, self.lever, turned - self.eps_angle[a] - self.eps_angle[b])


def _combine(position: FloatArray, lever: float, angle: FloatArray) -> FloatArray:
    """Per-step bound ``max(A_i, B_i / R)`` from the clipped displacements [rad]."""
    moved = np.maximum(position, 0.0) / lever if lever > 0.0 else np.zeros_like(position)
    return np.maximum(np.maximum(angle, 0.0), moved)


def planar_track(problem: PlanarProblem) -> Track:
    """The poses of a planar arm (module docstring)."""
    robot = problem.robot
    assert isinstance(robot, PlanarRobot)
    start_pose = robot.end_effector_pose(np.asarray(problem.initial_joints, dtype=float))
    poses = np.vstack([start_pose, problem.targets])
    tol = np.asarray(problem.tolerance, dtype=float) + SLACK
    eps_p = np.concatenate([[0.0], np.full(problem.n_poses, np.sqrt(2.0) * max(tol[0], tol[1]))])
    eps_o = np.concatenate([[0.0], np.full(problem.n_poses, tol[2])])
    lever = float(np.sum(robot.link_lengths))  # joint 1 to the tool: at most every link
    return Track(poses[:, :2], poses[:, 2], None, eps_p, eps_o, lever)


def spatial_track(problem: Problem) -> Track:
    """The poses of a URDF arm (module docstring)."""
    from redres.spatial.problem import SpatialProblem

    problem = cast(SpatialProblem, problem)
    chain = problem.spatial_chain
    rot0, pos0 = chain.tip_transform(np.asarray(problem.initial_joints, dtype=float))
    rotations = np.concatenate([rot0[None], problem.target_rotation(problem.targets)])
    positions = np.vstack([pos0, problem.targets[:, :3]])
    eps_p = np.concatenate([[0.0], np.full(problem.n_poses, problem.position_tolerance + SLACK)])
    # a welder's angles: the largest angle their box allows (the bound must relax, not tighten)
    eps_o = np.concatenate([[0.0], np.full(problem.n_poses, problem.orientation_radius)])
    eps_o[1:] += SLACK
    frames = rotations[:, :, 2] if problem.free_axis else rotations
    return Track(positions, None, frames, eps_p, eps_o, _longest_lever(chain))


def planar_steps(problem: PlanarProblem) -> FloatArray:
    """The per-step bounds ``(N,)`` [rad] of a planar arm (module docstring)."""
    return planar_track(problem).pairs(1)


def spatial_steps(problem: Problem) -> FloatArray:
    """The per-step bounds ``(N,)`` [rad] of a URDF arm (module docstring)."""
    return spatial_track(problem).pairs(1)


def _longest_lever(chain: object) -> float:
    r"""An upper bound of every joint's lever arm to the tool point [m] (1 for a prismatic
    joint, whose speed is its own): joint 1's origin is fixed, and from it the tool point is
    the sum of the rigid offsets plus each prismatic joint's travel (``reach_ball``), so no
    joint axis is farther from the tool than that radius."""
    _, radius = chain.reach_ball()  # type: ignore[attr-defined]
    prismatic = any(t != "revolute" for t in chain.joint_types)  # type: ignore[attr-defined]
    return max(float(radius), 1.0 if prismatic else 0.0)


def chain_bound(track: Track, window: int = WINDOW) -> float:
    r"""The best chain of windows (module docstring) [rad]: the longest path
    :math:`L_k = \max_{1 \le m \le W} L_{k-m} + w(k - m, k)`, :math:`L_0 = 0`, over poses 0..N."""
    count = track.positions.shape[0]
    lags = np.arange(1, min(window, count - 1) + 1)
    weights = np.full((lags.size, count), -np.inf)  # weights[m - 1, i]: w(i, i + m)
    for m in lags:
        weights[m - 1, : count - m] = track.pairs(int(m))
    longest = np.zeros(count)
    for k in range(1, count):
        back = lags[: min(lags.size, k)]
        longest[k] = np.max(longest[k - back] + weights[back - 1, k - back])
    return float(longest[-1])


def displacement_bound(problem: Problem) -> float:
    r"""The best chain of windows of :math:`\max(A, B / R)` [rad]: a bound of every trajectory
    that meets the problem's poses within their tolerances (module docstring)."""
    if problem.kind == "planar":
        return chain_bound(planar_track(cast(PlanarProblem, problem)))
    return chain_bound(spatial_track(problem))
