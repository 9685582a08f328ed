# The kernel functions are untyped on purpose: numba infers their types when it compiles them.
# mypy: disable-error-code="no-untyped-def"
r"""One evaluation of a spatial step problem in scalar loops, for the compiled pattern search.

The pattern search of :mod:`~redres.solvers.pattern_search.kernel` calls
:func:`evaluate_serial` instead of the planar arm's kinematics when the packed problem says
``KIND_SERIAL``: the rest of the kernel (poll, mesh, augmented Lagrangian, restoration,
best-feasible record) is shared. A pose of a 7-joint arm then costs about a microsecond instead
of the tens of the batched NumPy path, which matters because a spatial pose can take the whole
budget of 2000 n evaluations.

The numbers are those of :meth:`redres.spatial.problem.SpatialProblem.check`, to rounding:
forward kinematics of :class:`~redres.spatial.chain.SerialChain` (Rodrigues split as
:math:`A_0 + \sin q\,A_1 + (1 - \cos q)\,A_2`), constraints
``[‖p - p_d‖ - ε_p, θ - ε_θ, d0 - d_co ...]`` (capsule-major), θ the angle of
:math:`R^\top R_d` (``atan2`` of the skew part's norm over the trace part) or, with a free tool
axis, the angle between the tool z-axes; capsule clearances from spheres (point-segment
distance) and capsules (Ericson's segment-segment closest points, as
:func:`redres.spatial.distances.segment_segment_distance`). Other obstacle shapes are not
packed: such problems take the NumPy path. With a welder's angles
(:mod:`redres.spatial.weld_angles`) the orientation row is replaced by ``|α| - α_max``,
``|β| - β_max`` (and ``|γ| - γ_max`` without a free axis), in the pose's seam frame.

``data_f``: A0 (n + 1)·9, A1 n·9, A2 n·9, offsets (n + 1)·3, axes n·3, target position 3,
target rotation 9, ε_p, ε_θ, d0, q_prev n, capsule starts k·3, ends k·3, radii k, obstacles
o·8 (kind, three points' worth: centre or start, end, radius), then with a welder's angles
t' 3, b 3 and the limits 3 [rad].
``data_i``: n, k, 0, o, norm code, ``KIND_SERIAL``, free axis, w (the welder's angle rows: 0
none, 2 travel and work, 3 and the twist), revolute flags n, capsule links k.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from redres.core.compiled import jit
from redres.core.robot import FloatArray

KIND_SERIAL = 2
"""``data_i[5]`` of a packed spatial problem (the planar kernel's reduced flag is 0 or 1)."""
SPHERE, CAPSULE = 0, 1
HEADER = 8
_TINY = 1e-300
_EPS = 1e-14


@jit
def step_cost(x, data_f, prev, n, norm):
    """The step cost :math:`\\|x - q_{prev}\\|_p` of a packed problem (``q_prev`` at
    ``data_f[prev:prev + n]``; ``norm``: 1, 2, or 0 for the max norm), shared by the planar and
    the serial-chain evaluation."""
    f = 0.0
    for j in range(n):
        step = abs(x[j] - data_f[prev + j])
        if norm == 1:
            f += step
        elif norm == 2:
            f += step * step
        else:
            f = max(f, step)
    if norm == 2:
        f = math.sqrt(f)
    return f


@jit
def serial_constraint_total(data_i):
    """Task rows (2, or 1 + w with a welder's angles) plus one per (capsule, obstacle)."""
    task = 2 if data_i[7] == 0 else 1 + data_i[7]
    return task + data_i[1] * data_i[3]


@jit
def serial_scratch(data_i):
    """Scratch floats after the constraints: frames (n + 2)·12."""
    return 12 * (data_i[0] + 2)


@jit
def _clip01(t):
    return min(1.0, max(0.0, t))


@jit
def _segment_gap(p1, q1, p2, q2):
    """:func:`redres.spatial.distances.segment_segment_distance` of one pair (tuples of 3)."""
    d1 = (q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2])
    d2 = (q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2])
    r = (p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2])
    a = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]
    e = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2]
    f = d2[0] * r[0] + d2[1] * r[1] + d2[2] * r[2]
    c = d1[0] * r[0] + d1[1] * r[1] + d1[2] * r[2]
    b = d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]
    denom = a * e - b * b
    a_ok = a > _TINY
    e_ok = e > _TINY
    safe_a = a if a_ok else 1.0
    safe_e = e if e_ok else 1.0
    s = (b * f - c * e) / denom if denom > _EPS * a * e else 0.0
    s = _clip01(s)
    t = (b * s + f) / safe_e
    t_clipped = _clip01(t)
    if t != t_clipped:
        s = _clip01((b * t_clipped - c) / safe_a)
    t = t_clipped
    if not a_ok:
        s = 0.0
        t = _clip01(f / safe_e)
    if not e_ok:
        s = _clip01(-c / safe_a)
        t = 0.0
    if not (a_ok or e_ok):
        s = 0.0
        t = 0.0
    gx = p1[0] + s * d1[0] - p2[0] - t * d2[0]
    gy = p1[1] + s * d1[1] - p2[1] - t * d2[1]
    gz = p1[2] + s * d1[2] - p2[2] - t * d2[2]
    return math.sqrt(gx * gx + gy * gy + gz * gz)


