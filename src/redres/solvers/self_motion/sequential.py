r"""The exact sequential optimum: per pose, the global minimiser of the step cost.

At pose i the method solves

.. math::

    q_i = \arg\min_{q \in \mathcal{S}_i} \|q - q_{i-1}\|_p, \qquad
    \mathcal{S}_i = \{q : x(q) = x_{d,i},\; d_{kl}(q) \ge d_0,\; q_{lo} \le q \le q_{hi}\}

over the whole self-motion set :math:`\mathcal{S}_i` (both elbow branches, every value of the
redundant joints), with the task met exactly rather than within the tolerance.

* r = 1: the redundant joint is sampled on a grid of ``samples`` points over one turn centred on
  :math:`q_{i-1,1}` (or over its bounds), both branches evaluated in one vectorised call; the
  ``candidates`` best grid local minima are refined together by
  :func:`~redres.solvers.self_motion.zoom.zoom_minimize` to ``tolerance``. This is the global
  optimum up to the tolerance provided no basin of the cost is narrower than the grid spacing
  (a basin narrower than 2π/samples can be missed; the answer is never worse than the grid).
* r ≥ 2: ``random_samples`` seeded uniform samples of the redundant joints over their range (plus
  :math:`q_{i-1}`'s own values); the ``candidates`` best feasible ones are refined with
  Nelder-Mead (infeasible points cost ∞). The answer is never worse than the best sample and is
  a local optimum, but global optimality is not certified.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from redres.problem import StepProblem
from redres.robots.base import FloatArray
from redres.solvers.self_motion.closed_form import TWO_PI, SelfMotion
from redres.solvers.self_motion.options import SelfMotionOptions
from redres.solvers.self_motion.samples import PoseSampler, infeasible_outcome
from redres.solvers.self_motion.zoom import zoom_minimize
from redres.strategy import StepOutcome


def scan_grid(
    reference: float, lower: float, upper: float, samples: int
) -> tuple[FloatArray, bool]:
    """Grid of one redundant joint and whether it wraps round (a full turn).

    A full turn is ``reference + k·2π/samples`` for k = −⌊samples/2⌋..: it contains
    ``reference`` exactly. Bounds narrower than a turn give ``linspace(lower, upper)``.
    """
    if upper - lower >= TWO_PI:
        k = np.arange(samples) - samples // 2
        return np.asarray(reference + k * (TWO_PI / samples), dtype=np.float64), True
    return np.linspace(lower, upper, samples).astype(np.float64), False


def grid_local_minima(cost: FloatArray, periodic: bool, count: int) -> tuple[np.ndarray, ...]:
    """Indices ``(k, branch)`` of up to ``count`` best finite local minima of ``cost`` (M, 2)."""
    left = np.roll(cost, 1, axis=0)
    right = np.roll(cost, -1, axis=0)
    if not periodic:
        left[0] = np.inf
        right[-1] = np.inf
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
            step.problem,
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
        # Pruning bound: ||dq||_p >= |dq_1| for every p, so no configuration farther than the
        # best cost found from q_prev's own value can beat it. Scan a window first and the
        # whole range only if the window's best does not prove the window sufficient.
        evaluations = 0
        window = opts.window
        while True:
            near = grid[np.abs(grid - ref) <= window] if window < np.pi else grid
            samples = sampler.both_branches(near[:, None])
            evaluations += samples.cost.size
            best = float(np.min(samples.cost))
            if window >= np.pi or best <= window:
                break
            window = np.pi if not np.isfinite(best) else max(best, 2.0 * window)
        if not np.any(samples.feasible):
            return infeasible_outcome(sampler, samples, evaluations)
        k, branch = grid_local_minima(samples.cost, periodic and window >= np.pi, opts.candidates)

        def cost(x: FloatArray, rows: np.ndarray) -> FloatArray:
            return sampler.one_branch(x[..., None], branch[rows][:, None]).cost

        spacing = (hi - lo) / (opts.samples - 1) if not periodic else TWO_PI / opts.samples
        x, value, count, levels = zoom_minimize(
            cost, near[k], spacing, opts.tolerance, opts.zoom_points
        )
        pick = int(np.argmin(value))
        final = sampler.one_branch(x[pick : pick + 1, None], branch[pick : pick + 1])
        return StepOutcome(final.q[0], evaluations + count, levels)

    def _solve_random(self, sampler: PoseSampler) -> StepOutcome:
        opts = self.options
        r = self.motion.redundancy
        ref = sampler.reference[:r]
        lo = np.maximum(sampler.lower[:r], ref - np.pi)
        hi = np.minimum(sampler.upper[:r], ref + np.pi)
        params = self.rng.uniform(lo, hi, size=(opts.random_samples, r))
        params = np.vstack([np.clip(ref, lo, hi), params])
        samples = sampler.both_branches(params)
        evaluations = samples.cost.size
        if not np.any(samples.feasible):
            return infeasible_outcome(sampler, samples, evaluations)
        flat = samples.cost.ravel()
        order = np.argsort(flat, kind="stable")[: opts.candidates]
        order = order[np.isfinite(flat[order])]
        # Simplex edge: the typical sample spacing in r dimensions.
        edge = float(np.min(hi - lo)) / opts.random_samples ** (1.0 / r)
        # The best sample itself is the fallback: the refinement only ever improves on it.
        first = np.unravel_index(int(order[0]), samples.cost.shape)
        best_q, best_cost, iterations = samples.q[first], float(flat[order[0]]), 0
        for index in order:
            start, branch = params[index // 2], np.array(index % 2)

            def fun(s: FloatArray, branch: np.ndarray = branch) -> float:
                return float(sampler.one_branch(s, branch).cost)

            simplex = start + np.vstack([np.zeros(r), edge * np.eye(r)])
            found = minimize(
                fun,
                start,
                method="Nelder-Mead",
                options={"initial_simplex": simplex, "xatol": opts.tolerance, "fatol": 1e-14},
            )
            evaluations += int(found.nfev)
            iterations += int(found.nit)
            candidate = sampler.one_branch(found.x, branch)
            if bool(candidate.feasible) and float(candidate.cost) < best_cost:
                best_q, best_cost = candidate.q, float(candidate.cost)
        return StepOutcome(best_q, evaluations, iterations)
