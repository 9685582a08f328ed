r"""``genetic``: a genetic algorithm per pose (pymoo), as in the authors' earlier work.

The paper's ref. [7] minimised each step cost with a GA before the authors turned to direct
search, arguing that a GA neither guarantees convergence nor a predictable run time. This
baseline lets that be measured: at pose i a real-coded GA (pymoo's ``GA``: tournament
selection, simulated binary crossover and polynomial mutation, Deb & Agrawal 1995) minimises
the same :meth:`StepProblem.objective` under the same :meth:`StepProblem.constraints`
(``c ≤ 0``, pymoo's convention too). Constraints are handled by pymoo's feasibility rules
(Deb 2000): a feasible individual beats an infeasible one, two infeasible ones compare by total
violation, two feasible ones by cost; no penalty weight is involved.

Search box: the step box :math:`q_{i-1} \pm \Delta\theta` intersected with the joint limits
(``StepProblem.lower/upper``); where a side is unbounded (a scenario without ``step_bounds``),
:math:`q_{i-1} \pm` ``fallback_half_width_deg`` is used. The initial population is drawn
uniformly in the box with a ``numpy.random.Generator`` and, with ``include_previous``, holds
:math:`q_{i-1}` itself (the sequential strategy's starting point); each generation's operators
use pymoo's own generator, seeded per pose from the run's seed, so the same seed gives the same
trajectory. The budget is fixed (``generations`` × ``population_size`` evaluations per pose),
and the best individual is returned: if none is feasible, the least violating one, and the
strategy records the pose as not met.

pymoo is an optional dependency (``pip install 'redres[ga]'``), imported only when the method
runs; without it the method raises :class:`~redres.errors.MissingExtraError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from redres.core.limits import require_option_cap
from redres.core.problem import StepProblem
from redres.core.robot import FloatArray
from redres.errors import MissingExtraError, OptionError
from redres.extras import GA
from redres.methods.registry import Method, register, sequential_method
from redres.methods.sequential import StepOutcome


@dataclass(frozen=True)
class GeneticOptions:
    """Settings of the GA baseline.

    Attributes:
        population_size: individuals per generation.
        generations: generations per pose (the whole budget: no early stop).
        crossover_probability: probability of simulated binary crossover for a mating pair.
        crossover_eta: distribution index of the SBX crossover (larger: children nearer parents).
        mutation_eta: distribution index of the polynomial mutation.
        fallback_half_width_deg: half-width of the search box where the step box and the joint
            limits leave it unbounded [deg].
        include_previous: put :math:`q_{i-1}` in the initial population.
    """

    population_size: int = 100
    generations: int = 100
    crossover_probability: float = 0.9
    crossover_eta: float = 15.0
    mutation_eta: float = 20.0
    fallback_half_width_deg: float = 10.0
    include_previous: bool = True

    def __post_init__(self) -> None:
        if self.population_size < 2:
            raise OptionError("population_size", self.population_size, ">= 2")
        require_option_cap("population_size", self.population_size, "population")
        if self.generations < 1:
            raise OptionError("generations", self.generations, ">= 1")
        if not 0.0 <= self.crossover_probability <= 1.0:
            raise OptionError("crossover_probability", self.crossover_probability, "in [0, 1]")
        if self.fallback_half_width_deg <= 0.0:
            raise OptionError("fallback_half_width_deg", self.fallback_half_width_deg, "> 0")


def import_pymoo() -> dict[str, Any]:
    """pymoo's pieces the method uses, or :class:`MissingExtraError` naming the ``ga`` extra."""
    try:
        from pymoo.algorithms.soo.nonconvex.ga import GA
        from pymoo.core.problem import Problem as PymooProblem
        from pymoo.operators.crossover.sbx import SBX
        from pymoo.operators.mutation.pm import PM
        from pymoo.optimize import minimize
    except ImportError as error:
        raise MissingExtraError("pymoo", "ga", "the genetic method") from error
    return {"GA": GA, "Problem": PymooProblem, "SBX": SBX, "PM": PM, "minimize": minimize}


def search_box(step: StepProblem, fallback_half_width: float) -> tuple[FloatArray, FloatArray]:
    """The GA's box: ``step.lower/upper``, with infinite sides replaced by ``q_prev ± w`` [rad]."""
    lower = np.where(np.isfinite(step.lower), step.lower, step.q_prev - fallback_half_width)
    upper = np.where(np.isfinite(step.upper), step.upper, step.q_prev + fallback_half_width)
    return lower, upper


class GeneticStepSolver:
    """Solves a step problem with pymoo's GA; one generator seeds every pose in turn."""

    def __init__(self, options: GeneticOptions, rng: np.random.Generator) -> None:
        self.options = options
        self.rng = rng
        self.pymoo = import_pymoo()

    def pymoo_problem(self, step: StepProblem, lower: FloatArray, upper: FloatArray) -> Any:
        """The step problem as a vectorised pymoo problem (F = cost, G = constraints ≤ 0)."""
        n_constraints = int(step.constraints(step.q_prev).size)

        class StepAsPymoo(self.pymoo["Problem"]):  # type: ignore[name-defined]
            def __init__(self) -> None:
                super().__init__(
                    n_var=lower.size, n_obj=1, n_ieq_constr=n_constraints, xl=lower, xu=upper
                )

            def _evaluate(self, x: FloatArray, out: dict[str, Any], *args: Any, **kw: Any) -> None:
                out["F"] = step.objective(x)[:, None]
                out["G"] = step.constraints(x)

        return StepAsPymoo()

    def solve_step(self, step: StepProblem) -> StepOutcome:
        opts, pm = self.options, self.pymoo
        lower, upper = search_box(step, np.radians(opts.fallback_half_width_deg))
        population = self.rng.uniform(lower, upper, size=(opts.population_size, lower.size))
        if opts.include_previous:
            population[0] = np.clip(step.q_prev, lower, upper)
        algorithm = pm["GA"](
            pop_size=opts.population_size,
            sampling=population,
            crossover=pm["SBX"](prob=opts.crossover_probability, eta=opts.crossover_eta),
            mutation=pm["PM"](eta=opts.mutation_eta),
            eliminate_duplicates=False,
        )
        result = pm["minimize"](
            self.pymoo_problem(step, lower, upper),
            algorithm,
            ("n_gen", opts.generations),
            seed=int(self.rng.integers(2**31 - 1)),
            verbose=False,
        )
        evaluations = int(result.algorithm.evaluator.n_eval)
        if result.X is not None:
            q = np.clip(np.asarray(result.X, dtype=float).reshape(-1), lower, upper)
            return StepOutcome(q, evaluations, opts.generations)
        violation = np.asarray(result.pop.get("CV"), dtype=float).reshape(-1)
        best = np.asarray(result.pop.get("X"), dtype=float)[int(np.argmin(violation))]
        return StepOutcome(
            np.clip(best, lower, upper),
            evaluations,
            opts.generations,
            f"no feasible individual after {opts.generations} generations",
        )


register(
    Method(
        "genetic",
        GeneticOptions,
        sequential_method("genetic", lambda problem, options, rng: GeneticStepSolver(options, rng)),
        "genetic algorithm per pose (pymoo GA with feasibility rules; extra 'ga')",
        extras=(GA,),
    )
)
