r"""THE shortest path through per-pose sample sets (Viterbi): every global method's search.

``dynamic_programming`` on planar and URDF arms and ``sampled_dynamic_programming`` all run
their graph search here: :func:`shortest_path` over ``(N, S, n)`` states and
:func:`layered_path` for layers of different sizes (the band of a grid shared by every pose is
:func:`redres.solvers.self_motion.grid.band_table`).

Given a start configuration :math:`q_0` and, for each pose i = 1..N, S candidate
configurations :math:`q_{i,a}` (some infeasible), find one per pose minimising

.. math::

    J = \sum_{i=1}^{N} \|q_{i,a_i} - q_{i-1,a_{i-1}}\|_p

by Bellman's recursion :math:`V_1(a) = c(q_0, q_{1,a})`,
:math:`V_i(a) = \min_{b \in P(a)} V_{i-1}(b) + c(q_{i-1,b}, q_{i,a})`, where P(a) is every
state (dense) or a fixed neighbour table (a band of the redundancy parameter). A joint that
wraps round contributes its difference wrapped to [-π, π], the motion of the nearest
equivalent; the per-step box, if given, makes transitions that leave it cost ∞.
The loop runs over poses; each pose is one step over states × predecessors, compiled
(:func:`relax_kernel`, numba) or vectorised NumPy, with the same numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from redres.core.angles import TWO_PI, wrap_to_pi
from redres.core.compiled import COMPILED as HAVE_NUMBA
from redres.core.compiled import jit
from redres.core.problem import NORM_CODES, Norm, step_norm
from redres.core.robot import FloatArray

# Largest number of floats in one dense transition block (bounds the memory of a dense step).
_DENSE_BLOCK = 2_000_000

_NO_RADIUS = np.zeros((1, 1))
"""The half-widths :func:`relax_kernel` ignores when its states are points."""

COMPILED = HAVE_NUMBA
"""Whether :func:`shortest_path` relaxes with the compiled :func:`relax_kernel` (tests switch
it to compare with the NumPy path)."""


@dataclass(frozen=True)
class StepCost:
    """The transition cost c(a, b) = ‖Δq‖_p, with wrapping joints and an optional box.

    Attributes:
        norm: p (1, 2 or ``"inf"``).
        wraps: ``(n,)`` which joints wrap round (difference taken modulo 2π).
        box: ``(n,)`` per-step box half-widths [rad], or ``None``.
    """

    norm: Norm
    wraps: np.ndarray
    box: FloatArray | None = None

    def difference(self, q_to: FloatArray, q_from: FloatArray) -> FloatArray:
        """Joint motion ``q_to − q_from`` with wrapping joints wrapped, ``(..., n)`` [rad]."""
        diff = np.asarray(q_to) - np.asarray(q_from)
        if np.all(self.wraps):
            return wrap_to_pi(diff)
        return np.where(self.wraps, wrap_to_pi(diff), diff)

    def pairwise(
        self, q_to: FloatArray, q_from: FloatArray, table: np.ndarray | None = None
    ) -> FloatArray:
        """Costs ``(R, K)`` from ``q_from[table]`` to ``q_to`` (``(R, n)``, ``(S, n)``, ``(R, K)``;
        without a table every pair, ``(R, S)``).

        The same numbers as :meth:`__call__`, computed joint by joint on 2-D arrays: reducing a
        length-n last axis of an ``(R, K, n)`` array is several times slower in numpy.
        """
        total: FloatArray = np.zeros(())  # every step is >= 0, so 0 starts sums and maxima
        inside: np.ndarray | None = None
        for j in range(q_to.shape[1]):
            source = q_from[:, j][table] if table is not None else q_from[None, :, j]
            diff = q_to[:, j, None] - source
            step = np.abs(wrap_to_pi(diff) if self.wraps[j] else diff)
            if self.box is not None:
                fits = step <= self.box[j]
                inside = fits if inside is None else inside & fits
            if self.norm == 2:
                step = step * step
            total = np.maximum(total, step) if self.norm == "inf" else total + step
        if self.norm == 2:
            total = np.sqrt(total)
        return total if inside is None else np.where(inside, total, np.inf)

    def __call__(self, q_to: FloatArray, q_from: FloatArray) -> FloatArray:
        """Cost ``(...)`` of moving from ``q_from`` to ``q_to`` (broadcast) [rad]."""
        diff = self.difference(q_to, q_from)
        cost = step_norm(diff, self.norm)
        if self.box is not None:
            cost = np.where(np.all(np.abs(diff) <= self.box, axis=-1), cost, np.inf)
        return cost


@dataclass(frozen=True)
class NeighbourRanges:
    """Predecessor lists as slices of one array: state a's are ``index[lo[a]:hi[a]]``.

    The same lists as a table whose row a holds them in this order, padded with the sentinel
    ``sentinel`` (:meth:`table`), without building the table: with a band, rows are long
    and most of the table's construction is padding.
    """

    index: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    sentinel: int

    def table(self) -> np.ndarray:
        """The ``(S, K)`` predecessor table, K the longest list (at least 1)."""
        width = int(np.max(self.hi - self.lo, initial=0))
        slots = self.lo[:, None] + np.arange(max(width, 1))
        valid = slots < self.hi[:, None]
        if self.index.size == 0:
            return np.full(slots.shape, self.sentinel)
        return np.where(valid, self.index[np.minimum(slots, self.index.size - 1)], self.sentinel)


@dataclass(frozen=True)
class PathSolution:
    """The best path, or how far a path exists.

    Attributes:
        states: ``(k,)`` chosen state per pose for poses 1..k (k = N on success).
        step_costs: ``(k,)`` cost of each step [rad].
        unreachable_pose: 1-based pose no path reaches (no feasible state, or none within the
            allowed transitions), or ``None``.
    """

    states: np.ndarray
    step_costs: FloatArray
    unreachable_pose: int | None = None

    @property
    def total(self) -> float:
        return float(np.sum(self.step_costs))


def shortest_path(
    start: FloatArray,
    q: FloatArray,
    feasible: np.ndarray,
    cost: StepCost,
    neighbours: np.ndarray | Sequence[np.ndarray | NeighbourRanges | None] | None = None,
    retry_dense: bool = True,
) -> PathSolution:
    """Viterbi over poses (module docstring).

    Args:
        start: ``(n,)`` configuration before pose 1 [rad].
        q: ``(N, S, n)`` candidate configurations per pose [rad].
        feasible: ``(N, S)`` which candidates meet every constraint of their pose.
        cost: the transition cost.
        neighbours: ``(S, K)`` predecessor states of each state, the value S standing for "no
            predecessor", or one such table per pose (entry i for the transition into pose
            i + 1, 0-based i ≥ 1, a table or :class:`NeighbourRanges`); ``None`` allows every
            transition. If a pose has feasible
            states but none is reached through the table, it is retried with every transition.

    Returns:
        The path minimising the total cost, or the best path up to the pose before the first
        one no path reaches.
    """
    n_poses, n_states = feasible.shape
    value = np.where(feasible[0], cost(q[0], start), np.inf)
    if not np.any(np.isfinite(value)):
        return PathSolution(np.empty(0, dtype=np.intp), np.empty(0), 1)
    back = np.zeros((n_poses, n_states), dtype=np.intp)
    for i in range(1, n_poses):
        table = (
            neighbours
            if neighbours is None or isinstance(neighbours, np.ndarray)
            else neighbours[i]
        )
        new, back[i] = _relax(value, q[i - 1], q[i], cost, table, feasible[i])
        unreached = not np.any(np.isfinite(new))
        if retry_dense and table is not None and np.any(feasible[i]) and unreached:
            new, back[i] = _relax(value, q[i - 1], q[i], cost, None, feasible[i])
        if not np.any(np.isfinite(new)):
            partial = _trace(q, back, int(np.argmin(value)), i, cost, start)
            return PathSolution(partial.states, partial.step_costs, i + 1)
        value = new
    return _trace(q, back, int(np.argmin(value)), n_poses, cost, start)


def layered_path(
    start: FloatArray,
    layers: Sequence[FloatArray],
    feasible: Sequence[np.ndarray],
    cost: StepCost,
    neighbours: np.ndarray | None = None,
    retry_dense: bool = True,
) -> PathSolution:
    """:func:`shortest_path` over layers of different sizes ``(S_i, n)``.

    Each layer is padded to the largest with infeasible states after its own (they are never
    chosen and never win a tie), so the states a path returns are the layers' own indices.
    """
    size = max((layer.shape[0] for layer in layers), default=0)
    n = np.asarray(start).size
    q = np.zeros((len(layers), size, n))
    ok = np.zeros((len(layers), size), dtype=bool)
    for i, (layer, mask) in enumerate(zip(layers, feasible, strict=True)):
        q[i, : layer.shape[0]] = layer
        ok[i, : layer.shape[0]] = mask
    return shortest_path(start, q, ok, cost, neighbours, retry_dense)


def _relax(
    value: FloatArray,
    q_prev: FloatArray,
    q_next: FloatArray,
    cost: StepCost,
    neighbours: np.ndarray | NeighbourRanges | None,
    active: np.ndarray,
) -> tuple[FloatArray, np.ndarray]:
    """One Bellman step: the best predecessor of every state of the next pose and its value.

    Only the ``active`` (feasible) states of the next pose are computed; the others get ∞.
    """
    n_states = q_next.shape[0]
    best = np.full(n_states, np.inf)
    arg = np.zeros(n_states, dtype=np.intp)
    rows = np.flatnonzero(active)
    if COMPILED:
        # Every kind of predecessor list as slices index[lo[a]:hi[a]] of one array.
        n_prev = q_prev.shape[0]
        if isinstance(neighbours, NeighbourRanges):
            index, first, stop = neighbours.index, neighbours.lo, neighbours.hi
        elif neighbours is None:
            index = np.arange(n_prev)
            first, stop = np.zeros(n_states, np.intp), np.full(n_states, n_prev, np.intp)
        else:
            index = np.ascontiguousarray(neighbours, dtype=np.intp).ravel()
            first = np.arange(n_states, dtype=np.intp) * neighbours.shape[1]
            stop = first + neighbours.shape[1]
        relax_kernel(
            value,
            q_prev,
            q_next,
            rows,
            index,
            first,
            stop,
            cost.wraps,
            np.zeros(q_next.shape[1]) if cost.box is None else cost.box,
            cost.box is not None,
            NORM_CODES[cost.norm],
            best,
            arg,
            _NO_RADIUS,
            _NO_RADIUS,
            False,
        )
        return best, arg
    if isinstance(neighbours, NeighbourRanges):
        neighbours = neighbours.table()
    if neighbours is not None:
        # The sentinel S (value ∞) stands for missing neighbours.
        value_ext = np.append(value, np.inf)
        q_ext = np.concatenate([q_prev, q_prev[:1]], axis=0)
        table = neighbours[rows]
        total = value_ext[table] + cost.pairwise(q_next[rows], q_ext, table)
        pick = np.argmin(total, axis=1)
        picked = np.arange(rows.size)
        best[rows], arg[rows] = total[picked, pick], table[picked, pick]
        return best, arg
    block = max(1, _DENSE_BLOCK // max(1, q_prev.size))
    for lo in range(0, rows.size, block):
        chunk = rows[lo : lo + block]
        total = value[None, :] + cost.pairwise(q_next[chunk], q_prev)
        arg[chunk] = np.argmin(total, axis=1)
        best[chunk] = total[np.arange(chunk.size), arg[chunk]]
    return best, arg


@jit
def relax_kernel(
    value: FloatArray,
    q_prev: FloatArray,
    q_next: FloatArray,
    rows: np.ndarray,
    index: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    wraps: np.ndarray,
    box: FloatArray,
    has_box: bool,
    norm: int,
    best: FloatArray,
    arg: np.ndarray,
    radius_prev: FloatArray,
    radius_next: FloatArray,
    has_radius: bool,
) -> None:
    r""":func:`_relax` in scalar loops (numba): for each state a in ``rows``, the predecessor
    b in ``index[lo[a]:hi[a]]`` minimising ``value[b] + c(b, a)``, the first on ties as
    ``np.argmin`` over a table row; b = S (the sentinel) and an empty list count as ∞.

    :meth:`StepCost.pairwise` summed in the same order (joint by joint, wrapped differences
    :math:`d - 2\pi\,\mathrm{rint}(d / 2\pi)`), so the values are the NumPy path's bits.
    ``norm`` is 1, 2 or 0 (∞); ``best`` and ``arg`` receive the values and predecessors.

    With ``has_radius`` a state is a box, centre ``q`` and per-joint half-widths ``radius_prev``
    ``(S_prev, n)`` / ``radius_next`` ``(S, n)`` [rad], and each joint's term is the least
    motion between the two boxes, :math:`\max(0, |d| - r_b - r_a)` (the lower bound's graph,
    :mod:`redres.bounds.boxes`); the sampled search passes ``False`` and its bits are as before.
    """
    n_prev, n = q_prev.shape
    for i in range(rows.size):
        a = rows[i]
        chosen_total = np.inf
        chosen = n_prev
        for k in range(lo[a], hi[a]):
            b = index[k]
            if b == n_prev:
                total = np.inf
            else:
                step_cost = 0.0
                inside = True
                for j in range(n):
                    diff = q_next[a, j] - q_prev[b, j]
                    if wraps[j]:
                        diff = diff - TWO_PI * np.rint(diff / TWO_PI)
                    step = abs(diff)
                    if has_radius:
                        step = max(0.0, step - radius_prev[b, j] - radius_next[a, j])
                    if has_box:
                        inside = inside and step <= box[j]
                    if norm == 2:
                        step = step * step
                    step_cost = max(step_cost, step) if norm == 0 else step_cost + step
                if norm == 2:
                    step_cost = np.sqrt(step_cost)
                total = value[b] + (step_cost if inside else np.inf)
            if k == lo[a] or total < chosen_total:
                chosen_total, chosen = total, b
        best[a] = chosen_total
        arg[a] = chosen


def _trace(
    q: FloatArray, back: np.ndarray, last: int, count: int, cost: StepCost, start: FloatArray
) -> PathSolution:
    states = np.empty(count, dtype=np.intp)
    states[-1] = last
    for i in range(count - 1, 0, -1):
        states[i - 1] = back[i, states[i]]
    chosen = q[np.arange(count), states]
    previous = np.concatenate([start[None, :], chosen[:-1]], axis=0)
    return PathSolution(states, cost(chosen, previous))
