# The kernel functions are untyped on purpose: numba infers their types when it compiles them.
# mypy: disable-error-code="no-untyped-def"
r""":mod:`~redres.solvers.self_motion.samples`' evaluation of samples, compiled.

:class:`~redres.solvers.self_motion.samples.PoseSampler` evaluates a few hundred samples per
call, a dozen calls per pose; in NumPy each call is about a hundred small-array operations, and
their call overhead (not the arithmetic) is most of ``self_motion``'s time. Here the same
computation runs in scalar loops compiled by numba (the ``fast`` extra), one call per
evaluation:

* :func:`sample` — the whole evaluation in the default chart (the last three joints free): the
  wrist offset :math:`d = w - P_a`,
  :math:`\cos\theta = (\|d\|^2 - \rho_1^2 - \rho_2^2)/(2\rho_1\rho_2)` (closed_form's
  docstring), :math:`\theta = \pm\arccos(\cos\theta)` and the joints of the branch, each moved
  by whole turns to the equivalent nearest the reference
  (:func:`~redres.planar.self_motion.make_continuous`), then :func:`score`'s figures;
* :func:`continuous` and :func:`score` — the same after the closed form, for configurations any
  chart computed with NumPy: clearances (the planar geometry kernel,
  :mod:`redres.planar.geometry_kernel`), bounds and step cost.

**The NumPy path's bits.** The kernels do the NumPy expressions' operations in their order
(sums over joints left to right, as NumPy reduces an axis shorter than 8;
:func:`~.fast_samples.supported` refuses longer arms), +, −, ×, ÷ and √ rounded as IEEE 754
rounds them everywhere, and ``cos``, ``sin``, ``acos`` and ``atan2`` from libm. NumPy calls
libm's too except where it dispatches them to AVX-512 code, which may differ in the last bit:
there the two paths agree to about 1e-15 rad instead of bit for bit. With numba the kernels
give the same bits as when run interpreted. Without numba the NumPy path is used (interpreted
scalar loops would be much slower). :mod:`~.fast_samples` calls the kernels.
"""

from __future__ import annotations

import math

import numpy as np

from redres.core.angles import TWO_PI
from redres.core.compiled import jit
from redres.planar.geometry_kernel import clearances, joint_positions
from redres.solvers.self_motion.aot import exported

# ``data`` of the kernels, by index (then the link lengths).
D_BASE_X, D_BASE_Y, D_D0, D_TIE_WEIGHT, D_RHO1, D_RHO2, D_SLACK, D_LENGTHS = range(8)
# ``codes`` of the kernels, by index.
C_NORM, C_TIE, C_R, C_LINKS_USED = range(4)


@jit
def sample(
    s,
    signs,
    wrist,
    step,
    limits,
    has_limits,
    data,
    geometry_i,
    geometry_f,
    bounds,
    codes,
    q,
    cost,
    feasible,
    reachable,
    clearance,
):
    r"""Samples of the default chart: configurations, cost, feasibility, reach, clearance.

    Args:
        s: ``(P, r)`` the first r joints [rad]; signs: ``(P,)`` the branch, ±1 (θ's sign).
        wrist: ``(3, ·)`` :math:`x - l_n\cos\varphi`, :math:`y - l_n\sin\varphi` [m] and
            φ [rad] of sample p's target in column ``p * step`` (step 0: one target for all).
        limits: ``(n, 2)`` [rad], read only if has_limits.
        data, geometry_i, geometry_f, bounds, codes: as :func:`score` (``data`` also holds
            ρ1, ρ2, the lengths of links a and b [m], and the reach slack on |cos θ| ≤ 1).
        q: ``(P, n)``, cost, feasible, reachable, clearance: ``(P,)`` receive the results.
    """
    size, r = s.shape
    base_x = data[D_BASE_X]
    base_y = data[D_BASE_Y]
    rho1 = data[D_RHO1]
    rho2 = data[D_RHO2]
    reference = bounds[2]
    for p in range(size):
        # The wrist: P_a = b + sum_k l_k (cos, sin)(alpha_k), summed from the base as
        # SelfMotion.branch sums it, then d = w - P_a and cos(theta).
        angle = 0.0
        px = base_x
        py = base_y
        for k in range(r):
            angle = angle + s[p, k]
            px = px + data[D_LENGTHS + k] * math.cos(angle)
            py = py + data[D_LENGTHS + k] * math.sin(angle)
        dx = wrist[0, p * step] - px
        dy = wrist[1, p * step] - py
        cos_theta = (dx * dx + dy * dy - rho1 * rho1 - rho2 * rho2) / (2.0 * rho1 * rho2)
        reachable[p] = abs(cos_theta) <= data[D_SLACK]
        theta = signs[p] * math.acos(min(max(cos_theta, -1.0), 1.0))
        big_a = math.atan2(dy, dx) - math.atan2(
            rho2 * math.sin(theta), rho1 + rho2 * math.cos(theta)
        )
        # The joints (psi = 0, no inner joints in the default chart), then continuous.
        alpha_a = big_a - 0.0
        alpha_b = big_a + theta - 0.0
        for j in range(r):
            q[p, j] = s[p, j]
        q[p, r] = alpha_a - angle
        q[p, r + 1] = alpha_b - alpha_a - 0.0
        q[p, r + 2] = wrist[2, p * step] - alpha_b - 0.0
        _continuous_row(q, p, reference, limits, has_limits)
    score(q, reachable, data, geometry_i, geometry_f, bounds, codes, cost, feasible, clearance)


