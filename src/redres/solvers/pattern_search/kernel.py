# The kernel functions are untyped on purpose: numba infers their types when it compiles them.
# mypy: disable-error-code="no-untyped-def"
"""The pattern search of :mod:`~redres.solvers.pattern_search.alps`, as one compiled kernel for
planar arms.

The generic implementation evaluates poll points through NumPy calls on small batches, which
costs tens of microseconds a point in call overhead. Here the whole per-pose algorithm (poll,
mesh update, augmented-Lagrangian outer loop, feasibility restoration, best-feasible tracking)
runs in scalar loops over the planar arm's forward kinematics (eq. 9), compiled by numba when
the ``fast`` extra is installed. Without numba the same functions run interpreted: the results
are identical to the last bit (same operations in the same order, libm's ``cos``, ``sin``,
``sqrt`` and ``log1p`` in both), only slower. The random poll order is not supported here; it
takes the generic path.

Constraint layout (as :meth:`redres.core.problem.Problem.constraints`): 3 task constraints, then
one per (control point, obstacle), then one per (clearance link, obstacle).
"""

from __future__ import annotations

import math

import numpy as np

from redres.core.compiled import jit
from redres.core.robot import FloatArray
from redres.planar.geometry_kernel import joint_positions, link_clearance, point_clearance

# numba's disk cache keys this file's functions on this file alone, and the geometry kernel's
# and the serial ones below are compiled into them: a change of theirs (for example the serial
# task rows, 1 + w with a welder's angles) must come with a change here, or a stale cache keeps
# the old code.
from redres.solvers.pattern_search.serial_kernel import (
    KIND_SERIAL,
    evaluate_serial,
    serial_constraint_total,
    serial_scratch,
    step_cost,
)

# Integer settings passed to the kernel, by index.
I_POLL_NP1, I_SUCCESS_ORDER, I_COMPLETE, I_VECTORIZED, I_NORM, I_MAX_ITER, I_MAX_EVALS = range(7)
# Float settings passed to the kernel, by index.
(
    F_MESH0,
    F_EXPAND,
    F_CONTRACT,
    F_MAX_MESH,
    F_MESH_TOL,
    F_FUN_TOL,
    F_STEP_TOL,
    F_CON_TOL,
    F_TIGHTEN,
    F_PENALTY0,
    F_PENALTY_FACTOR,
) = range(11)
REASONS = ("mesh", "function", "step", "iterations", "evaluations", "converged", "stalled")

_OMEGA_REDUCTION = 0.1
_PROGRESS = 0.25
_TINY = 1e-300
_MAX_MULTIPLIER = 1e12
_MAX_PENALTY = 1e20
_KINK = 0.5
_TWO_PI = 2.0 * math.pi


HEADER = 8
"""Length of the integer header of ``data_i`` (see :func:`pack_problem`)."""


@jit
def constraint_total(data_i):
    """Number of constraints: task, clearance, and in reduced mode reach (and box) rows."""
    if data_i[5] == KIND_SERIAL:
        return serial_constraint_total(data_i)
    m = 3 + (data_i[1] + data_i[2]) * data_i[3]
    if data_i[5]:
        m += 1 + (3 if data_i[7] else 0)
    return m


@jit
def _complete(x, data_f, data_i, q):
    """Reduced mode: the configuration ``q`` from its first n - 3 joints ``x`` in closed form.

    Returns the reach violation :math:`|\\cos\\theta| - 1` of the two-link subchain (<= 0 when
    reachable; beyond it the elbow is clipped straight or folded). The completed joints are
    shifted by multiples of 2π to their equivalents nearest the previous pose's joints.
    """
    n = data_i[0]
    r = n - 3
    t = n + 2
    prev = t + 7
    angle = 0.0
    ex = data_f[n]
    ey = data_f[n + 1]
    for j in range(r):
        q[j] = x[j]
        angle += x[j]
        ex += data_f[j] * math.cos(angle)
        ey += data_f[j] * math.sin(angle)
    phi = data_f[t + 2]
    dx = data_f[t] - data_f[n - 1] * math.cos(phi) - ex
    dy = data_f[t + 1] - data_f[n - 1] * math.sin(phi) - ey
    a = data_f[r]
    b = data_f[r + 1]
    cos_theta = (dx * dx + dy * dy - a * a - b * b) / (2.0 * a * b)
    reach = abs(cos_theta) - 1.0
    cos_theta = min(1.0, max(-1.0, cos_theta))
    theta = data_i[6] * math.acos(cos_theta)
    beta = math.atan2(dy, dx) - math.atan2(b * math.sin(theta), a + b * math.cos(theta))
    q[r] = beta - angle
    q[r + 1] = theta
    q[r + 2] = phi - beta - theta
    for j in range(r, n):
        d = q[j] - data_f[prev + j]
        q[j] = data_f[prev + j] + d - _TWO_PI * math.floor((d + math.pi) / _TWO_PI)
    return reach


