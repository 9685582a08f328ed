r"""``slsqp``: scipy's SLSQP per pose, on the same step problem as pattern search.

At pose i the problem is the one :class:`~redres.core.problem.StepProblem` states (eqs. 4-6): least
step :math:`\|q - q_{i-1}\|_p` within the task tolerance, clearance at least d0, inside the
joint limits and the per-step box. SLSQP (Kraft 1988, ``scipy.optimize.minimize(method=
"SLSQP")``) needs smooth functions, so the norm is reformulated and every gradient is analytic:

* p = 1: the step is split, :math:`q = q_{i-1} + u - v` with :math:`u, v \ge 0`, and the
  objective :math:`\sum_j (u_j + v_j)` is linear; at the optimum :math:`u_j v_j = 0`, so it equals
  :math:`\|q - q_{i-1}\|_1`. The box becomes :math:`0 \le u \le q_{hi} - q_{i-1}`,
  :math:`0 \le v \le q_{i-1} - q_{lo}`.
* p = 2: the objective is :math:`\tfrac12 \|q - q_{i-1}\|_2^2` (same minimiser, smooth at 0).
* p = ∞: an extra variable t with :math:`-t \le q_j - q_{(i-1)j} \le t` and objective t.

Constraints, in scipy's :math:`c \ge 0` convention and natural units, with a margin μ:
:math:`\varepsilon_j - \mu \mp e_j(q) \ge 0` for every task component (e = wrapped
:math:`x_d - f(q)`, gradient :math:`\mp(-J)`) and :math:`\rho_k(q) - d_0 - \mu \ge 0` for
every clearance (gradient from :mod:`redres.solvers.baselines.gradients`). The margin makes
the returned point strictly feasible for :meth:`StepProblem.is_feasible` despite SLSQP's
constraint tolerance; the point is finally clipped into the bounds, since scipy may leave it a
rounding error outside.

SLSQP is a local method started at :math:`q_{i-1}`: it finds a KKT point, not necessarily the
global optimum of the step. When that run ends on a point that is not strictly feasible (e.g.
"positive directional derivative for linesearch" or incompatible linearised constraints), it is
restarted once from the Gauss-Newton point :math:`q_{i-1} + J^+ e` clipped into the bounds
(``restart``); an unmet pose reports the first run's point. Evaluations count the distinct
configurations at which the constraints and their Jacobian were computed (the objective is
free).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from redres.core.problem import StepProblem
from redres.core.robot import FloatArray
from redres.errors import OptionError
from redres.methods.registry import Method, register, sequential_method
from redres.methods.sequential import StepOutcome
from redres.solvers.baselines.gradients import first_order, task_error, task_jacobian


@dataclass(frozen=True)
class SlsqpOptions:
    """Settings of the SLSQP baseline.

    Attributes:
        constraint_margin: μ, tightening of every nonlinear constraint ([m] or [rad]).
        ftol: SLSQP's precision goal on the objective (scipy ``ftol``).
        max_iterations: SLSQP iterations per pose (scipy ``maxiter``), per run.
        restart: run again from the Gauss-Newton point when the first run is not feasible.
    """

    constraint_margin: float = 1e-6
    ftol: float = 1e-12
    max_iterations: int = 200
    restart: bool = True

    def __post_init__(self) -> None:
        if self.ftol <= 0.0:
            raise OptionError("ftol", self.ftol, "> 0")
        if self.max_iterations < 1:
            raise OptionError("max_iterations", self.max_iterations, ">= 1")


@dataclass
class _Model:
    """Constraint values ``(2m + c,)`` and Jacobian w.r.t. q, cached at the last q."""

    step: StepProblem
    margin: float
    evaluations: int = 0
    _q: FloatArray | None = None
    _values: FloatArray = field(default_factory=lambda: np.zeros(0))
    _jac: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))

    def at(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        if self._q is None or not np.array_equal(q, self._q):
            problem = self.step.problem
            error, jac, clearance, jac_c = first_order(problem, q, self.step.target)
            slack = problem.tolerance - self.margin
            self._values = np.concatenate(
                [slack + error, slack - error, clearance - problem.min_distance - self.margin]
            )
            self._jac = np.vstack([-jac, jac, jac_c])
            self._q = q.copy()
            self.evaluations += 1
        return self._values, self._jac


def _bound_pairs(lower: FloatArray, upper: FloatArray) -> list[tuple[float | None, float | None]]:
    return [
        (None if not np.isfinite(lo) else float(lo), None if not np.isfinite(hi) else float(hi))
        for lo, hi in zip(lower, upper, strict=True)
    ]


def failure_message(messages: list[str]) -> str:
    """scipy's reasons of the runs (first, then the restart's), each said once.

    ``SLSQP: Positive directional derivative for linesearch, also after a restart`` when the
    restart fails the same way, ``SLSQP: A; after a restart: B`` when it does not.
    """
    first, *rest = messages
    if not rest:
        return f"SLSQP: {first}"
    if all(m == first for m in rest):
        return f"SLSQP: {first}, also after a restart"
    return f"SLSQP: {first}; " + "; ".join(f"after a restart: {m}" for m in rest)


@dataclass
class SlsqpStepSolver:
    """Solves a step problem with SLSQP from ``q_prev`` (reformulations in the module doc)."""

    options: SlsqpOptions = field(default_factory=SlsqpOptions)

    def formulation(
        self, step: StepProblem
    ) -> tuple[FloatArray, FloatArray, list[tuple[float | None, float | None]], Any, Any]:
        """Start x0, the map ``dq/dx`` ``(n, dim x)``, bounds, objective and its gradient."""
        n = step.q_prev.size
        norm = step.problem.norm
        room_up, room_down = step.upper - step.q_prev, step.q_prev - step.lower
        if norm == 1:
            lift = np.hstack([np.eye(n), -np.eye(n)])
            bounds = _bound_pairs(np.zeros(2 * n), np.concatenate([room_up, room_down]))
            ones = np.ones(2 * n)
            return np.zeros(2 * n), lift, bounds, lambda x: float(np.sum(x)), lambda x: ones
        if norm == 2:
            return (
                np.zeros(n),
                np.eye(n),
                _bound_pairs(-room_down, room_up),
                lambda x: 0.5 * float(x @ x),
                lambda x: np.asarray(x, dtype=float),
            )
        lift = np.hstack([np.eye(n), np.zeros((n, 1))])
        unit = np.zeros(n + 1)
        unit[-1] = 1.0
        bounds = _bound_pairs(np.append(-room_down, 0.0), np.append(room_up, np.inf))
        return np.zeros(n + 1), lift, bounds, lambda x: float(x[-1]), lambda x: unit

    def solve_step(self, step: StepProblem) -> StepOutcome:
        from scipy.optimize import minimize  # scipy.optimize takes ~0.2 s to import

        x0, lift, bounds, objective, gradient = self.formulation(step)
        model = _Model(step, self.options.constraint_margin)

        def q_of(x: FloatArray) -> FloatArray:
            return step.q_prev + lift @ x

        constraints: list[dict[str, Any]] = [
            {
                "type": "ineq",
                "fun": lambda x: model.at(q_of(x))[0],
                "jac": lambda x: model.at(q_of(x))[1] @ lift,
            }
        ]
        n = step.q_prev.size
        if step.problem.norm == "inf":
            band = np.hstack([np.vstack([-np.eye(n), np.eye(n)]), np.ones((2 * n, 1))])
            constraints.append({"type": "ineq", "fun": lambda x: band @ x, "jac": lambda x: band})
        starts = [x0]
        if self.options.restart:
            starts.append(self.lifted_start(step))
        iterations = 0
        messages: list[str] = []
        unmet: list[FloatArray] = []
        for start in starts:
            result = minimize(
                objective,
                start,
                jac=gradient,
                bounds=bounds,
                constraints=constraints,
                method="SLSQP",
                options={"ftol": self.options.ftol, "maxiter": self.options.max_iterations},
            )
            iterations += int(result.nit)
            q = np.clip(q_of(result.x), step.lower, step.upper)
            if step.is_feasible(q):
                return StepOutcome(q, model.evaluations, iterations, "")
            messages.append(str(result.message))
            unmet.append(q)
        return StepOutcome(unmet[0], model.evaluations, iterations, failure_message(messages))

    @staticmethod
    def lifted_start(step: StepProblem) -> FloatArray:
        """The Gauss-Newton point :math:`q_{i-1} + J^+ e`, clipped, in the variables of the norm."""
        error = task_error(step.problem, step.q_prev, step.target)
        jac = task_jacobian(step.problem, step.q_prev, step.target)
        q = step.q_prev + np.linalg.pinv(jac) @ error
        dq = np.clip(q, step.lower, step.upper) - step.q_prev
        if step.problem.norm == 1:
            return np.concatenate([np.maximum(dq, 0.0), np.maximum(-dq, 0.0)])
        if step.problem.norm == "inf":
            return np.append(dq, np.max(np.abs(dq)))
        return dq


register(
    Method(
        "slsqp",
        SlsqpOptions,
        sequential_method("slsqp", lambda problem, options, rng: SlsqpStepSolver(options)),
        "scipy SLSQP per pose on the same step problem as pattern search (analytic gradients)",
        kinds=frozenset({"planar", "urdf"}),
    )
)
