r"""Bridging the poses a shared grid cannot pass: finer samples where a transition fails.

The grid of :mod:`~redres.solvers.global_path.spatial` samples every pose's redundant
coordinates s at one spacing h. Along a branch the other joints are functions
:math:`q_k(s)` of the pose and s; where they change fast with s (near a singularity) or the
pose change at fixed s alone needs a step beyond the limit, the set of coordinates reachable
within the step box :math:`|q_i - q_{i-1}| \le b` narrows from pose to pose, and once it is
narrower than h the grid holds no node inside it: the search stops although a path exists.

Here the search runs as a forward reachability sweep over the feasible nodes,

.. math::

    R_1 = \{a : |q_{1,a} - q_0| \le b\},\qquad
    R_i = \{a : \exists\, c \in R_{i-1},\ |q_{i,a} - q_{i-1,c}| \le b\}

(differences wrapped where the joint wraps), and where :math:`R_i` is empty, the poses
``i - w + 1 .. i`` of a window are sampled again at spacing h/f over the coordinates of the
reachable nodes of poses ``i - w .. i - 1`` widened by ``MARGIN`` spacings, every branch,
feasible nodes only; the window's sets are swept again. Windows and factors grow along
:data:`SCHEDULE` (within :data:`MAX_POINTS` and :data:`BUDGET`) until :math:`R_i` is
reached or the schedule ends; then pose i is reported unreachable with what was tried (a
pose beyond the arm's reach ball at once: no coordinate value reaches it). Nodes are only
ever added, so every path of the grid is still a path; the least-cost path over all nodes
is :func:`~.graph.layered_path`'s.

Every coordinate value is a fixed function of the grid, the window and the factor, swept
in pose order: the same input gives the same nodes and the same bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from redres.core.robot import FloatArray
from redres.solvers.global_path.graph import StepCost, layered_path
from redres.spatial.problem import SpatialProblem
from redres.spatial.self_motion_param import SelfMotion, grid_points

SCHEDULE: tuple[tuple[int, int], ...] = tuple((w, f) for w in (2, 8, 32, 128) for f in (4, 16, 64))
"""(window in poses, spacing divisor) tried in turn at a pose no node reaches."""
MARGIN = 2.0
"""Coarse spacings added on each side of the reachable coordinates' range."""
MAX_POINTS = 2048
"""Most coordinate samples of one pose in one attempt (a finer attempt over a wider range is
skipped)."""
BUDGET = 1.0
"""Most samples spent at one pose no node reaches, in grid samplings of the whole path (G·N):
a bridge never costs more than this many times the grid (the numeric IK's samples are slow)."""


@dataclass
class Nodes:
    """Per pose: feasible configurations ``(S_i, n)`` [rad] and their coordinates
    ``(S_i, r)``; the coordinate samples taken, the grid's (every pose) and each pose's own
    (keys rounded to 1e-9 rad)."""

    q: list[FloatArray]
    s: list[FloatArray]
    grid: frozenset[tuple[float, ...]]
    sampled: list[set[tuple[float, ...]]]


@dataclass(frozen=True)
class Found:
    """What the sweep found.

    Attributes:
        bridges: 1-based poses no grid node reached that finer samples bridged.
        widest: the widest window [poses] and the largest spacing divisor a bridge needed.
        added: nodes added in all.
        unreachable_pose: 1-based pose nothing tried reaches, or ``None``.
        tried: what was tried there, empty when every pose is reached.
    """

    bridges: tuple[int, ...] = ()
    widest: tuple[int, int] = (0, 0)
    added: int = 0
    unreachable_pose: int | None = None
    tried: str = ""

    def summary(self) -> dict[str, object]:
        """For ``Result.info``."""
        return {
            "bridged_poses": list(self.bridges),
            "widest_window_poses": self.widest[0],
            "largest_divisor": self.widest[1],
            "nodes_added": self.added,
            "unreachable_pose": self.unreachable_pose,
            "tried": self.tried,
        }


@dataclass(frozen=True)
class Bridged:
    """The least-cost path over the grid's and the bridges' nodes, or how far one exists.

    Attributes:
        configs: ``(m, n)`` chosen configuration per pose 1..m [rad].
        coords: ``(m, r)`` their coordinates.
        reached: m (N when every pose is reached).
        found: what the sweep found.
    """

    configs: FloatArray
    coords: FloatArray
    reached: int
    found: Found


