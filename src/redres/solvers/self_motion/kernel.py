# The kernel functions are untyped on purpose: numba infers their types when it compiles them.
# mypy: disable-error-code="no-untyped-def"
r"""The stages of :mod:`~redres.solvers.self_motion.samples`' evaluation, compiled.

:class:`~redres.solvers.self_motion.samples.PoseSampler` evaluates a few hundred samples per
call, a dozen calls per pose; in NumPy each call is about a hundred small-array operations, and
their call overhead (not the arithmetic) is most of ``self_motion``'s time. Here the same
computation runs in scalar loops compiled by numba (the ``fast`` extra), in four stages:

1. :func:`wrist_cosine` — the wrist offset :math:`d = w - P_a` and
   :math:`\cos\theta = (\|d\|^2 - \rho_1^2 - \rho_2^2)/(2\rho_1\rho_2)` (closed_form's docstring);
2. NumPy: :math:`\theta = \pm\arccos(\cos\theta)`, the two ``arctan2`` of :math:`A`;
3. :func:`assemble` — the joints of both branches and their 2π-equivalents nearest the
   reference (:func:`~redres.planar.self_motion.make_continuous`); for the other
   charts the closed form stays NumPy's and :func:`continuous` does the rest;
4. NumPy: cos and sin of the link angles; :func:`score` — clearances, bounds, step cost.

**Bit-identical to the NumPy path, by construction.** Every transcendental function (``cos``,
``sin``, ``arccos``, ``arctan2``) is NumPy's own, called between the stages, because NumPy's
SIMD ``arccos``/``arctan2`` differ from libm's in the last bit. The kernels do only +, −, ×,
÷, √, min/max and comparisons, which IEEE 754 rounds the same everywhere, in the order the NumPy
expressions evaluate them (sums over joints left to right, as NumPy reduces an axis shorter
than 8; :func:`~.fast_samples.supported` refuses longer arms). So a run gives the same bytes
with or without numba, and with numba the kernels give the same bits as when run interpreted.
Without numba the NumPy path is used (interpreted scalar loops would be much slower).
:mod:`~.fast_samples` calls the stages.
"""

from __future__ import annotations

import numpy as np

from redres.core.angles import TWO_PI
from redres.core.compiled import jit
from redres.solvers.self_motion.aot import exported


@jit
def wrist_cosine(
    cos_a, sin_a, dx0, dy0, step, base_x, base_y, lengths, rho1, rho2, slack, out_d, out_c, reach
):
    r"""Stage 1: :math:`d = (x - l_n\cos\varphi - P_{a,x},\ y - l_n\sin\varphi - P_{a,y})` with
    :math:`P_a = b + \sum_{k<a} l_k (\cos\alpha_k, \sin\alpha_k)`, and :math:`\cos\theta`.

    Args:
        cos_a, sin_a: ``(P, r)`` cos and sin of the absolute angles of the fixed links.
        dx0, dy0: :math:`x - l_n\cos\varphi`, :math:`y - l_n\sin\varphi` [m] of sample p
            at ``p * step`` (step 0: one target for all, 1: one each).
        base_x, base_y: the base [m]; lengths: ``(n,)`` [m]; rho1, rho2: links a and b [m].
        out_d: ``(2, P)`` receives :math:`d` [m]; out_c: ``(P,)`` :math:`\cos\theta`
            clipped to [−1, 1]; reach: ``(P,)`` whether :math:`|\cos\theta| \le` ``slack``
            (an argument, not a global: numba's disk cache would keep a changed global of
            another module).
    """
    size, r = cos_a.shape
    for p in range(size):
        px = base_x
        py = base_y
        for k in range(r):
            px = px + lengths[k] * cos_a[p, k]
            py = py + lengths[k] * sin_a[p, k]
        dx = dx0[p * step] - px
        dy = dy0[p * step] - py
        cos_theta = (dx * dx + dy * dy - rho1 * rho1 - rho2 * rho2) / (2.0 * rho1 * rho2)
        out_d[0, p] = dx
        out_d[1, p] = dy
        out_c[p] = min(max(cos_theta, -1.0), 1.0)
        reach[p] = abs(cos_theta) <= slack


@jit
def assemble(
    params, before_a, atan_d, atan_w, theta, phi, step, reference, limits, has_limits, q, alpha
):
    r"""Stage 3: joints :math:`q_a = A - \alpha_{a-1}`, :math:`q_b = \theta`-side, :math:`q_c`
    (closed_form's docstring, ψ = 0 and no inner joints in the default chart), then each joint
    moved by whole turns to the equivalent nearest ``reference`` (inside ``limits`` if any).

    Args:
        params: ``(P, r)`` the first r joints [rad]; before_a: ``(P,)`` their sum
            :math:`\alpha_{a-1}`; atan_d, atan_w: ``(P,)`` the two arctan2 whose difference is
            A [rad]; theta: ``(P,)`` θ [rad];
            phi: target orientation [rad] of sample p at ``p * step``; reference: ``(n,)``;
            limits: ``(n, 2)`` [rad], read only if has_limits.
        q: ``(P, n)`` receives the configurations [rad], alpha ``(P, m)`` their first m link
            angles :math:`\alpha_k = \sum_{j \le k} q_j` (summed as ``np.cumsum``).
    """
    size, r = params.shape
    for p in range(size):
        big_a = atan_d[p] - atan_w[p]
        alpha_a = big_a - 0.0
        alpha_b = big_a + theta[p] - 0.0
        for j in range(r):
            q[p, j] = params[p, j]
        q[p, r] = alpha_a - before_a[p]
        q[p, r + 1] = alpha_b - alpha_a - 0.0
        q[p, r + 2] = phi[p * step] - alpha_b - 0.0
        _continuous_row(q, p, reference, limits, has_limits, alpha)