@jit
def _weld_rows(data_f, w, d, rows, r0, r1, r2, r3, r4, r5, r6, r7, r8, c):
    """Rows 1..rows of the welder's angles (:mod:`redres.spatial.weld_angles`): tool rotation
    r (row-major), target rotation at ``data_f[d:]``, t', b and limits at ``data_f[w:]``."""
    zx, zy, zz = data_f[d + 2], data_f[d + 5], data_f[d + 8]
    along = r2 * zx + r5 * zy + r8 * zz
    lean = r2 * data_f[w] + r5 * data_f[w + 1] + r8 * data_f[w + 2]
    across = r2 * data_f[w + 3] + r5 * data_f[w + 4] + r8 * data_f[w + 5]
    c[1] = abs(math.atan2(lean, along)) - data_f[w + 6]
    c[2] = abs(math.atan2(across, along)) - data_f[w + 7]
    if rows < 3:  # the rotation about the torch axis is free
        return
    # twist: M = R_d^T R, atan2(M10 - M01, M00 + M11); x, y of R and x_d, y_d of R_d
    num = (data_f[d + 1] * r0 + data_f[d + 4] * r3 + data_f[d + 7] * r6) - (
        data_f[d] * r1 + data_f[d + 3] * r4 + data_f[d + 6] * r7
    )
    den = (data_f[d] * r0 + data_f[d + 3] * r3 + data_f[d + 6] * r6) + (
        data_f[d + 1] * r1 + data_f[d + 4] * r4 + data_f[d + 7] * r7
    )
    c[3] = abs(math.atan2(num, den)) - data_f[w + 8]