@jit
def continuous(q, reference, limits, has_limits):
    """Configurations of any chart ``q`` ``(P, n)`` [rad], in place: each joint moved by whole
    turns to the equivalent nearest ``reference`` (inside ``limits`` if has_limits)."""
    for p in range(q.shape[0]):
        _continuous_row(q, p, reference, limits, has_limits)


@jit(inline=True)
def _continuous_row(q, p, reference, limits, has_limits):
    """make_continuous for row p of q."""
    for j in range(q.shape[1]):
        diff = q[p, j] - reference[j]
        nearest = reference[j] + (diff - TWO_PI * np.rint(diff / TWO_PI))
        if has_limits:
            # The nearest of the three nearest equivalents inside the limits, first on ties.
            chosen = nearest
            best = np.inf
            found = False
            for shift in (-TWO_PI, 0.0, TWO_PI):
                option = nearest + shift
                if option >= limits[j, 0] and option <= limits[j, 1]:
                    distance = abs(option - reference[j])
                    if not found or distance < best:
                        chosen, best, found = option, distance, True
            nearest = chosen
        q[p, j] = nearest


@jit
def score(q, reachable, data, geometry_i, geometry_f, bounds, codes, cost, feasible, clearance):
    r"""Smallest clearance, feasibility and step cost of configurations.

    The clearances are :func:`~redres.planar.geometry_kernel.clearances` (every control point
    and clearance link from every disc). The cost is :math:`\|q - q^{ref}\|_p` plus
    ``TIE_WEIGHT`` times the tie-break norm, ∞ if infeasible.

    Args:
        q: ``(P, n)`` [rad]; reachable: ``(P,)`` whether the wrist is reachable.
        data: ``[base_x, base_y, d0, tie_weight, rho1, rho2, slack, l_1..l_n]`` (``D_*``).
        geometry_i: ``[k, L, point links (k), clearance links (L)]`` (links from 1);
            geometry_f: ``[point fractions (k), disc centres (2 o), radii (o)]``, o from
            ``codes``.
        bounds: ``(3, n)`` lower and upper bounds and the reference [rad].
        codes: ``[norm (1, 2, 0 = ∞), tie (0 none, 1 redundant joints, 2 euclidean), r,
            links used (the farthest link a clearance needs), o]``.
        cost, feasible, clearance: ``(P,)`` receive the cost [rad], feasibility and smallest
            clearance [m].
    """
    size, n = q.shape
    lower, upper, reference = bounds[0], bounds[1], bounds[2]
    norm, tie, r, used, obstacles = codes[0], codes[1], codes[2], codes[3], codes[4]
    d0, tie_weight = data[D_D0], data[D_TIE_WEIGHT]
    lengths = data[D_LENGTHS:]
    k, links = geometry_i[0], geometry_i[1]
    point_links = geometry_i[2 : 2 + k]
    clearance_links = geometry_i[2 + k : 2 + k + links]
    fractions = geometry_f[:k]
    centers = geometry_f[k : k + 2 * obstacles]
    radii = geometry_f[k + 2 * obstacles : k + 3 * obstacles]
    xs = np.empty(used + 1)
    ys = np.empty(used + 1)
    pairs = np.empty((k + links) * obstacles)
    for p in range(size):
        joint_positions(q[p], lengths, data[D_BASE_X], data[D_BASE_Y], used, xs, ys)
        smallest = np.inf
        for i in range(
            clearances(xs, ys, point_links, fractions, clearance_links, centers, radii, pairs)
        ):
            smallest = min(smallest, pairs[i])
        inside = True
        total = 0.0
        squares = 0.0
        head = 0.0
        for j in range(n):
            inside = inside and q[p, j] >= lower[j] and q[p, j] <= upper[j]
            step = abs(q[p, j] - reference[j])
            if norm == 1:
                total = step if j == 0 else total + step
            elif norm == 0:
                total = step if j == 0 else max(total, step)
            squares = step * step if j == 0 else squares + step * step
            if j == r - 1:
                head = squares
        if norm == 2:
            total = np.sqrt(squares)
        elif tie == 1:
            total = total + tie_weight * np.sqrt(head)
        elif tie == 2:
            total = total + tie_weight * np.sqrt(squares)
        ok = reachable[p] and inside and smallest >= d0
        cost[p] = total if ok else np.inf
        feasible[p] = ok
        clearance[p] = smallest