@jit
def evaluate(x, data_f, data_i, c):
    """Objective of one point; its constraints are written into ``c``.

    In full mode the point is the configuration; in reduced mode it holds the first n - 3
    joints and the rest follow from :func:`_complete`. A packed serial chain (spatial arm) is
    evaluated by :func:`~redres.solvers.pattern_search.serial_kernel.evaluate_serial`.
    """
    if data_i[5] == KIND_SERIAL:
        return evaluate_serial(x, data_f, data_i, c)
    n = data_i[0]
    k = data_i[1]
    links = data_i[2]
    obstacles = data_i[3]
    norm = data_i[4]
    # data_f: lengths (n), base (2), target (3), tol (3), d0, q_prev (n), fractions (k),
    #         centers (2 o), radii (o), step bounds (n)
    m = constraint_total(data_i)
    # Scratch space at the end of ``c`` (see ``constraint_buffer``): joint positions, then q.
    px = c[m : m + n + 1]
    py = c[m + n + 1 : m + 2 * n + 2]
    q = c[m + 2 * n + 2 : m + 3 * n + 2]
    reach = 0.0
    if data_i[5]:
        reach = _complete(x, data_f, data_i, q)
    else:
        for j in range(n):
            q[j] = x[j]
    angle = joint_positions(q, data_f, data_f[n], data_f[n + 1], n, px, py)
    t = n + 2
    dphi = angle - data_f[t + 2]
    dphi = dphi - _TWO_PI * math.floor((dphi + math.pi) / _TWO_PI)
    c[0] = abs(px[n] - data_f[t]) - data_f[t + 3]
    c[1] = abs(py[n] - data_f[t + 1]) - data_f[t + 4]
    c[2] = abs(dphi) - data_f[t + 5]
    d0 = data_f[t + 6]
    prev = t + 7
    frac0 = prev + n
    cen0 = frac0 + k
    rad0 = cen0 + 2 * obstacles
    row = 3
    for p in range(k):
        link = data_i[HEADER + p]
        fraction = data_f[frac0 + p]
        for o in range(obstacles):
            cx, cy, radius = data_f[cen0 + 2 * o], data_f[cen0 + 2 * o + 1], data_f[rad0 + o]
            c[row] = d0 - point_clearance(px, py, link, fraction, cx, cy, radius)
            row += 1
    for s in range(links):
        link = data_i[HEADER + k + s]
        for o in range(obstacles):
            cx, cy, radius = data_f[cen0 + 2 * o], data_f[cen0 + 2 * o + 1], data_f[rad0 + o]
            c[row] = d0 - link_clearance(px, py, link, cx, cy, radius)
            row += 1
    if data_i[5]:
        c[row] = reach
        row += 1
        if data_i[7]:  # the per-step box on the completed joints becomes constraints
            bounds0 = rad0 + obstacles
            for j in range(n - 3, n):
                c[row] = abs(q[j] - data_f[prev + j]) - data_f[bounds0 + j]
                row += 1
    return step_cost(q, data_f, prev, n, norm)


@jit
def scratch_size(data_i):
    """Scratch floats :func:`evaluate` needs after the constraints."""
    if data_i[5] == KIND_SERIAL:
        return serial_scratch(data_i)
    return 3 * data_i[0] + 2


@jit
def _barrier(c, s):
    """:func:`~redres.solvers.pattern_search.alps.barrier_terms` for one constraint."""
    kink = _KINK * s
    if c < kink:
        return -s * math.log1p(-c / s)
    d = c - kink
    return -s * math.log1p(-_KINK) + d / (1.0 - _KINK) + 0.5 * d * d / (s * (1.0 - _KINK) ** 2)


@jit
def _barrier_slope(c, s):
    kink = _KINK * s
    if c < kink:
        return s / (s - c)
    return 1.0 / (1.0 - _KINK) + (c - kink) / (s * (1.0 - _KINK) ** 2)


@jit
def _merit(q, data_f, data_i, lower, upper, lam, shifts, tighten, restoring, best, c):
    """Merit of one point; offers it to the best-feasible record ``best`` (f, cmax, x...)."""
    f = evaluate(q, data_f, data_i, c)
    m = constraint_total(data_i)
    c_max = -math.inf
    for j in range(m):
        c_max = max(c_max, c[j])
    if c_max <= 0.0 and f < best[0]:
        inside = True
        for j in range(q.size):
            if q[j] < lower[j] or q[j] > upper[j]:
                inside = False
        if inside:
            best[0] = f
            best[1] = c_max
            best[2] = 1.0
            for j in range(q.size):
                best[3 + j] = q[j]
    value = 0.0 if restoring else f
    for j in range(m):
        if restoring:
            v = max(c[j] + tighten, 0.0)
            value += v * v
        else:
            value += lam[j] * _barrier(c[j] + tighten, shifts[j])
    return value


