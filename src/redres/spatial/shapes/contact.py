r"""One evaluation per capsule–shape pair: the signed distance, the witness on the capsule axis
and the unit gradient there, for boxes and cylinders (the shapes whose distance along a
segment has no one-line closed form).

For a capsule ``([a, b], r)`` and a convex solid with signed distance function sdf, the
clearance is :math:`d = \min_{t \in [0, 1]} \mathrm{sdf}(a + t(b - a)) - r`; its witness is
the minimiser's axis point :math:`x = a + t^*(b - a)` and the unit gradient
:math:`\hat u = \nabla \mathrm{sdf}(x)` (outside: from the solid's nearest point to x; inside:
the normal of the nearest face, or the radial or axial direction of a cylinder), so that by the
envelope theorem :math:`\partial d / \partial q = \hat u^\top J(x)`.

* box: :math:`t^*` is exact: the smallest sdf over the candidates of
  :func:`redres.spatial.distances.segment_box_contact` (ends, face-plane crossings, the
  minimiser of each smooth piece, the kinks inside);
* cylinder: :math:`t^*` is bracketed on a 65-point grid and refined by 40 golden-section
  steps (bracket below 1e-9), then compared with both ends.

Two implementations give the same numbers (the tests hold them within 1e-12): NumPy,
vectorised over the capsules (:mod:`redres.spatial.distances`, :mod:`.cylinder`), and scalar
loops compiled by numba (the ``fast`` extra), written here and compiled on their first call,
so importing this module never imports numba. :func:`kernels` says which is in use.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from redres.core import compiled
from redres.core.robot import FloatArray

_EPS = 1e-14  # as redres.spatial.distances: parallel directions and zero components
GOLDEN_RATIO = (math.sqrt(5.0) - 1.0) / 2.0
AXIS_SAMPLES = 65
GOLDEN_STEPS = 40

_COMPILED: dict[str, Any] = {}
USE_COMPILED = True
"""Use the compiled kernels where numba is installed (false: the NumPy code, for tests)."""


def _box_sdf3(x0: float, x1: float, x2: float, h0: float, h1: float, h2: float) -> float:
    """:func:`redres.spatial.distances.box_sdf` of one point, in the same operation order."""
    e0, e1, e2 = abs(x0) - h0, abs(x1) - h1, abs(x2) - h2
    p0, p1, p2 = max(e0, 0.0), max(e1, 0.0), max(e2, 0.0)
    outside = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
    return outside + min(max(max(e0, e1), e2), 0.0)


def _clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


def _segment_in_frame(a: Any, b: Any, k: int, center: Any, rot: Any, la: Any, d: Any) -> None:
    """Capsule k's axis in the shape's frame: ``la = R^T (a_k - c)`` and ``d = R^T (b_k - c) -
    la``, each summed in einsum's order (the NumPy path's bits)."""
    for i in range(3):
        ra = (a[k, 0] - center[0]) * rot[0, i]
        ra += (a[k, 1] - center[1]) * rot[1, i]
        ra += (a[k, 2] - center[2]) * rot[2, i]
        rb = (b[k, 0] - center[0]) * rot[0, i]
        rb += (b[k, 1] - center[1]) * rot[1, i]
        rb += (b[k, 2] - center[2]) * rot[2, i]
        la[i] = ra
        d[i] = rb - ra


def box_contact_kernel(
    a: FloatArray,
    b: FloatArray,
    center: FloatArray,
    rot: FloatArray,
    half: FloatArray,
    radius: FloatArray,
    value: FloatArray,
    point: FloatArray,
    unit: FloatArray,
) -> None:
    """Capsules ``a, b (k, 3)`` (world), radii ``(k,)`` against a box: fills ``value (k,)``
    [m], ``point (k, 3)`` and ``unit (k, 3)`` (module docstring). Scalar loops for numba,
    the candidates and their order those of ``segment_box_contact``."""
    cand = np.empty(30)
    alpha = np.empty(6)
    beta = np.empty(6)
    h = (half[0], half[1], half[2])
    for k in range(a.shape[0]):
        # Box frame: R^T (x - c), summed in einsum's order.
        la = np.empty(3)
        d = np.empty(3)
        _segment_in_frame(a, b, k, center, rot, la, d)
        # Ends and face-plane crossings, sorted: the breaks between smooth pieces.
        cand[0], cand[1] = 0.0, 1.0
        for i in range(3):
            ok = abs(d[i]) > _EPS
            safe = d[i] if ok else 1.0
            cand[2 + i] = _clip((h[i] - la[i]) / safe, 0.0, 1.0) if ok else 0.0
            cand[5 + i] = _clip((-h[i] - la[i]) / safe, 0.0, 1.0) if ok else 0.0
        for i in range(1, 8):  # insertion sort of the 8 breaks
            v = cand[i]
            j = i - 1
            while j >= 0 and cand[j] > v:
                cand[j + 1] = cand[j]
                j -= 1
            cand[j + 1] = v
        # The minimiser of each smooth piece (the squared outside distance is a quadratic).
        for p in range(7):
            lo, hi = cand[p], cand[p + 1]
            mid = 0.5 * (lo + hi)
            num = 0.0
            den = 0.0
            for i in range(3):
                x = la[i] + mid * d[i]
                if abs(x) > h[i]:
                    target = h[i] if x > 0.0 else -h[i]
                    dd = d[i]
                else:
                    target = 0.0 if x == 0.0 else (h[i] if x > 0.0 else -h[i])
                    dd = 0.0
                if i == 0:
                    num = dd * (la[i] - target)
                    den = dd * dd
                else:
                    num += dd * (la[i] - target)
                    den += dd * dd
            num = -num
            t = num / den if den > _EPS else mid
            cand[8 + p] = _clip(t, lo, hi)
        # Kinks inside: crossings of the six lines sign * x_i(t) - h_i.
        for i in range(3):
            alpha[i] = la[i] - h[i]
            alpha[3 + i] = -la[i] - h[i]
            beta[i] = d[i]
            beta[3 + i] = -d[i]
        c = 15
        for i in range(6):
            for j in range(i + 1, 6):
                db = beta[i] - beta[j]
                ok = abs(db) > _EPS
                t = (alpha[j] - alpha[i]) / (db if ok else 1.0)
                cand[c] = _clip(t, 0.0, 1.0) if ok else 0.0
                c += 1
        best = np.inf
        best_t = 0.0
        for m in range(30):
            t = cand[m]
            g = _box_sdf3(la[0] + t * d[0], la[1] + t * d[1], la[2] + t * d[2], h[0], h[1], h[2])
            if g < best:
                best = g
                best_t = t
        value[k] = best - radius[k]
        # The witness: the axis point, and the sdf's gradient there (in the box frame).
        u = np.empty(3)
        norm2 = 0.0
        for i in range(3):
            x = la[i] + best_t * d[i]
            u[i] = x - _clip(x, -h[i], h[i])
            norm2 += u[i] * u[i]
        if norm2 > 0.0:
            norm = math.sqrt(norm2)
            for i in range(3):
                u[i] /= norm
        else:  # inside (or on the surface): the normal of the face of largest excess
            face = 0
            excess = -np.inf
            for i in range(3):
                e = abs(la[i] + best_t * d[i]) - h[i]
                if e > excess:
                    excess = e
                    face = i
            x = la[face] + best_t * d[face]
            for i in range(3):
                u[i] = 0.0
            u[face] = -1.0 if x < 0.0 else 1.0
        for i in range(3):
            point[k, i] = a[k, i] + best_t * (b[k, i] - a[k, i])
            unit[k, i] = rot[i, 0] * u[0] + rot[i, 1] * u[1] + rot[i, 2] * u[2]


def _cylinder_sdf(
    la: FloatArray, d: FloatArray, t: float, radius: float, half_length: float
) -> float:
    x0, x1, x2 = la[0] + t * d[0], la[1] + t * d[1], la[2] + t * d[2]
    dr = math.hypot(x0, x1) - radius
    dz = abs(x2) - half_length
    return math.hypot(max(dr, 0.0), max(dz, 0.0)) + min(max(dr, dz), 0.0)


def cylinder_contact_kernel(
    a: FloatArray,
    b: FloatArray,
    center: FloatArray,
    rot: FloatArray,
    cyl_radius: float,
    half_length: float,
    radius: FloatArray,
    value: FloatArray,
    point: FloatArray,
    unit: FloatArray,
) -> None:
    """Capsules against a solid cylinder (axis the frame's z): as :func:`box_contact_kernel`,
    with the grid and golden-section search of :meth:`.cylinder.CylinderObstacle.contact`."""
    la = np.empty(3)
    d = np.empty(3)
    for k in range(a.shape[0]):
        _segment_in_frame(a, b, k, center, rot, la, d)
        best_g = np.inf
        best = 0
        for m in range(AXIS_SAMPLES):
            g = _cylinder_sdf(la, d, m / (AXIS_SAMPLES - 1), cyl_radius, half_length)
            if g < best_g:
                best_g = g
                best = m
        lo = max(best - 1, 0) / (AXIS_SAMPLES - 1)
        hi = min(best + 1, AXIS_SAMPLES - 1) / (AXIS_SAMPLES - 1)
        for _ in range(GOLDEN_STEPS):
            x1 = hi - GOLDEN_RATIO * (hi - lo)
            x2 = lo + GOLDEN_RATIO * (hi - lo)
            if _cylinder_sdf(la, d, x1, cyl_radius, half_length) <= _cylinder_sdf(
                la, d, x2, cyl_radius, half_length
            ):
                hi = x2
            else:
                lo = x1
        t = 0.5 * (lo + hi)
        g = _cylinder_sdf(la, d, t, cyl_radius, half_length)
        g0 = _cylinder_sdf(la, d, 0.0, cyl_radius, half_length)
        g1 = _cylinder_sdf(la, d, 1.0, cyl_radius, half_length)
        if min(g0, g1) < g:
            t, g = (0.0, g0) if g0 <= g1 else (1.0, g1)
        value[k] = g - radius[k]
        x0, x1_, x2_ = la[0] + t * d[0], la[1] + t * d[1], la[2] + t * d[2]
        rho = math.hypot(x0, x1_)
        dr = rho - cyl_radius
        dz = abs(x2_) - half_length
        radial0 = x0 / rho if rho > 0.0 else 1.0
        radial1 = x1_ / rho if rho > 0.0 else 0.0
        axial = -1.0 if x2_ < 0.0 else 1.0
        if dr > 0.0 or dz > 0.0:  # outside: from the nearest point of the solid
            pr = max(dr, 0.0)
            pz = max(dz, 0.0)
            n = math.hypot(pr, pz)
            u0, u1, u2 = pr / n * radial0, pr / n * radial1, pz / n * axial
        elif dr > dz:  # inside, nearer the mantle
            u0, u1, u2 = radial0, radial1, 0.0
        else:  # inside, nearer an end disc
            u0, u1, u2 = 0.0, 0.0, axial
        for i in range(3):
            point[k, i] = a[k, i] + t * (b[k, i] - a[k, i])
            unit[k, i] = rot[i, 0] * u0 + rot[i, 1] * u1 + rot[i, 2] * u2


def kernels() -> dict[str, Any] | None:
    """The numba-compiled kernels (compiled, or loaded from numba's cache, on the first call),
    or ``None`` without numba, under ``NUMBA_DISABLE_JIT=1`` or with :data:`USE_COMPILED`
    false: then the NumPy code runs."""
    if not USE_COMPILED:
        return None
    if not _COMPILED:
        if not compiled.COMPILED:
            return None
        helpers = ("_box_sdf3", "_clip", "_cylinder_sdf", "_segment_in_frame")
        kernel_names = {"box": "box_contact_kernel", "cylinder": "cylinder_contact_kernel"}
        _COMPILED.update(compiled.compile_in_namespace(globals(), helpers, kernel_names))
    return _COMPILED


def to_frame(x: FloatArray, center: FloatArray, rot: FloatArray) -> FloatArray:
    r"""Points ``(m, 3)`` in a shape's frame, :math:`R^T (x - c)`, summed in the kernels'
    order (so that both implementations see the same coordinates)."""
    r = x - center
    return np.asarray(r[:, 0:1] * rot[0] + r[:, 1:2] * rot[1] + r[:, 2:3] * rot[2])


def from_frame(u: FloatArray, rot: FloatArray) -> FloatArray:
    """Directions ``(m, 3)`` from a shape's frame to the base frame, :math:`R u`."""
    return np.asarray(u[:, 0:1] * rot[:, 0] + u[:, 1:2] * rot[:, 1] + u[:, 2:3] * rot[:, 2])


def flat_capsules(
    a: FloatArray, b: FloatArray, radius: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, tuple[int, ...]]:
    """Capsules of any leading shape ``(..., k, 3)`` as contiguous ``(m, 3)`` rows, their
    radii ``(m,)`` and the leading shape ``(..., k)`` to put the values back in."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    r = np.asarray(radius, dtype=float)
    if a.ndim == 2 and a.shape == b.shape and r.shape == a.shape[:1]:  # the solvers' case
        return np.ascontiguousarray(a), np.ascontiguousarray(b), np.ascontiguousarray(r), r.shape
    shape = np.broadcast_shapes(a.shape, b.shape)
    lead = shape[:-1]
    flat_a = np.ascontiguousarray(np.broadcast_to(a, shape).reshape(-1, 3))
    flat_b = np.ascontiguousarray(np.broadcast_to(b, shape).reshape(-1, 3))
    r = np.ascontiguousarray(np.broadcast_to(r, lead).reshape(-1))
    return flat_a, flat_b, r, lead