@jit
def keep_best(trial, found, stands_for, x, best, kept):
    """One zoom level's choice (:func:`~.zoom.zoom_minimize`), in place: bracket i moves to
    its best point (the first minimum, or the first NaN, as ``np.argmin``) if that beats
    ``best[i]``."""
    for i in range(found.shape[0]):
        pick = 0
        value = found[i, 0]
        if not np.isnan(value):
            for k in range(1, found.shape[1]):
                if np.isnan(found[i, k]):
                    pick, value = k, found[i, k]
                    break
                if found[i, k] < value:
                    pick, value = k, found[i, k]
        if value < best[i]:
            x[i] = trial[i, pick]
            best[i] = value
            kept[i, :] = stands_for[i, pick, :]


@jit
def zoom(
    x,
    best,
    kept,
    sides,
    h,
    tolerance,
    grid,
    wrist,
    limits,
    has_limits,
    data,
    geometry_i,
    geometry_f,
    bounds,
    codes,
    counts,
):
    """:func:`~.zoom.zoom_minimize` of brackets ``x ± h`` of the default chart's r = 1 joint,
    bracket i on the branch ``sides[i]`` (±1), one target (``wrist`` ``(3, 1)``): every
    level's :func:`sample` and :func:`keep_best` in one call. ``x``, ``best``, ``kept``
    ``(b, n)`` are updated in place; ``counts`` receives the evaluations and the levels."""
    b = x.shape[0]
    points = grid.shape[0]
    n = kept.shape[1]
    size = b * points
    trial = np.empty((b, points))
    s = np.empty((size, 1))
    signs = np.empty(size)
    for i in range(b):
        for k in range(points):
            signs[i * points + k] = sides[i]
    q = np.empty((size, n))
    cost = np.empty(size)
    feasible = np.empty(size, dtype=np.bool_)
    reachable = np.empty(size, dtype=np.bool_)
    clearance = np.empty(size)
    evaluations = 0
    levels = 0
    while h > tolerance and b > 0:
        for i in range(b):
            for k in range(points):
                trial[i, k] = x[i] + h * grid[k]
                s[i * points + k, 0] = trial[i, k]
        sample(
            s,
            signs,
            wrist,
            0,
            limits,
            has_limits,
            data,
            geometry_i,
            geometry_f,
            bounds,
            codes,
            q,
            cost,
            feasible,
            reachable,
            clearance,
        )
        evaluations += size
        keep_best(trial, cost.reshape((b, points)), q.reshape((b, points, n)), x, best, kept)
        h *= 2.0 / (points - 1)
        levels += 1
    counts[0] = evaluations
    counts[1] = levels