@jit
def _gps(
    x,
    fx,
    lower,
    upper,
    settings_f,
    settings_i,
    mesh_tol,
    max_polls,
    max_evals,
    data_f,
    data_i,
    lam,
    shifts,
    tighten,
    restoring,
    best,
    c,
):
    """:func:`~redres.solvers.pattern_search.gps.pattern_search` on the merit, in place on x."""
    n = x.size
    count = n + 1 if settings_i[I_POLL_NP1] else 2 * n
    order = np.arange(count)
    point = np.empty(n)
    chosen_point = np.empty(n)
    mesh = settings_f[F_MESH0]
    polls = 0
    evaluations = 0
    reason = 0
    while True:
        if mesh < mesh_tol:
            reason = 0
            break
        if polls >= max_polls:
            reason = 3
            break
        if evaluations >= max_evals:
            reason = 4
            break
        polls += 1
        chosen = -1
        chosen_value = fx
        used = 0
        for slot in range(count):
            if evaluations + used >= max_evals:
                break
            direction = order[slot]
            inside = True
            for j in range(n):
                if settings_i[I_POLL_NP1] and direction == n:
                    point[j] = x[j] - mesh
                elif direction < n:
                    point[j] = x[j] + (mesh if j == direction else 0.0)
                else:
                    point[j] = x[j] - (mesh if j == direction - n else 0.0)
                if point[j] < lower[j] or point[j] > upper[j]:
                    inside = False
            if not inside:
                continue
            used += 1
            value = _merit(
                point, data_f, data_i, lower, upper, lam, shifts, tighten, restoring, best, c
            )
            better = value < chosen_value if settings_i[I_COMPLETE] else value < fx
            if better and (settings_i[I_COMPLETE] or chosen < 0):
                chosen = slot
                chosen_value = value
                chosen_point[:] = point
                if not settings_i[I_COMPLETE] and not settings_i[I_VECTORIZED]:
                    break
        evaluations += used
        if chosen < 0:
            mesh *= settings_f[F_CONTRACT]
            continue
        step = 0.0
        for j in range(n):
            step = max(step, abs(chosen_point[j] - x[j]))
        improvement = fx - chosen_value
        x[:] = chosen_point
        fx = chosen_value
        if settings_i[I_SUCCESS_ORDER]:
            label = order[chosen]
            for slot in range(chosen, 0, -1):
                order[slot] = order[slot - 1]
            order[0] = label
            # the others stay in their consecutive order
            tail = np.sort(order[1:])
            order[1:] = tail
        if improvement < settings_f[F_FUN_TOL] and mesh < settings_f[F_FUN_TOL]:
            reason = 1
            break
        if step < settings_f[F_STEP_TOL] and mesh < settings_f[F_STEP_TOL]:
            reason = 2
            break
        mesh = min(mesh * settings_f[F_EXPAND], settings_f[F_MAX_MESH])
    return fx, mesh, polls, evaluations, reason


@jit
def restore(x, lower, upper, settings_f, settings_i, data_f, data_i, best, totals):
    """:func:`~redres.solvers.pattern_search.alps._restore_feasibility`, in place on x."""
    m = constraint_total(data_i)
    c = np.empty(m + scratch_size(data_i))
    lam = np.zeros(m)
    tighten = settings_f[F_TIGHTEN]
    budget = settings_i[I_MAX_EVALS]
    f0 = _merit(x, data_f, data_i, lower, upper, lam, lam, tighten, True, best, c)
    mesh_tol = settings_f[F_MESH_TOL] * settings_f[F_MESH_TOL]
    out = _gps(
        x,
        f0,
        lower,
        upper,
        settings_f,
        settings_i,
        mesh_tol,
        budget,
        budget,
        data_f,
        data_i,
        lam,
        lam,
        tighten,
        True,
        best,
        c,
    )
    totals[0] += out[3] + 1
    totals[2] += out[2]