@jit
def continuous(q, reference, limits, has_limits, alpha):
    """Stage 3 for configurations of any chart ``q`` ``(P, n)`` [rad], in place: each joint
    moved by whole turns to the equivalent nearest ``reference``; ``alpha`` as in
    :func:`assemble`."""
    for p in range(q.shape[0]):
        _continuous_row(q, p, reference, limits, has_limits, alpha)


@jit
def _continuous_row(q, p, reference, limits, has_limits, alpha):
    """make_continuous for row p of q, and the first link angles of the result."""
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
        if j < alpha.shape[1]:
            alpha[p, j] = nearest if j == 0 else alpha[p, j - 1] + nearest


@jit
def score(q, cos_q, sin_q, reachable, data, links, bounds, codes, cost, feasible, clearance):
    r"""Stage 4: smallest clearance, feasibility and step cost of configurations.

    Joints :math:`p_k = b + \sum_{m<k} l_m (\cos\alpha_m, \sin\alpha_m)`; a control point at
    fraction s of link L is :math:`p_{L-1} + s(p_L - p_{L-1})`, its clearance
    :math:`\|p - c\| - \rho`; a clearance link's is the distance from c to the closest point
    of its segment, minus ρ (:mod:`redres.planar.obstacles`). The cost is
    :math:`\|q - q^{ref}\|_p` plus ``TIE_WEIGHT`` times the tie-break norm, ∞ if infeasible.

    Args:
        q: ``(P, n)`` [rad]; cos_q, sin_q: ``(P, m)`` of the first m link angles
            :math:`\alpha` (m: the farthest link a clearance needs).
        reachable: ``(P,)`` whether the wrist is reachable.
        data: ``[base_x, base_y, d0, tie_weight, l_1..l_n, (link, s) per control point,
            (c_x, c_y, ρ) per obstacle]``.
        links: ``(k_l,)`` clearance links (from 1); codes: ``[n_points, n_obstacles, norm
            (1, 2, 0 = ∞), tie (0 none, 1 redundant joints, 2 euclidean), r]``.
        bounds: ``(3, n)`` lower and upper bounds and the reference [rad].
        cost, feasible, clearance: ``(P,)`` receive the cost [rad], feasibility and smallest
            clearance [m].
    """
    size, n = q.shape
    lower, upper, reference = bounds[0], bounds[1], bounds[2]
    n_points, n_obstacles, norm, tie, r = codes[0], codes[1], codes[2], codes[3], codes[4]
    base_x, base_y, d0, tie_weight = data[0], data[1], data[2], data[3]
    lengths = data[4 : 4 + n]
    points = data[4 + n : 4 + n + 2 * n_points]
    circles = data[4 + n + 2 * n_points :]
    joints = np.empty((cos_q.shape[1] + 1, 2))
    for p in range(size):
        # Joint positions: cumulative sums of the link vectors, then the base added.
        sx = 0.0
        sy = 0.0
        joints[0, 0] = base_x
        joints[0, 1] = base_y
        for k in range(cos_q.shape[1]):
            ex = lengths[k] * cos_q[p, k]
            ey = lengths[k] * sin_q[p, k]
            sx = ex if k == 0 else sx + ex
            sy = ey if k == 0 else sy + ey
            joints[k + 1, 0] = sx + base_x
            joints[k + 1, 1] = sy + base_y
        smallest = np.inf
        if n_obstacles:
            for m in range(n_points):
                link = int(points[2 * m])
                s = points[2 * m + 1]
                x0, y0 = joints[link - 1, 0], joints[link - 1, 1]
                x = x0 + s * (joints[link, 0] - x0)
                y = y0 + s * (joints[link, 1] - y0)
                for o in range(n_obstacles):
                    ox, oy = x - circles[3 * o], y - circles[3 * o + 1]
                    smallest = min(smallest, np.sqrt(ox * ox + oy * oy) - circles[3 * o + 2])
            for link in links:
                ax, ay = joints[link - 1, 0], joints[link - 1, 1]
                abx, aby = joints[link, 0] - ax, joints[link, 1] - ay
                length2 = abx * abx + aby * aby
                for o in range(n_obstacles):
                    acx, acy = circles[3 * o] - ax, circles[3 * o + 1] - ay
                    t = (acx * abx + acy * aby) / (length2 if length2 > 0 else 1.0)
                    t = min(max(t, 0.0), 1.0)
                    ox = ax + t * abx - circles[3 * o]
                    oy = ay + t * aby - circles[3 * o + 1]
                    smallest = min(smallest, np.sqrt(ox * ox + oy * oy) - circles[3 * o + 2])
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


# Where they were compiled ahead of time (:mod:`.aot`), the module's functions replace these.
JIT_KERNELS = {"wrist_cosine": wrist_cosine, "assemble": assemble, "score": score}
wrist_cosine = exported("wrist_cosine", wrist_cosine)
assemble = exported("assemble", assemble)
score = exported("score", score)