@jit
def evaluate_serial(x, data_f, data_i, c):
    """Objective of configuration ``x``; its constraints go into ``c`` (module docstring)."""
    n = data_i[0]
    k = data_i[1]
    obstacles = data_i[3]
    norm = data_i[4]
    m = serial_constraint_total(data_i)
    a0 = 0
    a1 = a0 + 9 * (n + 1)
    a2 = a1 + 9 * n
    off = a2 + 9 * n
    axes = off + 3 * (n + 1)
    tgt = axes + 3 * n
    tol = tgt + 12
    prev = tol + 3
    starts = prev + n
    ends = starts + 3 * k
    radii = ends + 3 * k
    obs = radii + k
    frames = m  # frame f: rotation (9, row-major) at c[frames + 12 f], origin after it
    # The running rotation in nine scalars: no array is allocated per evaluation.
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px = 0.0
    py = 0.0
    pz = 0.0
    for i in range(12):
        c[frames + i] = 1.0 if i in (0, 4, 8) else 0.0
    for j in range(n + 1):
        ox = data_f[off + 3 * j]
        oy = data_f[off + 3 * j + 1]
        oz = data_f[off + 3 * j + 2]
        px += r0 * ox + r1 * oy + r2 * oz
        py += r3 * ox + r4 * oy + r5 * oz
        pz += r6 * ox + r7 * oy + r8 * oz
        b0 = a0 + 9 * j
        revolute = j < n and data_i[HEADER + j] != 0
        s = math.sin(x[j]) if revolute else 0.0
        cc = 1.0 - math.cos(x[j]) if revolute else 0.0
        b1 = a1 + 9 * j
        b2 = a2 + 9 * j
        if revolute:
            m0 = data_f[b0] + s * data_f[b1] + cc * data_f[b2]
            m1 = data_f[b0 + 1] + s * data_f[b1 + 1] + cc * data_f[b2 + 1]
            m2 = data_f[b0 + 2] + s * data_f[b1 + 2] + cc * data_f[b2 + 2]
            m3 = data_f[b0 + 3] + s * data_f[b1 + 3] + cc * data_f[b2 + 3]
            m4 = data_f[b0 + 4] + s * data_f[b1 + 4] + cc * data_f[b2 + 4]
            m5 = data_f[b0 + 5] + s * data_f[b1 + 5] + cc * data_f[b2 + 5]
            m6 = data_f[b0 + 6] + s * data_f[b1 + 6] + cc * data_f[b2 + 6]
            m7 = data_f[b0 + 7] + s * data_f[b1 + 7] + cc * data_f[b2 + 7]
            m8 = data_f[b0 + 8] + s * data_f[b1 + 8] + cc * data_f[b2 + 8]
        else:
            m0, m1, m2 = data_f[b0], data_f[b0 + 1], data_f[b0 + 2]
            m3, m4, m5 = data_f[b0 + 3], data_f[b0 + 4], data_f[b0 + 5]
            m6, m7, m8 = data_f[b0 + 6], data_f[b0 + 7], data_f[b0 + 8]
        n0 = r0 * m0 + r1 * m3 + r2 * m6
        n1 = r0 * m1 + r1 * m4 + r2 * m7
        n2 = r0 * m2 + r1 * m5 + r2 * m8
        n3 = r3 * m0 + r4 * m3 + r5 * m6
        n4 = r3 * m1 + r4 * m4 + r5 * m7
        n5 = r3 * m2 + r4 * m5 + r5 * m8
        n6 = r6 * m0 + r7 * m3 + r8 * m6
        n7 = r6 * m1 + r7 * m4 + r8 * m7
        n8 = r6 * m2 + r7 * m5 + r8 * m8
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = n0, n1, n2, n3, n4, n5, n6, n7, n8
        if j < n and not revolute:  # prismatic: travel along the rotated axis
            ax = data_f[axes + 3 * j]
            ay = data_f[axes + 3 * j + 1]
            az = data_f[axes + 3 * j + 2]
            px += (r0 * ax + r1 * ay + r2 * az) * x[j]
            py += (r3 * ax + r4 * ay + r5 * az) * x[j]
            pz += (r6 * ax + r7 * ay + r8 * az) * x[j]
        base = frames + 12 * (j + 1)
        c[base] = r0
        c[base + 1] = r1
        c[base + 2] = r2
        c[base + 3] = r3
        c[base + 4] = r4
        c[base + 5] = r5
        c[base + 6] = r6
        c[base + 7] = r7
        c[base + 8] = r8
        c[base + 9] = px
        c[base + 10] = py
        c[base + 11] = pz
    # Task rows: position distance, orientation angle.
    dx = px - data_f[tgt]
    dy = py - data_f[tgt + 1]
    dz = pz - data_f[tgt + 2]
    c[0] = math.sqrt(dx * dx + dy * dy + dz * dz) - data_f[tol]
    d = tgt + 3  # target rotation, row-major
    if data_i[6]:  # free axis: angle between the tool z-axes (third columns)
        ux, uy, uz = r2, r5, r8
        vx, vy, vz = data_f[d + 2], data_f[d + 5], data_f[d + 8]
        wx = uy * vz - uz * vy
        wy = uz * vx - ux * vz
        wz = ux * vy - uy * vx
        angle = math.atan2(math.sqrt(wx * wx + wy * wy + wz * wz), ux * vx + uy * vy + uz * vz)
    else:  # rel = R^T R_d: its trace and skew part
        t0, t1, t2 = data_f[d], data_f[d + 1], data_f[d + 2]
        t3, t4, t5 = data_f[d + 3], data_f[d + 4], data_f[d + 5]
        t6, t7, t8 = data_f[d + 6], data_f[d + 7], data_f[d + 8]
        e0 = r0 * t0 + r3 * t3 + r6 * t6
        e1 = r0 * t1 + r3 * t4 + r6 * t7
        e2 = r0 * t2 + r3 * t5 + r6 * t8
        e3 = r1 * t0 + r4 * t3 + r7 * t6
        e4 = r1 * t1 + r4 * t4 + r7 * t7
        e5 = r1 * t2 + r4 * t5 + r7 * t8
        e6 = r2 * t0 + r5 * t3 + r8 * t6
        e7 = r2 * t1 + r5 * t4 + r8 * t7
        e8 = r2 * t2 + r5 * t5 + r8 * t8
        sx = e7 - e5
        sy = e2 - e6
        sz = e3 - e1
        sin = 0.5 * math.sqrt(sx * sx + sy * sy + sz * sz)
        cos = 0.5 * (e0 + e4 + e8 - 1.0)
        angle = math.atan2(sin, cos)
    row = 2
    if data_i[7] == 0:
        c[1] = angle - data_f[tol + 1]
    else:  # a welder's angles in the seam frame (t', b), z the tool axis
        rows = data_i[7]
        _weld_rows(data_f, obs + 8 * obstacles, d, rows, r0, r1, r2, r3, r4, r5, r6, r7, r8, c)
        row = 1 + rows
    d0 = data_f[tol + 2]
    for q in range(k):
        base = frames + 12 * data_i[HEADER + n + q]
        sx0, sy0, sz0 = (
            data_f[starts + 3 * q],
            data_f[starts + 3 * q + 1],
            data_f[starts + 3 * q + 2],
        )
        ex0, ey0, ez0 = data_f[ends + 3 * q], data_f[ends + 3 * q + 1], data_f[ends + 3 * q + 2]
        pa = (
            c[base + 9] + c[base] * sx0 + c[base + 1] * sy0 + c[base + 2] * sz0,
            c[base + 10] + c[base + 3] * sx0 + c[base + 4] * sy0 + c[base + 5] * sz0,
            c[base + 11] + c[base + 6] * sx0 + c[base + 7] * sy0 + c[base + 8] * sz0,
        )
        pb = (
            c[base + 9] + c[base] * ex0 + c[base + 1] * ey0 + c[base + 2] * ez0,
            c[base + 10] + c[base + 3] * ex0 + c[base + 4] * ey0 + c[base + 5] * ez0,
            c[base + 11] + c[base + 6] * ex0 + c[base + 7] * ey0 + c[base + 8] * ez0,
        )
        radius = data_f[radii + q]
        for o in range(obstacles):
            ob = obs + 8 * o
            first = (data_f[ob + 1], data_f[ob + 2], data_f[ob + 3])
            if data_f[ob] == SPHERE:
                gap = _segment_gap(first, first, pa, pb)
            else:
                second = (data_f[ob + 4], data_f[ob + 5], data_f[ob + 6])
                gap = _segment_gap(pa, pb, first, second)
            c[row] = d0 - (gap - radius - data_f[ob + 7])
            row += 1
    return step_cost(x, data_f, prev, n, norm)