@jit
def alps_run(x, lower, upper, settings_f, settings_i, data_f, data_i, best, totals):
    """:func:`~redres.solvers.pattern_search.alps._alps_run`, in place on x; returns reason."""
    m = constraint_total(data_i)
    c = np.empty(m + scratch_size(data_i))
    tighten = settings_f[F_TIGHTEN]
    lam = np.ones(m)
    shifts = np.empty(m)
    zero = np.zeros(m)
    _merit(x, data_f, data_i, lower, upper, zero, lam, 0.0, False, best, c)
    evaluations = 1
    rho = settings_f[F_PENALTY0]
    omega = settings_f[F_MESH0]
    previous = math.inf
    budget = settings_i[I_MAX_EVALS]
    polls = 0
    iterations = 0
    reason = 3
    for it in range(1, settings_i[I_MAX_ITER] + 1):
        iterations = it
        for j in range(m):
            shifts[j] = max(lam[j] / rho, _TINY)
        omega = max(omega * _OMEGA_REDUCTION, settings_f[F_MESH_TOL])
        theta0 = _merit(x, data_f, data_i, lower, upper, lam, shifts, tighten, False, best, c)
        evaluations += 1
        start = x.copy()
        out = _gps(
            x,
            theta0,
            lower,
            upper,
            settings_f,
            settings_i,
            omega,
            budget,
            max(budget - evaluations, 0),
            data_f,
            data_i,
            lam,
            shifts,
            tighten,
            False,
            best,
            c,
        )
        evaluations += out[3]
        polls += out[2]
        moved = False
        for j in range(x.size):
            if x[j] != start[j]:
                moved = True
        evaluate(x, data_f, data_i, c)
        evaluations += 1
        violation = 0.0
        for j in range(m):
            c[j] += tighten
            violation = max(violation, c[j])
        at_finest = omega <= settings_f[F_MESH_TOL]
        if at_finest and violation <= settings_f[F_CON_TOL]:
            reason = 5
            break
        if evaluations >= budget:
            reason = 4
            break
        if at_finest and not moved:
            reason = 6
            break
        for j in range(m):
            lam[j] = min(lam[j] * _barrier_slope(c[j], shifts[j]), _MAX_MULTIPLIER)
        if violation > _PROGRESS * previous:
            rho = min(rho * settings_f[F_PENALTY_FACTOR], _MAX_PENALTY)
        previous = violation
    totals[0] += evaluations
    totals[1] += iterations
    totals[2] += polls
    return reason


def constraint_buffer(data_i: np.ndarray) -> FloatArray:
    """An array for :func:`evaluate`: the constraints, then scratch space (positions, q)."""
    return np.empty(int(constraint_total(data_i)) + int(scratch_size(data_i)))


def constraint_count(data_i: np.ndarray) -> int:
    return int(constraint_total(data_i))


def configuration(x: FloatArray, data_f: FloatArray, data_i: np.ndarray) -> FloatArray:
    """The configuration of a point (itself in full mode, completed in reduced mode)."""
    c = constraint_buffer(data_i)
    evaluate(x, data_f, data_i, c)
    m, n = constraint_count(data_i), int(data_i[0])
    return c[m + 2 * n + 2 : m + 3 * n + 2].copy()


def pack_problem(
    lengths: FloatArray,
    base: FloatArray,
    target: FloatArray,
    tolerance: FloatArray,
    min_distance: float,
    q_prev: FloatArray,
    control_points: FloatArray,
    clearance_links: tuple[int, ...],
    centers: FloatArray,
    radii: FloatArray,
    norm: int,
    *,
    reduced: bool = False,
    branch: int = 1,
    step_bounds: FloatArray | None = None,
) -> tuple[FloatArray, np.ndarray]:
    """The float and integer arrays the kernel reads the problem from.

    ``data_f``: lengths (n), base (2), target (3), tolerance (3), d0, q_prev (n), control-point
    fractions (k), obstacle centres (2 o), radii (o), step bounds (n).
    ``data_i``: n, k, L, o, norm code (1, 2, 0 for inf), reduced flag, elbow branch (±1),
    box flag, control-point links (k), clearance links (L).
    """
    n = lengths.size
    k = control_points.shape[0] if radii.size else 0
    links = len(clearance_links) if radii.size else 0
    bounds = np.full(n, np.inf) if step_bounds is None else np.asarray(step_bounds, dtype=float)
    data_f = np.concatenate(
        [
            lengths,
            base,
            target[:3],
            tolerance,
            [min_distance],
            q_prev,
            control_points[:k, 1],
            centers.reshape(-1),
            radii,
            bounds,
        ]
    ).astype(float)
    data_i = np.array(
        [
            n,
            k,
            links,
            radii.size,
            norm,
            int(reduced),
            branch,
            int(reduced and step_bounds is not None),
        ]
        + [int(v) for v in control_points[:k, 0]]
        + [int(v) for v in clearance_links[:links]],
        dtype=np.int64,
    )
    return data_f, data_i
