r"""The exact sequential optimum: per pose, the global minimiser of the step cost.

At pose i the method solves

.. math::

    q_i = \arg\min_{q \in \mathcal{S}_i} \|q - q_{i-1}\|_p, \qquad
    \mathcal{S}_i = \{q : x(q) = x_{d,i},\; d_{kl}(q) \ge d_0,\; q_{lo} \le q \le q_{hi}\}

over the whole self-motion set :math:`\mathcal{S}_i` (both elbow branches, every value of the
redundant joints), with the task met exactly rather than within the tolerance.

* r = 1: the redundant joint is sampled on a grid of ``samples`` points over one turn centred on
  :math:`q_{i-1,1}` (or over its bounds), both branches evaluated in one vectorised call. Since
  :math:`\|\Delta q\|_p \ge |\Delta q_1|`, nothing farther than the best cost c found can beat
  it, so the scan starts on ±``window`` and widens only until c ≤ window: the same answer as
  scanning the whole turn, for a fraction of the samples. The ``candidates`` best grid local
  minima are refined together by
  :func:`~redres.solvers.self_motion.zoom.zoom_minimize` to ``tolerance``. This is the global
  optimum up to the tolerance provided no basin of the cost is narrower than the grid spacing
  (a basin narrower than 2π/samples can be missed; the answer is never worse than the grid).
* r ≥ 2: ``random_samples`` seeded uniform samples of the redundant joints (plus
  :math:`q_{i-1}`'s own values) in a box around :math:`q_{i-1}` that the same pruning bound
  proves sufficient (:math:`|\Delta q_j| \le \|\Delta q\|_p`: the box is widened until its
  half-width exceeds the best cost found, up to a whole turn); the ``candidates`` best are
  refined by :func:`~redres.solvers.self_motion.vertex.vertex_descent` (1-norm: Gauss-Newton
  through the vertices where joints stop, vectorised) or Nelder-Mead (other norms; scipy,
  infeasible points cost ∞, at most ``max_evaluations`` each). The answer is never worse than
  the best sample, but with r dimensions sampled randomly a narrow basin can be missed and a
  local method can stop short at a constraint boundary: global optimality is not certified.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from redres.core.angles import TWO_PI
from redres.core.problem import StepProblem
from redres.core.robot import FloatArray
from redres.methods.sequential import StepOutcome
from redres.planar.problem import PlanarProblem
from redres.planar.self_motion import SelfMotion
from redres.solvers.self_motion.options import SelfMotionOptions
from redres.solvers.self_motion.samples import PoseSampler, infeasible_outcome
from redres.solvers.self_motion.vertex import vertex_descent


def scan_grid(
    reference: float, lower: float, upper: float, samples: int
) -> tuple[FloatArray, bool]:
    """Grid of one redundant joint and whether it wraps round (a full turn).

    A full turn is ``reference + k·2π/samples`` for k = −⌊samples/2⌋..: it contains
    ``reference`` exactly. Bounds narrower than a turn give ``linspace(lower, upper)``.
    """
    if upper - lower >= TWO_PI:
        return reference + _turn_offsets(samples), True
    return np.linspace(lower, upper, samples).astype(np.float64), False


@functools.lru_cache(maxsize=8)
def _turn_offsets(samples: int) -> FloatArray:
    """``k·2π/samples`` for k = −⌊samples/2⌋.. [rad], the same for every pose (read-only)."""
    k = np.arange(samples) - samples // 2
    offsets = np.asarray(k * (TWO_PI / samples), dtype=np.float64)
    offsets.flags.writeable = False
    return offsets


def grid_local_minima(cost: FloatArray, periodic: bool, count: int) -> tuple[np.ndarray, ...]:
    """Indices ``(k, branch)`` of up to ``count`` best finite local minima of ``cost`` (M, 2)."""
    # Each point's neighbours along the grid (wrapping round if periodic, else ∞ off the ends).
    left, right = np.empty_like(cost), np.empty_like(cost)
    left[1:], right[:-1] = cost[:-1], cost[1:]
    left[0], right[-1] = (cost[-1], cost[0]) if periodic else (np.inf, np.inf)
    is_min = np.isfinite(cost) & (cost <= left) & (cost <= right)
    k, branch = np.nonzero(is_min)
    order = np.argsort(cost[k, branch], kind="stable")[:count]
    return k[order], branch[order]


@dataclass
class SelfMotionStepSolver:
    """Solves a step problem globally over the pose's self-motion (module docstring)."""

    motion: SelfMotion
    options: SelfMotionOptions = field(default_factory=SelfMotionOptions)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))

    def solve_step(self, step: StepProblem) -> StepOutcome:
        sampler = PoseSampler(
            self.motion,
            cast(PlanarProblem, step.problem),  # the method is registered for planar arms
            step.target,
            step.q_prev,
            step.lower,
            step.upper,
            self.options.tie_break,
        )
        if self.motion.redundancy == 1:
            return self._solve_scalar(sampler)
        return self._solve_random(sampler)

    def _solve_scalar(self, sampler: PoseSampler) -> StepOutcome:
        opts = self.options
        ref = float(sampler.reference[0])
        lo = max(float(sampler.lower[0]), ref - np.pi)
        hi = min(float(sampler.upper[0]), ref + np.pi)
        grid, periodic = scan_grid(ref, lo, hi, opts.samples)
        spacing = (hi - lo) / (opts.samples - 1) if not periodic else TWO_PI / opts.samples
        compiled = sampler.scan_and_zoom(
            grid, opts.window, periodic, opts.candidates, spacing, opts.tolerance, opts.zoom_points
        )
        if compiled is not None and compiled[0] is not None:  # the same steps, in one call
            return StepOutcome(compiled[0], compiled[1], compiled[2])
        # Pruning bound: ||dq||_p >= |dq_1| for every p, so no configuration farther than the
        # best cost found from q_prev's own value can beat it. Scan a window first and the
        # whole range only if the window's best does not prove the window sufficient.
        evaluations = 0
        window = opts.window
        while True:
            near = grid[np.abs(grid - ref) <= window] if window < np.pi else grid
            samples = sampler.both_branches(near[:, None])
            evaluations += samples.cost.size
            best = float(samples.cost.min())
            if window >= np.pi or best <= window:
                break
            window = np.pi if not np.isfinite(best) else max(best, 2.0 * window)
        if not samples.feasible.any():
            return infeasible_outcome(sampler, samples, evaluations)
        k, branch = grid_local_minima(samples.cost, periodic and window >= np.pi, opts.candidates)
        _, value, q, count, levels = sampler.zoom(
            near[k],
            samples.cost[k, branch],
            samples.q[k, branch],
            branch,
            spacing,
            opts.tolerance,
            opts.zoom_points,
        )
        return StepOutcome(q[int(np.argmin(value))], evaluations + count, levels)

    def _solve_random(self, sampler: PoseSampler) -> StepOutcome:
        opts = self.options
        r = self.motion.redundancy
        ref = sampler.reference[:r]
        # The same pruning bound as for r = 1, per parameter joint: |dq_j| <= ||dq||_p, so a
        # box of half-width c around q_prev's parameters holds everything that can beat c.
        window, evaluations = opts.window, 0
        while True:
            half = min(window, np.pi)
            lo = np.maximum(sampler.lower[:r], ref - half)
            hi = np.minimum(sampler.upper[:r], ref + half)
            params = np.vstack([np.clip(ref, lo, hi), self._scattered(ref, lo, hi, half)])
            samples = sampler.both_branches(params)
            evaluations += samples.cost.size
            best = float(samples.cost.min())
            if window >= np.pi or best <= window:
                break
            window = max(best, 2.0 * window) if np.isfinite(best) else 2.0 * window
        if not np.any(samples.feasible):
            return infeasible_outcome(sampler, samples, evaluations)
        flat = samples.cost.ravel()
        order = np.argsort(flat, kind="stable")[: opts.candidates]
        order = order[np.isfinite(flat[order])]
        branch = order % 2
        if sampler.problem.norm == 1:
            return self._vertex(sampler, params[order // 2], branch, evaluations)
        # Nelder-Mead for the other norms (scalar calls, so slower).
        edge = float(np.max(hi - lo)) / opts.random_samples ** (1.0 / r)
        first = np.unravel_index(int(order[0]), samples.cost.shape)
        best_q, best_cost, iterations = samples.q[first], float(flat[order[0]]), 0
        from scipy.optimize import minimize  # only here: scipy.optimize is slow to import

        for index in order:
            start, side = params[index // 2], np.array(index % 2)

            def fun(s: FloatArray, side: np.ndarray = side) -> float:
                return float(sampler.one_branch(s, side).cost)

            found = minimize(
                fun,
                start,
                method="Nelder-Mead",
                options={
                    "initial_simplex": start + np.vstack([np.zeros(r), edge * np.eye(r)]),
                    "xatol": opts.tolerance,
                    "fatol": 1e-12,
                    "maxfev": opts.max_evaluations,
                },
            )
            evaluations += int(found.nfev)
            iterations += int(found.nit)
            candidate = sampler.one_branch(found.x, side)
            if bool(candidate.feasible) and float(candidate.cost) < best_cost:
                best_q, best_cost = candidate.q, float(candidate.cost)
        return StepOutcome(best_q, evaluations, iterations)

    def _scattered(
        self, ref: FloatArray, lo: FloatArray, hi: FloatArray, half: float
    ) -> FloatArray:
        """Seeded samples of the box, half uniform and half at log-uniform distances from
        ``ref`` (1 to 1/1000 of the half-width): optimal steps are mostly small, and a feasible
        sliver of the self-motion near q_prev is easily missed by uniform samples in r ≥ 2
        dimensions."""
        count, r = self.options.random_samples, ref.size
        uniform = self.rng.uniform(lo, hi, size=(count - count // 2, r))
        scale = half * 10.0 ** (-3.0 * self.rng.random((count // 2, 1)))
        near = ref + scale * self.rng.uniform(-1.0, 1.0, size=(count // 2, r))
        return np.vstack([uniform, np.clip(near, lo, hi)])

    def _vertex(
        self, sampler: PoseSampler, starts: FloatArray, branch: np.ndarray, evaluations: int
    ) -> StepOutcome:
        def evaluate(x: FloatArray, rows: np.ndarray) -> tuple[FloatArray, FloatArray]:
            samples = sampler.one_branch(x, branch[rows][:, None])
            return samples.q, samples.cost

        x, value, count, iterations = vertex_descent(
            evaluate, sampler.reference, starts, self.options.tolerance
        )
        pick = int(np.argmin(value))
        final = sampler.one_branch(x[pick : pick + 1], branch[pick : pick + 1])
        return StepOutcome(final.q[0], evaluations + count, iterations)