def feasible_nodes(
    states: list[FloatArray], masks: list[np.ndarray], grid: FloatArray, branches: int
) -> Nodes:
    """The feasible states of padded layers ``(G·K, n)`` as :class:`Nodes` (grid order)."""
    qs, ss = [], []
    for layer, mask in zip(states, masks, strict=True):
        keep = np.flatnonzero(mask)
        qs.append(layer[keep])
        ss.append(grid[keep // branches])
    keys = frozenset(_key(row) for row in grid)
    return Nodes(qs, ss, keys, [set() for _ in states])


def bridge_path(
    problem: SpatialProblem,
    motion: SelfMotion,
    nodes: Nodes,
    spacing: FloatArray,
    cost: StepCost,
    q0: FloatArray,
    anchor: FloatArray,
    reference: FloatArray,
) -> Bridged:
    """The sweep of the module docstring, then the shortest path over every node.

    Args:
        nodes: the grid's feasible nodes (extended in place).
        spacing: ``(r,)`` the grid's spacing per coordinate [rad].
        anchor: ``(r,)`` coordinates of ``q0`` (the range of a window that starts at pose 1).
        reference: configuration the joints' representatives are taken nearest (the grid's).
    """
    n_poses = problem.n_poses
    reach: list[np.ndarray] = [np.zeros(0, bool)] * n_poses
    bridges: list[int] = []
    widest = (0, 0)
    added = 0
    i = 0
    while i < n_poses:
        reach[i] = _reachable(nodes, reach, i, cost, q0)
        if reach[i].any():
            i += 1
            continue
        shortfall = problem.reach_shortfall(problem.targets[i])
        if shortfall > 0.0 or spacing.size == 0:  # nothing finer to sample
            tried = (
                f"none: the pose lies {shortfall:.4g} m beyond the arm's reach"
                if shortfall > 0.0
                else "none: no redundant coordinate"
            )
            found = Found(tuple(bridges), widest, added, i + 1, tried)
            return _shortest(nodes, reach, i, cost, q0, found)
        tried = f"none within {MAX_POINTS} samples a pose and the budget"
        attempted = (0, 0)  # widest window, largest divisor tried
        spent, budget = 0, BUDGET * len(nodes.grid) * n_poses
        for window, factor in SCHEDULE:
            first = max(0, i - window + 1)
            h = spacing / factor
            lo, hi = _range(nodes, reach, first, i, anchor, spacing)
            counts = np.floor((hi - lo) / h + 1e-9).astype(int) + 1
            points = int(np.prod(counts))
            if points > MAX_POINTS or spent + points * (i + 1 - first) > budget:
                continue
            spent += points * (i + 1 - first)
            attempted = (max(attempted[0], window), max(attempted[1], factor))
            finest = _degrees(spacing / attempted[1])
            tried = f"windows up to {attempted[0]} poses, spacings down to {finest} deg"
            axes = [a + hc * np.arange(c) for a, hc, c in zip(lo, h, counts, strict=True)]
            fine = grid_points(axes)
            for j in range(first, i + 1):
                added += _add(problem, motion, nodes, j, fine, reference)
                reach[j] = _reachable(nodes, reach, j, cost, q0)
            if reach[i].any():
                bridges.append(i + 1)
                widest = (max(widest[0], window), max(widest[1], factor))
                break
        else:
            found = Found(tuple(bridges), widest, added, i + 1, tried)
            return _shortest(nodes, reach, i, cost, q0, found)
        i += 1
    return _shortest(nodes, reach, n_poses, cost, q0, Found(tuple(bridges), widest, added))


def _key(row: FloatArray) -> tuple[float, ...]:
    return tuple(round(float(v), 9) for v in row)


def _degrees(h: FloatArray) -> str:
    values = [f"{math.degrees(float(v)):.4g}" for v in h]
    return values[0] if len(values) == 1 else "[" + ", ".join(values) + "]"


def _reachable(
    nodes: Nodes, reach: list[np.ndarray], i: int, cost: StepCost, q0: FloatArray
) -> np.ndarray:
    """Which nodes of pose i (0-based) a reachable node of pose i − 1 (or q0) reaches."""
    layer = nodes.q[i]
    previous = q0[None, :] if i == 0 else nodes.q[i - 1][reach[i - 1]]
    if layer.shape[0] == 0 or previous.shape[0] == 0:
        return np.zeros(layer.shape[0], bool)
    costs = cost.pairwise(layer, previous)
    return np.asarray(np.isfinite(costs).any(axis=1))


def _range(
    nodes: Nodes,
    reach: list[np.ndarray],
    first: int,
    i: int,
    anchor: FloatArray,
    spacing: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Per coordinate, the range of the reachable nodes of poses ``first − 1 .. i − 1``
    (``anchor`` for pose 0), widened by :data:`MARGIN` spacings."""
    parts = [anchor[None, :]] if first == 0 else []
    parts += [nodes.s[j][reach[j]] for j in range(max(first - 1, 0), i)]
    values = np.vstack(parts)
    return values.min(axis=0) - MARGIN * spacing, values.max(axis=0) + MARGIN * spacing


def _add(
    problem: SpatialProblem,
    motion: SelfMotion,
    nodes: Nodes,
    j: int,
    fine: FloatArray,
    reference: FloatArray,
) -> int:
    """Samples ``fine`` ``(P, r)`` of pose j not taken before, their feasible branches
    appended to its nodes; returns how many were added."""
    taken = nodes.sampled[j]
    fresh = [row for row in fine if _key(row) not in taken and _key(row) not in nodes.grid]
    if not fresh:
        return 0
    s = np.array(fresh)
    nodes.sampled[j].update(_key(row) for row in s)
    states = motion.states(problem.targets[j], s, reference)
    rows, cols = np.nonzero(states.feasible)
    nodes.q[j] = np.vstack([nodes.q[j], states.q[rows, cols]])
    nodes.s[j] = np.vstack([nodes.s[j], s[rows]])
    return int(rows.size)


def _shortest(
    nodes: Nodes, reach: list[np.ndarray], count: int, cost: StepCost, q0: FloatArray, found: Found
) -> Bridged:
    """The least-cost path over the reachable nodes of the first ``count`` poses (the others
    are on no path)."""
    n = q0.size
    r = nodes.s[0].shape[1] if nodes.s else 0
    if count == 0:
        return Bridged(np.zeros((0, n)), np.zeros((0, r)), 0, found)
    layers = [nodes.q[i][reach[i]] for i in range(count)]
    coords = [nodes.s[i][reach[i]] for i in range(count)]
    path = layered_path(q0, layers, [np.ones(len(x), bool) for x in layers], cost)
    m = len(path.states)  # r may be 0 (a six-joint arm): rows counted, not inferred
    configs = np.array([layers[i][a] for i, a in enumerate(path.states)]).reshape(m, n)
    chosen = np.array([coords[i][a] for i, a in enumerate(path.states)]).reshape(m, r)
    return Bridged(configs, chosen, m, found)
