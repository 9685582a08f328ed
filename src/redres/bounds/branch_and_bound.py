r"""Interval branch-and-bound over the redundant coordinates: the bound, refined until the gap.

Each pose's feasible set is covered by cells (an elbow branch × a box of the r redundant
coordinates; :mod:`~redres.bounds.planar` encloses a cell's joints). The shortest path over
the layers of enclosures (:mod:`~redres.bounds.boxes`) is a lower bound :math:`L`. Then, with
an upper bound U (a feasible total, the global method's) and a threshold :math:`T \le U`:

* a cell whose best path through it costs at least T is dropped: every trajectory through it
  costs at least T, so after dropping, :math:`\min(T, L)` is still a bound of every trajectory;
* other cells are halved along their widest coordinate (each layer's share of a round's
  splits, its cells on the cheapest paths), which can only shrink the enclosures, so the next
  L is at least as good;

until :math:`(U - \min(T, L)) / U` meets the target gap, the work or the time budget ends, or
the cells reach their cap. The work budget counts box-to-box distances (the dense passes over
them take most of the time), so it stops at the same round, with the same bound, on every
machine. Each round's :math:`\min(T, L)` is a bound, so the best of them is reported.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from redres.bounds.boxes import Layer, box_paths
from redres.bounds.planar import Enclosure
from redres.core.robot import FloatArray

SPLITS_PER_LAYER = 36
"""Default cells halved per round and layer (at least 256 a round): a round's work grows with
the layers, so its splits do too, and a long path's layers are refined as fast as a short
one's (paper-circle's 7 layers: 256 a round)."""

CELLS_PER_LAYER = 30_000
"""Default cap of live cells per layer (at least 200,000 in all): the cap bounds the memory,
and a long path's layers may hold as many cells as a short one's."""

Encloser = Callable[[int, np.ndarray, FloatArray, FloatArray], Enclosure]
"""``enclose(i, branch, lo, hi)``: the joints' enclosure of cells ``(K,)``, ``(K, d)``,
``(K, d)`` of layer i (0-based); a cell's d coordinates are the redundant ones, then any
the tolerance adds."""


@dataclass
class Cells:
    """The live cells of one pose: branch ``(K,)``, coordinate boxes lo, hi ``(K, d)``."""

    branch: np.ndarray
    lo: FloatArray
    hi: FloatArray

    def take(self, keep: np.ndarray) -> Cells:
        return Cells(self.branch[keep], self.lo[keep], self.hi[keep])

    def halve(self, which: np.ndarray, scale: FloatArray) -> Cells:
        """Cells ``which`` halved along their widest coordinate (widths times ``scale``,
        which puts coordinates of different units on one footing); the others unchanged."""
        keep = self.take(~which)
        split = self.take(which)
        axis = np.argmax((split.hi - split.lo) * scale, axis=1)
        rows = np.arange(axis.size)
        middle = 0.5 * (split.lo[rows, axis] + split.hi[rows, axis])
        left_hi, right_lo = split.hi.copy(), split.lo.copy()
        left_hi[rows, axis] = middle
        right_lo[rows, axis] = middle
        return Cells(
            np.concatenate([keep.branch, split.branch, split.branch]),
            np.concatenate([keep.lo, split.lo, right_lo]),
            np.concatenate([keep.hi, left_hi, split.hi]),
        )

    @property
    def size(self) -> int:
        return int(self.branch.size)


@dataclass(frozen=True)
class Refinement:
    """The outcome of :func:`refine_bound`.

    Attributes:
        bound: the best proven bound [rad] (``-inf`` if none was found).
        rounds: rounds run.
        cells: live cells summed over the poses at the end.
        stopped: ``"gap met"``, ``"work budget"``, ``"time budget"``, ``"cell cap"`` or
            ``"no feasible cell"``.
        history: the bound after each round [rad].
        seconds: time taken [s].
        work: box-to-box distances evaluated.
    """

    bound: float
    rounds: int
    cells: int
    stopped: str
    history: tuple[float, ...]
    seconds: float
    work: int


def initial_cells(ranges: list[FloatArray], counts: np.ndarray, branches: int = 2) -> list[Cells]:
    """Per pose, every branch × a grid of ``counts[k]`` cells along coordinate k of that
    pose's ``ranges`` ``(d, 2)`` (each coordinate's whole range: the cells cover it)."""
    index = np.stack(np.meshgrid(*[np.arange(c) for c in counts], indexing="ij"), -1)
    index = index.reshape(-1, len(counts))
    out = []
    for box in ranges:
        # The last edge is the range's end exactly, so the cells cover it with no gap.
        edges = [np.linspace(lo, hi, c + 1) for (lo, hi), c in zip(box, counts, strict=True)]
        lo = np.stack([edges[k][index[:, k]] for k in range(len(counts))], axis=1)
        hi = np.stack([edges[k][index[:, k] + 1] for k in range(len(counts))], axis=1)
        branch = np.repeat(np.arange(branches), lo.shape[0])
        out.append(Cells(branch, np.tile(lo, (branches, 1)), np.tile(hi, (branches, 1))))
    return out


def _smallest(values: FloatArray, k: int) -> float:
    """The k-th smallest of ``values`` (∞ if there are at most k)."""
    return float(np.partition(values, k - 1)[k - 1]) if values.size > k else np.inf


def refine_bound(
    start: FloatArray,
    cells: list[Cells],
    enclose: Encloser,
    wraps: np.ndarray,
    upper: float,
    gap: float,
    budget_s: float,
    max_cells: int | None = None,
    splits: int | None = None,
    threshold: float | None = None,
    scale: FloatArray | None = None,
    max_work: float = np.inf,
) -> Refinement:
    """Branch-and-bound rounds (module docstring) from the cover ``cells``.

    Args:
        start: ``(n,)`` the initial joints [rad].
        cells: per pose, cells covering its whole feasible set (changed in place).
        enclose: the joints' enclosure of cells.
        wraps: ``(n,)`` joints that wrap round.
        upper: U, a feasible total [rad] (the gap is measured against it).
        gap: the target (U − bound) / U.
        budget_s: time budget [s]; a round started is finished.
        max_cells: most live cells over all poses; the refinement stops there (default
            :data:`CELLS_PER_LAYER` per layer, at least 200,000).
        splits: most cells halved per round (default :data:`SPLITS_PER_LAYER` per layer, at
            least 256), an equal share in each layer: its cells on the cheapest paths, which
            hold the bound down; halving every live cell would spend the time on cells far
            above the bound.
        threshold: T of the module docstring (default U).
        scale: ``(d,)`` weights of the coordinates' widths when choosing the one to halve
            (default 1 each).
        max_work: work budget, box-to-box distances (module docstring); a round started is
            finished.
    """
    clock = time.perf_counter()
    if max_cells is None:
        max_cells = max(200_000, CELLS_PER_LAYER * len(cells))
    cut = upper if threshold is None else min(threshold, upper)
    best = -np.inf
    history: list[float] = []
    rounds = 0
    work = 0
    stopped = "time budget"
    while True:
        layers: list[Layer] = []
        for i, pose_cells in enumerate(cells):
            box = enclose(i, pose_cells.branch, pose_cells.lo, pose_cells.hi)
            cells[i] = pose_cells = pose_cells.take(box.possible)
            phase = None if box.phase is None else box.phase[box.possible]
            layers.append(Layer(box.centre[box.possible], box.radius[box.possible], phase))
        paths = box_paths(start, layers, wraps)
        sizes = np.array([1] + [layer.centre.shape[0] for layer in layers], dtype=np.int64)
        work += int(sizes[0] * sizes[1] + 2 * np.sum(sizes[1:-1] * sizes[2:]))  # both passes
        rounds += 1
        if not np.isfinite(paths.bound) and paths.path.size == 0:
            # Some pose has no possible cell: no trajectory exists, every total is a bound.
            best = max(best, cut)
            history.append(best)
            stopped = "no feasible cell"
            break
        best = max(best, min(cut, paths.bound))
        history.append(best)
        if upper - best <= gap * upper:
            stopped = "gap met"
            break
        if work >= max_work:
            stopped = "work budget"
            break
        if time.perf_counter() - clock >= budget_s:
            break
        alive = [through < cut for through in paths.through]
        cells[:] = [c.take(keep) for c, keep in zip(cells, alive, strict=True)]
        through = [t[keep] for t, keep in zip(paths.through, alive, strict=True)]
        total = sum(c.size for c in cells)
        if total == 0:
            best = max(best, cut)
            history[-1] = best
            stopped = "gap met" if upper - best <= gap * upper else "no feasible cell"
            break
        per_round = max(256, SPLITS_PER_LAYER * len(cells)) if splits is None else splits
        room = min(max_cells - total, per_round)
        if room <= 0:
            stopped = "cell cap"
            break
        # Halve each layer's cells on the cheapest paths first: they hold the bound down. A
        # share per layer, not the cheapest over all layers: on a long path those crowd into
        # a few layers (the first, from the one initial point), whose halving raises the
        # bound little (paper-circle run four times, 1.3e9 distances: 48.5 rad against 46.4).
        quota = max(1, room // len(cells))
        weights = np.ones(cells[0].lo.shape[1]) if scale is None else scale
        cells[:] = [
            c.halve(t <= _smallest(t, quota), weights) for c, t in zip(cells, through, strict=True)
        ]
    return Refinement(
        float(best),
        rounds,
        sum(c.size for c in cells),
        stopped,
        tuple(history),
        time.perf_counter() - clock,
        work,
    )
