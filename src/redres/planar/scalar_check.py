r"""One planar configuration's pose errors and clearances through the compiled geometry kernel.

:meth:`redres.core.problem.Problem.check` is asked about one configuration at a time by every
sequential method (each pose's record) and by the scalar solvers; for 4 joints its NumPy path
is some forty calls on arrays of a few elements, ~20 µs of call overhead for ~100 flops. Here
the joints and clearances come from :mod:`redres.planar.geometry_kernel` (the formulas of
:class:`~redres.planar.robot.PlanarRobot` and :mod:`redres.planar.obstacles`, with the same
operations in the same order: sums run left to right as NumPy sums an axis shorter than 8),
compiled by numba, and the pose errors from Python floats (Python's float ``%`` is NumPy's
``remainder``). The numbers are the NumPy path's to the last bit where NumPy's ``cos`` and
``sin`` are libm's (tested; see the kernel's docstring). Without numba the NumPy path runs.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.core.angles import TWO_PI
from redres.core.compiled import COMPILED
from redres.core.robot import FloatArray
from redres.planar.geometry_kernel import clearances, joint_positions
from redres.planar.robot import PlanarRobot

if TYPE_CHECKING:
    from redres.planar.problem import PlanarProblem

MAX_JOINTS = 7
"""NumPy sums an axis shorter than 8 left to right (pairwise beyond), as scalar loops do:
longer arms keep the NumPy path (here and in the self-motion kernels)."""


def applies(problem: PlanarProblem, q: FloatArray) -> bool:
    """Whether :func:`check_one` gives the NumPy path's numbers for ``q``."""
    robot = problem.robot
    return (
        COMPILED
        and type(robot) is PlanarRobot  # a subclass may change the kinematics these formulas copy
        and problem.packed_circles() is not None  # the formulas below are a circle's
        and isinstance(q, np.ndarray)
        and q.ndim == 1
        and q.dtype == np.float64
        and q.size == robot.n_joints <= MAX_JOINTS
        # NaN: NumPy's max and Python's max differ. A finite sum means finite joints (an
        # overflowing one only sends q to the NumPy path).
        and math.isfinite(q.sum())
    )


def check_one(
    problem: PlanarProblem, q: FloatArray, target: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Task errors ``(2,)``, clearances ``(c,)`` and constraints ``(3 + c,)`` of one
    configuration ``q`` ``(n,)`` [rad] (see :meth:`~redres.planar.problem.PlanarProblem.check`)."""
    geometry = _geometry(problem)
    n = q.size
    xs, ys = np.empty(n + 1), np.empty(n + 1)
    angle = joint_positions(q, *geometry[:3], n, xs, ys)
    clearance = np.empty(geometry[-1])
    clearances(xs, ys, *geometry[3:-1], clearance)
    # Pose errors |x - x_d|, |y - y_d|, |wrap(φ - φ_d)| (Problem.pose_errors).
    x_d, y_d, phi_d = np.asarray(target, dtype=float).tolist()
    dphi = float(angle) - phi_d
    pose = [
        abs(float(xs[n]) - x_d),
        abs(float(ys[n]) - y_d),
        abs(dphi - TWO_PI * round(dphi / TWO_PI)),  # wrap_to_pi's operations, as scalars
    ]
    constraints = np.empty(3 + clearance.size)
    constraints[:3] = np.subtract(pose, problem.tolerance)
    constraints[3:] = problem.min_distance - clearance
    return np.array([max(pose[0], pose[1]), pose[2]]), clearance, constraints


def _geometry(problem: PlanarProblem) -> tuple[Any, ...]:
    """The kernel's arguments for ``problem``: lengths, base x, y, control-point links and
    fractions, clearance links, disc centres ``(2 o,)`` and radii, and the number of pairs;
    remembered on the (frozen) problem, which is asked for every pose's record."""
    memo: dict[str, tuple[Any, ...]] = problem.__dict__.setdefault("_scalar_check_memo", {})
    if "geometry" not in memo:
        robot = problem.robot
        assert isinstance(robot, PlanarRobot)  # applies() checked it
        circles = problem.packed_circles()
        assert circles is not None  # applies() checked it
        points = np.asarray(problem.control_points, dtype=float).reshape(-1, 2)
        links = np.array(problem.clearance_links, dtype=np.int64)
        memo["geometry"] = (
            np.array(robot.link_lengths, dtype=float),
            float(robot.base[0]),
            float(robot.base[1]),
            points[:, 0].astype(np.int64),
            np.ascontiguousarray(points[:, 1]),
            links,
            np.ascontiguousarray(circles[0], dtype=float).ravel(),
            np.ascontiguousarray(circles[1], dtype=float),
            (points.shape[0] + links.size) * circles[1].size,
        )
    return memo["geometry"]
