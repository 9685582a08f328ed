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
restarted (``restart``) from, in turn, until one run ends feasible:

1. the Gauss-Newton point :math:`q_{i-1} + J^+ e` clipped into the bounds;
2. :math:`q_{i-1}` moved along the path by damped Gauss-Newton steps
   :math:`q \leftarrow q + J^T (J J^T + \lambda^2 I)^{-1} e(q)` (each at most
   :data:`TRACKING_MAX_STEP` a joint, clipped) until the task error is within the tolerance (at
   most :data:`TRACKING_STEPS`): the previous pose's configuration carried onto this pose;
3. for a URDF arm, the analytic IK solutions of the pose nearest :math:`q_{i-1}`
   (:data:`BRANCH_STARTS` of them, by the step's norm): every branch at
   :data:`BRANCH_SAMPLES` values of the redundant coordinates around :math:`q_{i-1}`'s own
   (:mod:`redres.spatial.self_motion_param`), those within the step's bounds that keep d0.
   Each is a feasible point of the step already: when SLSQP from it ends infeasible, the
   start itself is the pose's configuration.

An unmet pose reports the first run's point. Evaluations count the distinct
configurations at which the constraints and their Jacobian were computed (the objective is
free).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from redres.core.problem import StepProblem
from redres.core.robot import FloatArray
from redres.errors import OptionError, RedresError
from redres.methods.registry import Method, register, sequential_method
from redres.methods.sequential import StepOutcome
from redres.solvers.baselines.gradients import first_order, task_error, task_jacobian

TRACKING_STEPS = 20
"""Most Gauss-Newton steps that carry :math:`q_{i-1}` onto the pose (restart 2)."""
TRACKING_DAMPING = 1e-3
"""λ of those steps' damped least squares, :math:`J^T (J J^T + λ^2 I)^{-1} e`."""
TRACKING_MAX_STEP = 0.3
"""[rad]: the largest joint change of one of those steps (a longer one is scaled down)."""
BRANCH_STARTS = 3
"""Analytic IK solutions nearest :math:`q_{i-1}` tried as starts (restart 3)."""
BRANCH_SAMPLES = 72
"""Values of a redundant coordinate per turn at which the IK branches are taken (5°)."""


@dataclass(frozen=True)
class SlsqpOptions:
    """Settings of the SLSQP baseline.

    Attributes:
        constraint_margin: μ, tightening of every nonlinear constraint ([m] or [rad]).
        ftol: SLSQP's precision goal on the objective (scipy ``ftol``).
        max_iterations: SLSQP iterations per pose (scipy ``maxiter``), per run.
        restart: run again from other starts (module docstring) when the first run is not
            feasible.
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
    """scipy's reasons of the runs (first, then the restarts'), each said once.

    ``SLSQP: Positive directional derivative for linesearch, also after a restart`` (``after 3
    restarts``) when every restart fails the same way, ``SLSQP: A; after a restart: B`` (``after
    restarts: B; C``, each other reason once) when they do not.
    """
    first, *rest = messages
    if not rest:
        return f"SLSQP: {first}"
    restarts = "a restart" if len(rest) == 1 else f"{len(rest)} restarts"
    if all(m == first for m in rest):
        return f"SLSQP: {first}, also after {restarts}"
    others = list(dict.fromkeys(m for m in rest if m != first)) if len(rest) > 1 else rest
    said = "after a restart" if len(rest) == 1 else "after restarts"
    return f"SLSQP: {first}; {said}: " + "; ".join(others)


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
        iterations = 0
        messages: list[str] = []
        unmet: list[FloatArray] = []
        for start in self._starts(step, x0):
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
            started = q_of(start)
            # Restarts 2 and 3 may start on a feasible point: it beats an unmet pose.
            if len(messages) > 1 and step.is_feasible(started):
                return StepOutcome(started, model.evaluations, iterations, "")
            messages.append(str(result.message))
            unmet.append(q)
        return StepOutcome(unmet[0], model.evaluations, iterations, failure_message(messages))

    def _starts(self, step: StepProblem, x0: FloatArray) -> Iterator[FloatArray]:
        """x0, then the restarts of the module docstring in turn (each made only when the runs
        before it failed), in the variables of the norm."""
        yield x0
        if not self.options.restart:
            return
        yield self.lifted_start(step)
        yield lift(step, tracked_start(step) - step.q_prev)
        for q in branch_starts(step, BRANCH_STARTS):
            yield lift(step, q - step.q_prev)

    @staticmethod
    def lifted_start(step: StepProblem) -> FloatArray:
        """The Gauss-Newton point :math:`q_{i-1} + J^+ e`, clipped, in the variables of the norm."""
        error = task_error(step.problem, step.q_prev, step.target)
        jac = task_jacobian(step.problem, step.q_prev, step.target)
        q = step.q_prev + np.linalg.pinv(jac) @ error
        return lift(step, np.clip(q, step.lower, step.upper) - step.q_prev)


def lift(step: StepProblem, dq: FloatArray) -> FloatArray:
    """A step ``dq`` ``(n,)`` in the variables of the norm (module docstring)."""
    if step.problem.norm == 1:
        return np.concatenate([np.maximum(dq, 0.0), np.maximum(-dq, 0.0)])
    if step.problem.norm == "inf":
        return np.append(dq, np.max(np.abs(dq)))
    return dq


def tracked_start(step: StepProblem) -> FloatArray:
    """Restart 2 of the module docstring: :math:`q_{i-1}` carried onto the pose by clipped
    Gauss-Newton steps, until the task error is within the tolerance."""
    problem, q = step.problem, np.array(step.q_prev, dtype=float)
    tolerance = np.asarray(problem.tolerance, dtype=float)
    for _ in range(TRACKING_STEPS):
        error = task_error(problem, q, step.target)
        if np.all(np.abs(error) <= tolerance):
            break
        jac = task_jacobian(problem, q, step.target)
        # Damped least squares, the step capped: near a singularity J⁺e is huge and would throw
        # q onto its limits.
        dq = jac.T @ np.linalg.solve(jac @ jac.T + TRACKING_DAMPING**2 * np.eye(len(error)), error)
        dq *= min(1.0, TRACKING_MAX_STEP / max(float(np.max(np.abs(dq))), 1e-300))
        q = np.clip(q + dq, step.lower, step.upper)
    return q


def branch_starts(step: StepProblem, count: int) -> list[FloatArray]:
    """Restart 3 of the module docstring: up to ``count`` analytic IK solutions of the pose
    ``(n,)``, nearest :math:`q_{i-1}` first, within the step's bounds and keeping d0; none for
    an arm the analytic IK does not take (a planar arm, fewer than six joints)."""
    problem = step.problem
    if problem.kind != "urdf":
        return []
    from redres.spatial.self_motion_param import SelfMotion, grid_points

    try:
        motion = SelfMotion(problem)  # type: ignore[arg-type]
    except RedresError:
        return []
    if motion.redundancy:
        anchor = motion.coordinates_of(step.q_prev, step.target)
        s = grid_points(motion.grid_axes(BRANCH_SAMPLES, anchor))
    else:
        s = np.zeros((1, 0))
    states = motion.states(step.target, s, step.q_prev)
    q = states.q[states.feasible]
    q = q[step.in_bounds(q)]
    nearest = np.argsort(step.objective(q), kind="stable")[:count]
    return [q[k] for k in nearest]


register(
    Method(
        "slsqp",
        SlsqpOptions,
        sequential_method("slsqp", lambda problem, options, rng: SlsqpStepSolver(options)),
        "scipy SLSQP per pose on the same step problem as pattern search (analytic gradients)",
        kinds=frozenset({"planar", "urdf"}),
    )
)
