r"""Interval enclosures of a planar arm's self-motion: every joint over a cell of parameters.

A *cell* of pose i is one elbow branch, a box of the chart's parameter joints
:math:`q_1..q_r` (the default chart of :class:`~redres.planar.self_motion.SelfMotion`,
r = n − 3) and a box of end-effector poses (a point ± rounding for exact tracking, the whole
tolerance box otherwise). The closed form

.. math::

    P = b + \sum_{k \le r} l_k e^{i\alpha_k},\quad w = p - l_n e^{i\varphi},\quad d = w - P,\quad
    \cos\theta = \frac{\|d\|^2 - l_{n-2}^2 - l_{n-1}^2}{2 l_{n-2} l_{n-1}},

    q_{n-2} = \operatorname{atan2}(d) - g(\theta) - \textstyle\sum_{k \le r} q_k,\quad
    q_{n-1} = \theta,\quad q_n = \varphi - \operatorname{atan2}(d) + g(\theta) - \theta,

with :math:`g(\theta) = \operatorname{atan2}(l_{n-1}\sin\theta, l_{n-2} + l_{n-1}\cos\theta)` and
θ ≥ 0 on branch 0, θ ≤ 0 on branch 1, is evaluated in interval arithmetic
(:mod:`~redres.bounds.intervals`), which encloses each joint over the whole cell: sound at
every configuration, singular ones included (near the stretched arm, |cos θ| → 1, acos's slope
is unbounded, but the enclosure of acos over an interval is exact, so nothing is assumed about
derivatives; where atan2's box holds the origin the angle gets a whole turn). Every
configuration of the pose box is in some cell: both branches, and the parameters' whole range
(a turn, or the joint's limits). A cell whose cos θ interval misses [-1, 1], or whose joint
interval misses a joint's limits at every 2π shift, holds no configuration and is dropped.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from redres.bounds import intervals as iv
from redres.core.robot import FloatArray
from redres.planar.robot import PlanarRobot

TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Clearance:
    """Control points that must keep ``floor`` [m] from circles (the planar clearance the
    enclosures can prune with): ``points`` ``(k, 2)`` rows [link from 1, fraction], circle
    ``centres`` ``(o, 2)`` and ``radii`` ``(o,)`` [m]."""

    points: FloatArray
    centres: FloatArray
    radii: FloatArray
    floor: float


@dataclass(frozen=True)
class Enclosure:
    r"""Joint intervals of cells: centres ``(K, n)``, half-widths ``(K, n)`` [rad], and which
    cells may hold a configuration ``(K,)`` (``False``: proven empty); ``phase`` ``(K, 2)``:
    centre and half-width of an interval holding :math:`\sum_j q_j` (mod 2π) of every
    configuration of the cell [rad], or ``None``."""

    centre: FloatArray
    radius: FloatArray
    possible: np.ndarray
    phase: FloatArray | None = None


def enclose(
    robot: PlanarRobot,
    branch: np.ndarray,
    params: iv.Interval,
    pose: iv.Interval,
    wraps: np.ndarray,
    clearance: Clearance | None = None,
    mean_value: bool = False,
) -> Enclosure:
    """Enclose the joints of K cells (module docstring).

    Args:
        robot: a planar arm with n >= 4 joints.
        branch: ``(K,)`` 0 (θ ≥ 0) or 1 (θ ≤ 0).
        params: lo, hi ``(K, r)`` of the parameter joints 1..r [rad].
        pose: lo, hi ``(K, 3)`` or ``(3,)`` of ``(x [m], y [m], phi [rad])``.
        wraps: ``(n,)`` joints that wrap round (no finite limits).
        clearance: with it, a cell where some control point's box lies wholly closer than
            the floor to a circle (its farthest corner is) holds no allowed configuration.
        mean_value: also try the mean-value form (:func:`_mean_value`) on each joint.

    Returns:
        The joints' enclosures; a wrapping joint's half-width is at most π (a whole turn).
    """
    lengths, base = robot.link_lengths, robot.base
    n = robot.n_joints
    r = n - 3
    s_lo, s_hi = np.atleast_2d(params[0]), np.atleast_2d(params[1])
    k = s_lo.shape[0]
    p_lo = np.broadcast_to(np.asarray(pose[0], dtype=float), (k, 3))
    p_hi = np.broadcast_to(np.asarray(pose[1], dtype=float), (k, 3))
    angle: iv.Interval = (np.zeros(k), np.zeros(k))
    px: iv.Interval = (np.full(k, base[0]), np.full(k, base[0]))
    py: iv.Interval = (np.full(k, base[1]), np.full(k, base[1]))
    # absolute link angles and the joints' positions, for the control points
    alphas: list[iv.Interval] = []
    starts: list[tuple[iv.Interval, iv.Interval]] = []
    for j in range(r):
        starts.append((px, py))
        angle = iv.add(angle, (s_lo[:, j], s_hi[:, j]))
        alphas.append(angle)
        px = iv.add(px, iv.scale(iv.cos(angle), lengths[j]))
        py = iv.add(py, iv.scale(iv.sin(angle), lengths[j]))
    phi: iv.Interval = (p_lo[:, 2], p_hi[:, 2])
    wx = iv.sub((p_lo[:, 0], p_hi[:, 0]), iv.scale(iv.cos(phi), lengths[-1]))
    wy = iv.sub((p_lo[:, 1], p_hi[:, 1]), iv.scale(iv.sin(phi), lengths[-1]))
    dx, dy = iv.sub(wx, px), iv.sub(wy, py)
    rho1, rho2 = float(lengths[-3]), float(lengths[-2])
    dist2 = iv.add(iv.square(dx), iv.square(dy))
    c_lo = (dist2[0] - rho1 * rho1 - rho2 * rho2) / (2.0 * rho1 * rho2) - iv.ROUNDING
    c_hi = (dist2[1] - rho1 * rho1 - rho2 * rho2) / (2.0 * rho1 * rho2) + iv.ROUNDING
    possible = (c_lo <= 1.0) & (c_hi >= -1.0)
    theta = iv.acos((c_lo, c_hi))
    theta = (np.where(branch == 0, theta[0], -theta[1]), np.where(branch == 0, theta[1], -theta[0]))
    g = iv.atan2(
        iv.scale(iv.sin(theta), rho2),
        iv.add(iv.scale(iv.cos(theta), rho2), (np.full(k, rho1), np.full(k, rho1))),
    )
    direction = iv.atan2(dy, dx)
    big_a = iv.sub(direction, g)
    q_lo = np.empty((k, n))
    q_hi = np.empty((k, n))
    q_lo[:, :r], q_hi[:, :r] = s_lo, s_hi
    q_lo[:, r], q_hi[:, r] = iv.sub(big_a, angle)
    q_lo[:, r + 1], q_hi[:, r + 1] = theta
    q_lo[:, r + 2], q_hi[:, r + 2] = iv.sub(phi, iv.add(big_a, theta))
    possible &= _within_limits(robot, q_lo, q_hi, wraps)
    if clearance is not None:
        starts.append((px, py))
        alphas += [big_a, iv.add(big_a, theta), phi]
        wrist = (wx, wy)
        tip = ((p_lo[:, 0], p_hi[:, 0]), (p_lo[:, 1], p_hi[:, 1]))
        possible &= ~_too_close(robot, clearance, starts, alphas, wrist, tip)
    centre = 0.5 * (q_lo + q_hi)
    radius = 0.5 * (q_hi - q_lo)
    if mean_value:
        parts = (alphas[:r], dx, dy, dist2, (c_lo, c_hi), theta, phi)
        centre, radius = _mean_value(
            robot, branch, (s_lo, s_hi), (p_lo, p_hi), wraps, parts, centre, radius
        )
    radius = np.where(wraps, np.minimum(radius, np.pi), radius)
    # φ = Σ q exactly (the closed form's q_n makes it so): the cell's φ interval is the sum's
    phase = np.stack([0.5 * (p_lo[:, 2] + p_hi[:, 2]), 0.5 * (p_hi[:, 2] - p_lo[:, 2])], axis=1)
    return Enclosure(centre, radius, possible, phase + np.array([0.0, iv.ROUNDING]))


def _mean_value(
    robot: PlanarRobot,
    branch: np.ndarray,
    params: iv.Interval,
    pose: iv.Interval,
    wraps: np.ndarray,
    parts: tuple[Any, ...],
    centre: FloatArray,
    radius: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    r"""The mean-value form :math:`q(u) \in q(u_c) + \nabla q(U)\,(U - u_c)` of the joints that
    wrap, where it is narrower than the natural enclosure (``centre``, ``radius``).

    The gradient over the cell (coordinates u = (q_1..q_r, x, y, φ)) is enclosed by interval
    arithmetic on the closed form's derivatives (chain rule through d, |d|², cos θ, θ, atan2
    and g). It is finite only where the whole cell is regular: sin θ > 0 (every point reaches,
    away from the stretched and folded arm), |d| > 0 and |ρ1 + ρ2 e^{iθ}| > 0; there the
    joints are differentiable on the cell, the mean-value theorem holds, and the form is sound.
    Elsewhere the natural enclosure is kept.
    """
    lengths = robot.link_lengths
    n = robot.n_joints
    r = n - 3
    alphas, dx, dy, dist2, cos_theta, theta, phi = parts
    k = branch.shape[0]
    dims = r + 3

    def zero() -> iv.Interval:
        return np.zeros(k), np.zeros(k)

    # d = w - P: derivatives of its two components along each coordinate
    ddx = [zero() for _ in range(dims)]
    ddy = [zero() for _ in range(dims)]
    for m in range(r):
        for j in range(m, r):
            ddx[m] = iv.add(ddx[m], iv.scale(iv.sin(alphas[j]), lengths[j]))
            ddy[m] = iv.sub(ddy[m], iv.scale(iv.cos(alphas[j]), lengths[j]))
    ones = (np.ones(k), np.ones(k))
    ddx[r], ddy[r + 1] = ones, ones
    ddx[r + 2] = iv.scale(iv.sin(phi), lengths[-1])
    ddy[r + 2] = iv.neg(iv.scale(iv.cos(phi), lengths[-1]))
    rho1, rho2 = float(lengths[-3]), float(lengths[-2])
    c = (np.clip(cos_theta[0], -1.0, 1.0), np.clip(cos_theta[1], -1.0, 1.0))
    c2 = iv.square(c)
    sine = (np.sqrt(np.maximum(0.0, 1.0 - c2[1])), np.sqrt(np.maximum(0.0, 1.0 - c2[0])))
    inv_sine = iv.reciprocal_positive(sine)
    inv_dist2 = iv.reciprocal_positive(dist2)
    cos_t = iv.cos(theta)
    slope_num = iv.add(iv.scale(cos_t, rho1 * rho2), (np.full(k, rho2 * rho2),) * 2)
    slope_den = iv.add(iv.scale(cos_t, 2.0 * rho1 * rho2), (np.full(k, rho1**2 + rho2**2),) * 2)
    g_slope = iv.mul(slope_num, iv.reciprocal_positive(slope_den))
    sign = np.where(branch == 0, -1.0, 1.0)  # dθ/dc = ∓ 1 / sin|θ|
    grads = np.zeros((3, 2, k, dims))
    for m in range(dims):
        d_dist2 = iv.scale(iv.add(iv.mul(dx, ddx[m]), iv.mul(dy, ddy[m])), 2.0)
        d_c = iv.scale(d_dist2, 1.0 / (2.0 * rho1 * rho2))
        d_theta = iv.mul(d_c, inv_sine)
        d_theta = (
            np.where(sign > 0, d_theta[0], -d_theta[1]),
            np.where(sign > 0, d_theta[1], -d_theta[0]),
        )
        d_dir = iv.mul(iv.sub(iv.mul(dx, ddy[m]), iv.mul(dy, ddx[m])), inv_dist2)
        d_a = iv.sub(d_dir, iv.mul(g_slope, d_theta))
        d_qa = iv.sub(d_a, ones) if m < r else d_a
        d_qc = iv.neg(iv.add(d_a, d_theta))
        if m == r + 2:
            d_qc = iv.add(d_qc, ones)
        for row, value in enumerate((d_qa, d_theta, d_qc)):
            grads[row, 0, :, m], grads[row, 1, :, m] = value
    lo = np.concatenate([params[0], pose[0]], axis=1)
    hi = np.concatenate([params[1], pose[1]], axis=1)
    half = 0.5 * (hi - lo)
    mid = 0.5 * (lo + hi)
    point = enclose(robot, branch, (mid[:, :r], mid[:, :r]), (mid[:, r:], mid[:, r:]), wraps)
    with np.errstate(invalid="ignore"):
        spread = np.sum(np.maximum(np.abs(grads[:, 0]), np.abs(grads[:, 1])) * half, axis=-1).T
    spread = spread + point.radius[:, r:]
    better = np.isfinite(spread) & point.possible[:, None] & (spread < radius[:, r:]) & wraps[r:]
    centre = centre.copy()
    radius = radius.copy()
    centre[:, r:] = np.where(better, point.centre[:, r:], centre[:, r:])
    radius[:, r:] = np.where(better, spread, radius[:, r:])
    return centre, radius


def _too_close(
    robot: PlanarRobot,
    clearance: Clearance,
    starts: list[tuple[iv.Interval, iv.Interval]],
    alphas: list[iv.Interval],
    wrist: tuple[iv.Interval, iv.Interval],
    tip: tuple[iv.Interval, iv.Interval],
) -> np.ndarray:
    """Cells where some control point is closer than the floor to some circle wherever it is
    in its box: the point's box is built from the base up to link n − 2 and back from the
    wrist (link n − 1) and the tool (link n), each a sum of enclosed link vectors."""
    lengths = robot.link_lengths
    n = robot.n_joints
    close = np.zeros(alphas[0][0].shape[0], dtype=bool)
    for link, fraction in clearance.points:
        k = int(link) - 1
        alpha = alphas[k]
        if k <= n - 3:  # forward from the joint that starts the link
            ox, oy, reach = starts[k][0], starts[k][1], fraction * lengths[k]
        elif k == n - 2:  # back from the wrist
            ox, oy, reach = wrist[0], wrist[1], -(1.0 - fraction) * lengths[k]
        else:  # back from the tool point
            ox, oy, reach = tip[0], tip[1], -(1.0 - fraction) * lengths[k]
        cx, cy = iv.cos(alpha), iv.sin(alpha)
        if reach < 0.0:
            cx, cy = iv.neg(cx), iv.neg(cy)
        x = iv.add(ox, iv.scale(cx, abs(reach)))
        y = iv.add(oy, iv.scale(cy, abs(reach)))
        for centre, radius in zip(clearance.centres, clearance.radii, strict=True):
            far_x = np.maximum(np.abs(x[0] - centre[0]), np.abs(x[1] - centre[0]))
            far_y = np.maximum(np.abs(y[0] - centre[1]), np.abs(y[1] - centre[1]))
            farthest = np.sqrt(far_x * far_x + far_y * far_y) + iv.ROUNDING
            close |= farthest < radius + clearance.floor
    return close


def _within_limits(
    robot: PlanarRobot, q_lo: FloatArray, q_hi: FloatArray, wraps: np.ndarray
) -> np.ndarray:
    """Cells whose limited joints can lie inside their limits, shrinking their intervals
    (in place) to the hull of the parts inside: a joint's value is the closed form's up to a
    multiple of 2π, so each shift by -3..3 turns is tried."""
    limits = robot.joint_limits
    possible = np.ones(q_lo.shape[0], dtype=bool)
    if limits is None:
        return possible
    for j in np.flatnonzero(~wraps):
        lo, hi = limits[j]
        best_lo = np.full(q_lo.shape[0], np.inf)
        best_hi = np.full(q_lo.shape[0], -np.inf)
        for turns in range(-3, 4):
            a = np.maximum(q_lo[:, j] + TWO_PI * turns, lo)
            b = np.minimum(q_hi[:, j] + TWO_PI * turns, hi)
            inside = a <= b
            best_lo = np.where(inside, np.minimum(best_lo, a), best_lo)
            best_hi = np.where(inside, np.maximum(best_hi, b), best_hi)
        possible &= best_lo <= best_hi
        q_lo[:, j] = np.where(possible, best_lo, q_lo[:, j])
        q_hi[:, j] = np.where(possible, best_hi, q_hi[:, j])
    return possible


def wrapping(robot: PlanarRobot) -> np.ndarray:
    """Joints without finite limits wrap round (as the global method's step cost has it)."""
    limits = robot.joint_limits
    if limits is None:
        return np.ones(robot.n_joints, dtype=bool)
    return ~np.isfinite(limits[:, 1] - limits[:, 0])


def coordinate_ranges(robot: PlanarRobot, start: FloatArray, wraps: np.ndarray) -> FloatArray:
    """``(r, 2)`` the whole range of each redundant coordinate (joints 1..r): a turn centred on
    the initial joints for a joint that wraps, its limits otherwise [rad]."""
    r = robot.n_joints - 3
    ranges = np.empty((r, 2))
    for j in range(r):
        if wraps[j]:
            ranges[j] = start[j] - np.pi, start[j] + np.pi
        else:
            assert robot.joint_limits is not None  # a joint that does not wrap has limits
            ranges[j] = robot.joint_limits[j]
    return ranges


def pose_boxes(targets: FloatArray, half_widths: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``targets ± half_widths``: lo, hi ``(N, 3)``."""
    return targets - half_widths, targets + half_widths
