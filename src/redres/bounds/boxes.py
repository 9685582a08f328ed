r"""The shortest path over layers of joint boxes: a lower bound on the least joint motion.

If every configuration a trajectory may take at pose i lies in one of the boxes
:math:`B_{i,1}, B_{i,2}, \dots` (centre :math:`c`, half-widths :math:`\rho`), then its step
i costs at least the 1-norm distance of the two boxes it passes through,

.. math::

    \|q_i - q_{i-1}\|_1 \ge \sum_j \max\bigl(0,\ |c_{i,a,j} - c_{i-1,b,j}|_\circ
    - \rho_{i,a,j} - \rho_{i-1,b,j}\bigr)

(:math:`|\cdot|_\circ` wrapped to [-π, π] for joints that wrap round, which then measure the
nearest equivalent as the step cost does), so its total is at least the shortest path through
the layers of boxes with these edge weights. The relaxation is the project's Viterbi kernel
(:func:`~redres.solvers.global_path.graph.relax_kernel` with box half-widths), run forwards
(:math:`F_i`, the least cost from :math:`q_0` into a box) and backwards (:math:`G_i`, the least
cost from a box to the end); :math:`F_i + G_i` bounds every trajectory through that box.

**Phase coupling.** The box distance lets every joint take its own nearest point, so a pose's
box is entered at one point and left at another for free. Where the joints also obey
:math:`\sum_j q_j \equiv \varphi \pmod{2\pi}` (a planar arm: φ is the tool's angle) and each
box carries an interval :math:`\varphi_c \pm \rho_\varphi` of it, the edge weight gains a
term. For a step from box b to box a, per joint, with :math:`d_j = c_{a,j} - c_{b,j}`
(wrapped for a joint that wraps) and :math:`\rho_j = \rho_{a,j} + \rho_{b,j}`, the least
motion :math:`\mu_j = \max(0, |d_j| - \rho_j)` is taken at
:math:`m_j = \operatorname{sign}(d_j)\,\mu_j`; let :math:`S = \sum_j m_j`. Any step
:math:`x` between the boxes (wrapped for a joint that wraps: the cost counts at least that)
has :math:`|x_j| \ge \mu_j + |x_j - m_j|_\circ` (moving off the nearest point moves away
from 0; it needs :math:`0 \in [d_j \pm \rho_j]` or :math:`|d_j| + \rho_j \le \pi`, so that
the interval does not pass round the back of the circle, else the edge keeps the plain
weight), and :math:`\sum_j x_j \equiv \Delta\varphi`, so by the triangle inequality on the circle

.. math::

    \|x\|_1 \ge \sum_j \mu_j + \max\bigl(0,\ |S - (\varphi_{c,a} - \varphi_{c,b})|_\circ
    - \rho_{\varphi,a} - \rho_{\varphi,b}\bigr)

(the second term 0 when the φ half-widths sum to π or more; :data:`COUPLING_ROUNDING` is taken
off it for rounding). It matters when the joints' intervals are wide compared with φ's: the
tolerance box gives q_{n-2}..q_n intervals of a few hundredths of a radian, φ's is 0.1°.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from redres.core.compiled import jit
from redres.core.robot import FloatArray
from redres.solvers.global_path import graph

TWO_PI = 2.0 * np.pi
COUPLING_ROUNDING = 1e-12
"""Taken off the phase term [rad]: its sums of a few dozen terms err by far less."""


@dataclass(frozen=True)
class Layer:
    r"""The boxes of one pose: centres ``(K, n)`` and half-widths ``(K, n)`` [rad]; with
    ``phase``, each box's interval of :math:`\varphi \equiv \sum_j q_j`: centre and
    half-width ``(K, 2)`` [rad] (module docstring; every layer has one or none does)."""

    centre: FloatArray
    radius: FloatArray
    phase: FloatArray | None = None


@dataclass(frozen=True)
class BoxPaths:
    """Forward and backward values of every box, and the bounding path.

    Attributes:
        bound: the least total over the layers [rad] (∞ if a layer is empty).
        through: per layer ``(K_i,)``, the least total of a path through each box [rad].
        path: the box chosen per layer on the bounding path (empty when ``bound`` is ∞).
    """

    bound: float
    through: list[FloatArray]
    path: np.ndarray


def _relax(
    value: FloatArray, prev: Layer, nxt: Layer, wraps: np.ndarray
) -> tuple[FloatArray, np.ndarray]:
    """One dense Bellman step over box distances (every box of ``prev`` to every of ``nxt``)."""
    n_prev, n_next = prev.centre.shape[0], nxt.centre.shape[0]
    best = np.full(n_next, np.inf)
    arg = np.zeros(n_next, dtype=np.intp)
    if prev.phase is not None and nxt.phase is not None:
        coupled_relax_kernel(
            value,
            np.ascontiguousarray(prev.centre),
            np.ascontiguousarray(prev.radius),
            np.ascontiguousarray(prev.phase),
            np.ascontiguousarray(nxt.centre),
            np.ascontiguousarray(nxt.radius),
            np.ascontiguousarray(nxt.phase),
            wraps,
            best,
            arg,
        )
        return best, arg
    graph.relax_kernel(
        value,
        np.ascontiguousarray(prev.centre),
        np.ascontiguousarray(nxt.centre),
        np.arange(n_next, dtype=np.intp),
        np.arange(n_prev, dtype=np.intp),
        np.zeros(n_next, dtype=np.intp),
        np.full(n_next, n_prev, dtype=np.intp),
        wraps,
        np.zeros(prev.centre.shape[1]),
        False,
        1,
        best,
        arg,
        np.ascontiguousarray(prev.radius),
        np.ascontiguousarray(nxt.radius),
        True,
    )
    return best, arg


@jit
def coupled_relax_kernel(
    value: FloatArray,
    c_prev: FloatArray,
    r_prev: FloatArray,
    p_prev: FloatArray,
    c_next: FloatArray,
    r_next: FloatArray,
    p_next: FloatArray,
    wraps: np.ndarray,
    best: FloatArray,
    arg: np.ndarray,
) -> None:
    """For each box a of the next layer, the box b of ``prev`` minimising ``value[b]`` plus
    the phase-coupled box distance (module docstring), the first on ties; ``best`` and
    ``arg`` receive the values and predecessors (scalar loops, numba)."""
    n_prev, n = c_prev.shape
    for a in range(c_next.shape[0]):
        chosen_total = np.inf
        chosen = 0
        for b in range(n_prev):
            plain = 0.0
            nearest = 0.0
            coupled = True
            for j in range(n):
                diff = c_next[a, j] - c_prev[b, j]
                if wraps[j]:
                    diff = diff - TWO_PI * np.rint(diff / TWO_PI)
                spread = r_prev[b, j] + r_next[a, j]
                step = max(0.0, abs(diff) - spread)
                if step > 0.0 and wraps[j] and abs(diff) + spread > np.pi:
                    coupled = False  # the interval passes round the circle's back
                plain += step
                nearest += step if diff > 0.0 else -step
            spread = p_prev[b, 1] + p_next[a, 1]
            if coupled and spread < np.pi:
                miss = nearest - (p_next[a, 0] - p_prev[b, 0])
                miss = abs(miss - TWO_PI * np.rint(miss / TWO_PI))
                plain += max(0.0, miss - spread - COUPLING_ROUNDING)
            total = value[b] + plain
            if b == 0 or total < chosen_total:
                chosen_total, chosen = total, b
        best[a] = chosen_total
        arg[a] = chosen


def box_paths(start: FloatArray, layers: list[Layer], wraps: np.ndarray) -> BoxPaths:
    """Forward and backward passes over ``layers`` from the point ``start`` (module docstring).

    Args:
        start: ``(n,)`` the initial joints [rad].
        layers: the boxes of poses 1..N (each may be empty, then no path exists).
        wraps: ``(n,)`` joints that wrap round.
    """
    n = start.shape[0]
    start = np.asarray(start, dtype=float)
    phase = None if layers and layers[0].phase is None else np.array([[np.sum(start), 0.0]])
    origin = Layer(start[None, :], np.zeros((1, n)), phase)
    if any(layer.centre.shape[0] == 0 for layer in layers):
        empty = [np.full(layer.centre.shape[0], np.inf) for layer in layers]
        return BoxPaths(np.inf, empty, np.empty(0, np.intp))
    forward: list[FloatArray] = []
    back: list[np.ndarray] = []
    value, prev = np.zeros(1), origin
    for layer in layers:
        value, arg = _relax(value, prev, layer, wraps)
        forward.append(value)
        back.append(arg)
        prev = layer
    backward: list[FloatArray] = [np.zeros(layers[-1].centre.shape[0])]
    for i in range(len(layers) - 2, -1, -1):
        value, _ = _relax(backward[0], layers[i + 1], layers[i], wraps)
        backward.insert(0, value)
    last = int(np.argmin(forward[-1]))
    path = np.empty(len(layers), dtype=np.intp)
    path[-1] = last
    for i in range(len(layers) - 1, 0, -1):
        path[i - 1] = back[i][path[i]]
    through = [f + b for f, b in zip(forward, backward, strict=True)]
    return BoxPaths(float(forward[-1][last]), through, path)
