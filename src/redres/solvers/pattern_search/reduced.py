r"""Reduced direct search: pattern search over the redundant joints only (planar arms).

A planar arm of n joints following a pose (x, y, φ) has r = n − 3 redundant degrees of
freedom. Taking the first r joints as the variables, the last three follow in closed form (the
wrist point, the two elbow branches of the remaining two-link subchain, and
:math:`q_n = \varphi - \sum_{j<n} q_j`; see ``planar_kernel._complete``),
so the task is met exactly and the search dimension drops from n to r (from 4 to 1 on
``paper-circle``). Each pose is searched on both elbow branches from the previous pose's
joints, with the same augmented Lagrangian pattern search as ``pattern_search``; the cheaper
feasible branch wins (the other branch is skipped when the joint motion needed just to reach
it exceeds the best step found, a bound that never excludes the optimum). The constraints
are the clearance, the reach of the subchain (:math:`|\cos\theta| \le 1`) and, when
``use_step_box`` is set, the per-step box on the three completed joints (the box on the first
r joints is a bound).

Like ``self_motion``, the per-step box is not imposed by default: with exact tracking it is
what separates the sequential optimum without the box from the one with it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from redres.core.angles import wrap_to_pi
from redres.core.problem import Problem, StepProblem
from redres.errors import UnsupportedRobotError
from redres.extras import FAST
from redres.methods.registry import Method, register, sequential_method, when_asked
from redres.methods.sequential import StepOutcome
from redres.planar.robot import PlanarRobot
from redres.solvers.pattern_search.options import PatternSearchOptions


@dataclass(frozen=True)
class ReducedPatternSearchOptions(PatternSearchOptions):
    """:class:`PatternSearchOptions` plus ``use_step_box``.

    Attributes:
        use_step_box: impose the scenario's per-step box ``q_prev ± step_bounds`` (default
            off, as for the other exact-tracking methods).
    """

    use_step_box: bool = False


@dataclass
class ReducedStepSolver:
    """Solves a step over the first n − 3 joints, both elbow branches."""

    options: ReducedPatternSearchOptions = field(default_factory=ReducedPatternSearchOptions)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))

    def solve_step(self, step: StepProblem) -> StepOutcome:
        # Imported here: numba and the kernel load only for the methods that use them.
        from redres.solvers.pattern_search import kernel as k
        from redres.solvers.pattern_search.kernel_driver import kernel_minimize, pack_step

        r = step.problem.n_joints - 3
        lower, upper = step.lower[:r], step.upper[:r]
        best_q, best_f, evaluations, iterations = step.q_prev, np.inf, 0, 0
        messages = []
        # The previous pose's elbow branch first: ties keep the arm on it.
        elbow = float(wrap_to_pi(step.q_prev[r + 1]))
        current = 1 if elbow >= 0 else -1
        # Reaching the other branch moves joint n-1 at least to 0 or to ±π, whichever is
        # nearer: when that alone costs more than the best step found, skip the search.
        switch_bound = min(abs(elbow), np.pi - abs(elbow))
        for branch in (current, -current):
            if branch != current and switch_bound > best_f:
                continue
            data_f, data_i = pack_step(
                step, reduced=True, branch=branch, use_box=self.options.use_step_box
            )
            result = kernel_minimize(
                data_f, data_i, step.q_prev[:r].copy(), lower, upper, self.options, self.rng
            )
            evaluations += result.evaluations
            iterations += result.iterations
            if result.feasible and result.fx < best_f:
                best_q, best_f = k.configuration(result.x, data_f, data_i), result.fx
            elif not result.feasible:
                messages.append(f"branch {branch:+d}: no feasible point ({result.reason})")
        message = "" if np.isfinite(best_f) else "; ".join(messages)
        return StepOutcome(best_q, evaluations, iterations, message)


def _reduced_solver(
    problem: Problem, options: ReducedPatternSearchOptions, rng: np.random.Generator
) -> ReducedStepSolver:
    """The step solver, for a planar arm of at least 4 joints only."""
    if not isinstance(problem.robot, PlanarRobot) or problem.n_joints < 4:
        raise UnsupportedRobotError(
            "reduced_pattern_search completes the last three joints in closed form: it needs "
            f"a planar arm of at least 4 joints (got {type(problem.robot).__name__} with "
            f"{problem.n_joints} joints)"
        )
    return ReducedStepSolver(options, rng)


register(
    Method(
        "reduced_pattern_search",
        ReducedPatternSearchOptions,
        sequential_method("reduced_pattern_search", _reduced_solver),
        "pattern search over the n-3 redundant joints, the rest in closed form (exact task)",
        extras=(FAST,),
        step_box=when_asked,
    )
)
