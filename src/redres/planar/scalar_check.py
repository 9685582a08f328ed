r"""One planar configuration's pose errors and clearances in Python floats.

:meth:`redres.core.problem.Problem.check` is asked about one configuration at a time by every
sequential method (each pose's record) and by the scalar solvers; for 4 joints its NumPy path
is some forty calls on arrays of a few elements, ~20 µs of call overhead for ~100 flops. Here
the joints and clearances come from the planar geometry kernel
(:mod:`redres.planar.geometry_kernel`: the formulas of :class:`~redres.planar.robot.PlanarRobot`
and :mod:`redres.planar.obstacles` with the same operations in the same order, sums left to
right as NumPy sums an axis shorter than 8), run interpreted on Python floats: one
configuration is too little work to pay for a compiled call, and a run that needs no compiled
kernel never imports numba for its records. Python's float ``%`` is NumPy's ``remainder``. The
numbers are the NumPy path's to the last bit where NumPy's ``cos`` and ``sin`` are libm's
(tested; see the kernel's docstring).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.core.angles import TWO_PI
from redres.core.compiled import interpreted
from redres.core.robot import FloatArray
from redres.planar import geometry_kernel
from redres.planar.robot import PlanarRobot

if TYPE_CHECKING:
    from redres.planar.problem import PlanarProblem

_joint_positions = interpreted(geometry_kernel.joint_positions)
_point_clearance = interpreted(geometry_kernel.point_clearance)
_link_clearance = interpreted(geometry_kernel.link_clearance)

MAX_JOINTS = 7
"""NumPy sums an axis shorter than 8 left to right (pairwise beyond), as scalar loops do:
longer arms keep the NumPy path (here and in the self-motion kernels)."""


def applies(problem: PlanarProblem, q: FloatArray) -> bool:
    """Whether :func:`check_one` gives the NumPy path's numbers for ``q``."""
    robot = problem.robot
    return (
        type(robot) is PlanarRobot  # a subclass may change the kinematics these formulas copy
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
    lengths, base_x, base_y, points, links, circles = _geometry(problem)
    n = len(lengths)
    xs, ys = [0.0] * (n + 1), [0.0] * (n + 1)
    angle = _joint_positions(q.tolist(), lengths, base_x, base_y, n, xs, ys)
    clearances = [
        _point_clearance(xs, ys, link, fraction, cx, cy, radius)
        for link, fraction in points
        for cx, cy, radius in circles
    ]
    clearances += [
        _link_clearance(xs, ys, link, cx, cy, radius)
        for link in links
        for cx, cy, radius in circles
    ]
    # Pose errors |x - x_d|, |y - y_d|, |wrap(φ - φ_d)| (Problem.pose_errors).
    x_d, y_d, phi_d = np.asarray(target, dtype=float).tolist()
    dphi = angle - phi_d
    pose = [
        abs(xs[n] - x_d),
        abs(ys[n] - y_d),
        abs(dphi - TWO_PI * round(dphi / TWO_PI)),  # wrap_to_pi's operations, as scalars
    ]
    tolerance = problem.tolerance.tolist()
    constraints = [e - tol for e, tol in zip(pose, tolerance, strict=True)]
    constraints += [problem.min_distance - c for c in clearances]
    return (
        np.array([max(pose[0], pose[1]), pose[2]]),
        np.array(clearances, dtype=float),
        np.array(constraints, dtype=float),
    )


def _geometry(problem: PlanarProblem) -> tuple[Any, ...]:
    """The kernel's arguments for ``problem`` as Python numbers: lengths, base x and y,
    control points ``(link, fraction)``, clearance links and discs ``(x, y, radius)``;
    remembered on the (frozen) problem, which is asked for every pose's record."""
    memo: dict[str, tuple[Any, ...]] = problem.__dict__.setdefault("_scalar_check_memo", {})
    if "geometry" not in memo:
        robot = problem.robot
        assert isinstance(robot, PlanarRobot)  # applies() checked it
        circles = problem.packed_circles()
        assert circles is not None  # applies() checked it
        centers, radii = circles
        memo["geometry"] = (
            robot.link_lengths.tolist(),
            float(robot.base[0]),
            float(robot.base[1]),
            [(int(link), float(s)) for link, s in np.reshape(problem.control_points, (-1, 2))],
            [int(link) for link in problem.clearance_links],
            [(float(x), float(y), float(r)) for (x, y), r in zip(centers, radii, strict=True)],
        )
    return memo["geometry"]
