r"""``gradient_projection``: the Gradient Projection Method with a repulsive field (GPM).

The paper compares direct search with "the Gradient Projection Method with an artificial
repulsive field working in the null-space of the Jacobian matrix" (its ref. [15]). This module
follows the classical scheme: Liégeois (1977) projects the gradient of a criterion on the null
space of the Jacobian; Maciejewski & Klein (1985) use that null-space motion for obstacle
avoidance; the criterion here is Khatib's (1986) repulsive potential
(:mod:`redres.solvers.baselines.potential`) on the control points' clearances. At pose i, from
:math:`q_{i-1}`,

.. math::

    \Delta q = J^+ e + (I - J^+ J)\,(-k \nabla_q U), \qquad
    e = x_{d,i} - f(q_{i-1}) \text{ (orientation wrapped)},

with :math:`J^+` the Moore-Penrose pseudo-inverse and k the gain [rad²]. To first order the
null-space term does not move the end-effector (:math:`J (I - J^+ J) = 0`), so the task is then
closed with Newton corrections :math:`q \leftarrow q + J^+ e` (the closed-loop, CLIK form of
Sciavicco & Siciliano) until every task error is below ``convergence_fraction`` times its
tolerance; they carry no null-space term, as they only remove the linearisation error.

Safeguard (no part of the textbook GPM, and said so): the potential keeps the arm away from the
obstacle but does not know the hard clearance d0. When a clearance is still below d0 after the
correction, the null-space step is repeated from the current configuration with the gain
multiplied by ``safeguard_factor`` each time (at most ``safeguard_steps`` times), each followed
by the same correction. It is still gradient projection: only the length of the null-space step
changes.

GPM takes whatever step the pseudo-inverse gives: it does **not** impose the per-step box
``q_prev ± step_bounds`` (the method is registered with ``uses_step_box=False``, so the
verifier does not check the box either), and it ignores joint limits, which the strategy still
checks at every pose.

Evaluations count the configurations at which the kinematics (pose, Jacobian, clearances)
were evaluated; iterations count the null-space steps and Newton corrections.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from redres.core.problem import Problem, StepProblem
from redres.core.robot import FloatArray
from redres.errors import OptionError
from redres.methods.registry import Method, never, register, sequential_method
from redres.methods.sequential import StepOutcome
from redres.solvers.baselines.gradients import (
    clearance_jacobian,
    null_space_projector,
    pseudo_inverse,
    task_error,
    task_jacobian,
)
from redres.solvers.baselines.potential import repulsive_potential


@dataclass(frozen=True)
class GradientProjectionOptions:
    """Settings of the GPM.

    Attributes:
        gain: k of the null-space term :math:`-k (I - J^+J) \\nabla U` [rad²]. The default is
            the smallest value of the 1-2-5 series from 1e-3 with which the repulsive field
            alone (no safeguard repeat) keeps d0 at every pose of ``paper-circle``; 1e-3 to
            1e-2 let a control point reach the d0 circle between poses 103 and 106.
        influence_distance: :math:`\\rho_0` of the repulsive potential [m]; ``None`` means
            twice the scenario's d0.
        max_iterations: Newton corrections per pose (and per safeguard repeat).
        convergence_fraction: the correction stops when every task error is below this
            fraction of its tolerance.
        safeguard_steps: repeats of the null-space step when a clearance is below d0.
        safeguard_factor: factor applied to the gain at each repeat.
    """

    gain: float = 0.02
    influence_distance: float | None = None
    max_iterations: int = 50
    convergence_fraction: float = 0.01
    safeguard_steps: int = 20
    safeguard_factor: float = 2.0

    def __post_init__(self) -> None:
        if self.influence_distance is not None and self.influence_distance <= 0.0:
            raise OptionError("influence_distance", self.influence_distance, "> 0 or None")
        if not 0.0 < self.convergence_fraction < 1.0:
            raise OptionError("convergence_fraction", self.convergence_fraction, "in (0, 1)")
        if self.safeguard_factor < 1.0:
            raise OptionError("safeguard_factor", self.safeguard_factor, ">= 1")


def influence_of(problem: Problem, influence_distance: float | None) -> float:
    """The influence distance :math:`\\rho_0` [m]: the option, or 2 d0 by default."""
    if influence_distance is not None:
        return influence_distance
    return 2.0 * problem.min_distance if problem.min_distance > 0.0 else 0.01


@dataclass
class GradientProjectionStepSolver:
    """One pose of the GPM: a null-space step on the potential, then Newton task corrections."""

    options: GradientProjectionOptions = field(default_factory=GradientProjectionOptions)

    def null_space_step(
        self,
        step: StepProblem,
        q: FloatArray,
        gain: float,
        inverse: tuple[FloatArray, FloatArray] | None = None,
    ) -> FloatArray:
        r""":math:`-k (I - J^+ J) \nabla U` at q [rad]; ``inverse`` is :math:`(J, J^+)` at q
        when the caller has it (the same numbers, one SVD fewer)."""
        problem = step.problem
        clearance, jac_c = clearance_jacobian(problem, q)
        influence = influence_of(problem, self.options.influence_distance)
        _, grad = repulsive_potential(clearance, jac_c, influence)
        if inverse is None:
            return -gain * null_space_projector(task_jacobian(problem, q, step.target)) @ grad
        jac, pinv = inverse
        return -gain * (np.eye(jac.shape[1]) - pinv @ jac) @ grad

    def correct(self, step: StepProblem, q: FloatArray) -> tuple[FloatArray, int, bool]:
        """Newton corrections :math:`q \\leftarrow q + J^+ e`; returns q, iterations, converged."""
        goal = self.options.convergence_fraction * step.problem.tolerance
        for iteration in range(self.options.max_iterations + 1):
            error = task_error(step.problem, q, step.target)
            if np.all(np.abs(error) <= goal):
                return q, iteration, True
            if iteration == self.options.max_iterations or not np.all(np.isfinite(q)):
                break
            q = q + pseudo_inverse(task_jacobian(step.problem, q, step.target)) @ error
        return q, self.options.max_iterations, False

    def solve_step(self, step: StepProblem) -> StepOutcome:
        problem, opts = step.problem, self.options
        q = np.asarray(step.q_prev, dtype=float)
        error = task_error(problem, q, step.target)
        jac = task_jacobian(problem, q, step.target)
        pinv = pseudo_inverse(jac)
        q = q + pinv @ error + self.null_space_step(step, q, opts.gain, (jac, pinv))
        q, iterations, converged = self.correct(step, q)
        evaluations = iterations + 2
        gain, repeats = opts.gain, 0
        while (
            converged
            and repeats < opts.safeguard_steps
            and _below_d0(problem, q, problem.min_distance)
        ):
            gain *= opts.safeguard_factor
            repeats += 1
            q, more, converged = self.correct(step, q + self.null_space_step(step, q, gain))
            iterations += more
            evaluations += more + 2
        message = "" if converged else "task correction did not converge"
        if repeats:
            message = (message + "; " if message else "") + f"safeguard repeated {repeats}x"
        return StepOutcome(q, evaluations, iterations + 1, message)


def _below_d0(problem: Problem, q: FloatArray, d0: float) -> bool:
    clearance = problem.clearances(q)
    return bool(clearance.size and np.min(clearance) < d0)


register(
    Method(
        "gradient_projection",
        GradientProjectionOptions,
        sequential_method(
            "gradient_projection",
            lambda problem, options, rng: GradientProjectionStepSolver(options),
        ),
        "Gradient Projection Method: pseudo-inverse plus a repulsive field in the null space "
        "(no per-step box)",
        kinds=frozenset({"planar", "urdf"}),
        step_box=never,
    )
)