def pack_serial(step: Any) -> tuple[FloatArray, np.ndarray] | None:
    """The kernel's arrays for a spatial step problem, or None where the kernel does not state
    the same problem: other obstacles than spheres and capsules, or constraints that differ
    from :meth:`SpatialProblem.constraints` at the previous pose's joints (a guard against the
    problem gaining terms the kernel does not know). Those take the NumPy path."""
    try:
        packed = _pack(step)
    except AttributeError:  # the problem no longer has the capsule fields packed here
        return None
    if packed is None:
        return None
    data_f, data_i = packed
    q = np.asarray(step.q_prev, dtype=float)
    expected = np.asarray(step.problem.constraints(q[None], step.target)[0])
    c = np.empty(int(serial_constraint_total(data_i)) + int(serial_scratch(data_i)))
    evaluate_serial(q, data_f, data_i, c)
    m = int(serial_constraint_total(data_i))
    if expected.shape != (m,) or not np.allclose(c[:m], expected, rtol=0.0, atol=1e-9):
        return None
    return packed


def _weld_data(problem: Any, target: FloatArray) -> FloatArray:
    """t', b and the three limits of a welder's angles at ``target`` (the twist's π when free,
    never read); empty without them."""
    weld = problem.weld
    if weld is None:
        return np.zeros(0)
    travel, binormal = weld.frame(target)
    twist = math.pi if weld.twist is None else weld.twist
    return np.concatenate([travel, binormal, [weld.travel, weld.work, twist]])


def _pack(step: Any) -> tuple[FloatArray, np.ndarray] | None:
    from redres.core.problem import NORM_CODES
    from redres.spatial.obstacles import CapsuleObstacle, SphereObstacle

    problem = step.problem
    chain = problem.spatial_chain
    obstacles = []
    for obstacle in problem.obstacles:
        if isinstance(obstacle, SphereObstacle):
            obstacles.append([SPHERE, *obstacle.center, 0.0, 0.0, 0.0, obstacle.radius])
        elif isinstance(obstacle, CapsuleObstacle):
            obstacles.append([CAPSULE, *obstacle.start, *obstacle.end, obstacle.radius])
        else:
            return None
    links, starts, ends, radii = problem._capsules()
    if not obstacles:
        links, starts, ends, radii = links[:0], starts[:0], ends[:0], radii[:0]
    target = np.asarray(step.target, dtype=float)
    data_f = np.concatenate(
        [
            chain._a0.reshape(-1),
            chain._a1.reshape(-1),
            chain._a2.reshape(-1),
            chain._offsets.reshape(-1),
            chain.axes.reshape(-1),
            target[:3],
            problem.target_rotation(target).reshape(-1),
            [problem.position_tolerance, problem.orientation_tolerance, problem.min_distance],
            np.asarray(step.q_prev, dtype=float),
            np.asarray(starts, dtype=float).reshape(-1),
            np.asarray(ends, dtype=float).reshape(-1),
            np.asarray(radii, dtype=float),
            np.asarray(obstacles, dtype=float).reshape(-1),
            _weld_data(problem, target),
        ]
    ).astype(float)
    header = [chain.n_joints, links.size, 0, len(obstacles), NORM_CODES[problem.norm]]
    rows = 0 if problem.weld is None else problem.weld.limits.size
    header += [KIND_SERIAL, int(problem.free_axis), rows]
    data_i = np.array(
        header + [int(v) for v in chain._revolute] + [int(v) for v in links], dtype=np.int64
    )
    return data_f, data_i