@jit
def scan_and_zoom(
    grid,
    ref,
    window,
    periodic,
    candidates,
    spacing,
    tolerance,
    zoom_grid,
    wrist,
    limits,
    has_limits,
    data,
    geometry_i,
    geometry_f,
    bounds,
    codes,
    q_out,
    counts,
    window_out,
):
    """:meth:`~.planar.SelfMotionStepSolver._solve_scalar` for the default chart, one target,
    in one call: both branches of the grid points within ``window`` of ``ref`` (widened until
    the best cost proves the window sufficient), the ``candidates`` best grid local minima,
    :func:`zoom`, the best configuration into ``q_out``.

    ``counts`` receives the evaluations, the zoom's levels and a status: 0 solved, 1 no sample
    feasible, 2 no grid point in the window (the caller's NumPy code then says why);
    ``window_out`` the last window [rad].
    """
    size = grid.shape[0]
    n = q_out.shape[0]
    index = np.empty(size, dtype=np.int64)
    s = np.empty((2 * size, 1))
    signs = np.empty(2 * size)
    q = np.empty((2 * size, n))
    cost = np.empty(2 * size)
    feasible = np.empty(2 * size, dtype=np.bool_)
    reachable = np.empty(2 * size, dtype=np.bool_)
    clearance = np.empty(2 * size)
    evaluations = 0
    m = 0
    while True:
        m = 0
        for i in range(size):
            if window >= math.pi or abs(grid[i] - ref) <= window:
                index[m] = i
                m += 1
        window_out[0] = window
        if m == 0:
            counts[2] = 2
            return
        for c in range(m):  # sample (k, b) at 2k + b, branch 0 (theta >= 0) first
            s[2 * c, 0] = grid[index[c]]
            s[2 * c + 1, 0] = grid[index[c]]
            signs[2 * c] = 1.0
            signs[2 * c + 1] = -1.0
        used = 2 * m
        sample(
            s[:used],
            signs[:used],
            wrist,
            0,
            limits,
            has_limits,
            data,
            geometry_i,
            geometry_f,
            bounds,
            codes,
            q[:used],
            cost[:used],
            feasible[:used],
            reachable[:used],
            clearance[:used],
        )
        evaluations += used
        best = cost[0]
        for i in range(1, used):  # np.min: NaN wins
            if np.isnan(best):
                break
            if np.isnan(cost[i]) or cost[i] < best:
                best = cost[i]
        if window >= math.pi or best <= window:
            break
        window = math.pi if not np.isfinite(best) else max(best, 2.0 * window)
    counts[0] = evaluations
    if not feasible[: 2 * m].any():
        counts[2] = 1
        return
    # Grid local minima (grid_local_minima): finite, <= both neighbours along the grid
    # (wrapping round if the whole turn was scanned), in row-major order.
    wraps = periodic and window >= math.pi
    minima = np.empty(2 * m, dtype=np.int64)
    found = 0
    for k in range(m):
        for b in range(2):
            value = cost[2 * k + b]
            left = np.inf if k == 0 and not wraps else cost[2 * ((k - 1) % m) + b]
            right = np.inf if k == m - 1 and not wraps else cost[2 * ((k + 1) % m) + b]
            if np.isfinite(value) and value <= left and value <= right:
                minima[found] = 2 * k + b
                found += 1
    # The ``candidates`` smallest, ties in order (a stable argsort's first entries).
    chosen = min(candidates, found)
    taken = np.zeros(found, dtype=np.bool_)
    x = np.empty(chosen)
    values = np.empty(chosen)
    kept = np.empty((chosen, n))
    sides = np.empty(chosen)
    for c in range(chosen):
        pick = -1
        for i in range(found):
            if not taken[i] and (pick < 0 or cost[minima[i]] < cost[minima[pick]]):
                pick = i
        taken[pick] = True
        flat = minima[pick]
        x[c] = grid[index[flat // 2]]
        values[c] = cost[flat]
        kept[c, :] = q[flat, :]
        sides[c] = 1.0 if flat % 2 == 0 else -1.0
    levels = np.zeros(2, dtype=np.int64)
    zoom(
        x,
        values,
        kept,
        sides,
        spacing,
        tolerance,
        zoom_grid,
        wrist,
        limits,
        has_limits,
        data,
        geometry_i,
        geometry_f,
        bounds,
        codes,
        levels,
    )
    pick = 0  # np.argmin: the first minimum, or the first NaN
    for c in range(chosen):
        if np.isnan(values[c]):
            pick = c
            break
        if values[c] < values[pick]:
            pick = c
    q_out[:] = kept[pick, :]
    counts[0] = evaluations + levels[0]
    counts[1] = levels[1]
    counts[2] = 0


# Where they were compiled ahead of time (:mod:`.aot`), the module's functions replace these.
JIT_KERNELS = {
    "sample": sample,
    "continuous": continuous,
    "score": score,
    "keep_best": keep_best,
    "zoom": zoom,
    "scan_and_zoom": scan_and_zoom,
}
sample = exported("sample", sample)
continuous = exported("continuous", continuous)
score = exported("score", score)
keep_best = exported("keep_best", keep_best)
zoom = exported("zoom", zoom)
scan_and_zoom = exported("scan_and_zoom", scan_and_zoom)
