# The kernel functions are untyped on purpose: numba infers their types when it compiles them.
# mypy: disable-error-code="no-untyped-def"
r"""A planar arm's forward kinematics and disc clearances in scalar loops, written once.

The compiled pattern search (:mod:`redres.solvers.pattern_search.kernel`) and the
self-motion scoring (:mod:`redres.solvers.self_motion.kernel`) evaluate these compiled by numba
where the ``fast`` extra is installed (:mod:`redres.core.compiled`); the one-configuration
check (:mod:`redres.planar.scalar_check`) runs them interpreted on Python floats:

* joints :math:`p_0 = b`, :math:`p_k = b + \sum_{m \le k} l_m (\cos\alpha_m, \sin\alpha_m)`,
  :math:`\alpha_m = \sum_{j \le m} q_j` [m, rad];
* a control point at fraction s of link L, :math:`x = p_{L-1} + s(p_L - p_{L-1})`, keeps
  :math:`\|x - c\| - \rho` from a disc (centre c, radius ρ) [m];
* a clearance link keeps :math:`\|p_{L-1} + t^*(p_L - p_{L-1}) - c\| - \rho`,
  :math:`t^*` the projection of c on the segment clipped to [0, 1].

The sums run left to right and the operations in the order of the NumPy expressions of
:class:`~redres.planar.robot.PlanarRobot` and :mod:`redres.planar.obstacles` (a link vector's
running sum, then the base added), so the numbers are the NumPy path's wherever NumPy's
``cos`` and ``sin`` are libm's (they are unless NumPy dispatches them to AVX-512 code; then
they may differ in the last bit).
"""

from __future__ import annotations

import math

from redres.core.compiled import jit


@jit(inline=True)
def joint_positions(q, lengths, base_x, base_y, count, xs, ys):
    """Joints ``p_0 .. p_count`` into ``xs``, ``ys`` ``(count + 1,)`` [m] of configuration
    ``q`` [rad]; returns the angle of link ``count``, :math:`\\alpha = \\sum_{j < count} q_j`."""
    angle = 0.0
    sx = 0.0
    sy = 0.0
    xs[0] = base_x
    ys[0] = base_y
    for k in range(count):
        angle = q[k] if k == 0 else angle + q[k]
        ex = lengths[k] * math.cos(angle)
        ey = lengths[k] * math.sin(angle)
        sx = ex if k == 0 else sx + ex
        sy = ey if k == 0 else sy + ey
        xs[k + 1] = sx + base_x
        ys[k + 1] = sy + base_y
    return angle


@jit(inline=True)
def point_clearance(xs, ys, link, fraction, cx, cy, radius):
    """Clearance [m] of the point at ``fraction`` of link ``link`` (from 1) from a disc."""
    x0 = xs[link - 1]
    y0 = ys[link - 1]
    dx = x0 + fraction * (xs[link] - x0) - cx
    dy = y0 + fraction * (ys[link] - y0) - cy
    return math.sqrt(dx * dx + dy * dy) - radius


@jit(inline=True)
def link_clearance(xs, ys, link, cx, cy, radius):
    """Clearance [m] of link ``link``'s segment from a disc (its closest point's)."""
    ax = xs[link - 1]
    ay = ys[link - 1]
    abx = xs[link] - ax
    aby = ys[link] - ay
    length2 = abx * abx + aby * aby
    t = ((cx - ax) * abx + (cy - ay) * aby) / (length2 if length2 > 0.0 else 1.0)
    t = min(max(t, 0.0), 1.0)
    dx = ax + t * abx - cx
    dy = ay + t * aby - cy
    return math.sqrt(dx * dx + dy * dy) - radius


@jit(inline=True)
def clearances(xs, ys, point_links, fractions, links, centers, radii, out):
    """Every control point's, then every clearance link's clearance from every disc
    (point-major), into ``out`` [m]; ``centers`` ``(2 o,)`` holds x, y per disc."""
    row = 0
    for p in range(point_links.size):
        for o in range(radii.size):
            out[row] = point_clearance(
                xs, ys, point_links[p], fractions[p], centers[2 * o], centers[2 * o + 1], radii[o]
            )
            row += 1
    for s in range(links.size):
        for o in range(radii.size):
            out[row] = link_clearance(
                xs, ys, links[s], centers[2 * o], centers[2 * o + 1], radii[o]
            )
            row += 1
    return row
