r"""``extended_jacobian``: the Extended Jacobian Method (EJM) of Baillieul (1985).

The EJM adds n − m equations to the m task equations so that the inverse kinematics becomes
square. They state that the criterion H is stationary along the self-motion: with Z(q) an
orthonormal basis ``(n, n - m)`` of the null space of J,

.. math::

    F(q) = \begin{pmatrix} x_{d,i} - f(q) \\ Z(q)^\top \nabla H(q) \end{pmatrix} = 0,
    \qquad
    J_e(q) = \begin{pmatrix} J(q) \\ \partial (Z^\top \nabla H) / \partial q \end{pmatrix}.

Criterion: at pose i, :math:`H_i(q) = \tfrac12 \|q - q_{i-1}\|^2 + w\,U(q)` with U the Khatib
repulsive potential of :mod:`redres.solvers.baselines.potential` and w the weight [rad²]. Far
from obstacles (U = 0) the extra rows say that the step has no null-space component, i.e. the
minimum-norm step; near them they ask for the null-space component
:math:`-w (I - J^+J)\nabla U`, the step GPM takes with gain w, but met exactly at the new
configuration rather than to first order. (Baillieul's obstacle criterion, the distance alone,
would tie the arm to the farthest configuration from the obstacle and make the first pose jump
there from θ0; the step term keeps the method on the paper's question, least joint motion.)

Each pose is solved closed-loop from :math:`q_{i-1}` by Newton's method on F = 0:
:math:`J_e \Delta q = F`, until every task error is below ``convergence_fraction`` times its
tolerance and :math:`\|Z^\top\nabla H\|_\infty \le` ``stationarity_tolerance``; a step longer than
``max_step`` [rad] (∞-norm) is shortened to it. The extra rows need second derivatives: they are
the central differences (step ``fd_step``) of the analytic :math:`Z^\top\nabla H`, with the basis
at the perturbed points rotated onto Z(q) (orthogonal Procrustes) so that its arbitrary sign or
rotation does not enter the derivative.

Singularities: besides the arm's kinematic singularities, the EJM has *algorithmic*
singularities where :math:`J_e` loses rank although J does not (the self-motion manifold is
tangent to a level set of the extra equations; Baillieul 1985). When the reciprocal condition
number of :math:`J_e` falls below ``singular_threshold``, the step is the damped least-squares
one, :math:`\Delta q = J_e^\top (J_e J_e^\top + \lambda^2 I)^{-1} F` with
:math:`\lambda` = ``damping`` (rows unscaled: [m], [m], [rad], [rad]), which stays bounded but
does not solve the extra equations exactly there. A pose that does not converge, or converges
with a clearance below d0, is recorded as not met: nothing else enforces d0 here.

Like GPM, EJM does not impose the per-step box (registered with ``uses_step_box=False``).
Evaluations count kinematics evaluations: one per Newton iterate plus 2n for the central
differences of its extended Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from redres.core.problem import StepProblem
from redres.core.robot import FloatArray
from redres.errors import OptionError
from redres.methods.registry import Method, never, register, sequential_method
from redres.methods.sequential import StepOutcome
from redres.solvers.baselines.gradient_projection import influence_of
from redres.solvers.baselines.gradients import clearance_jacobian, task_error, task_jacobian
from redres.solvers.baselines.potential import repulsive_potential


@dataclass(frozen=True)
class ExtendedJacobianOptions:
    """Settings of the EJM.

    Attributes:
        weight: w of the repulsive potential in the criterion [rad²].
        influence_distance: :math:`\\rho_0` [m]; ``None`` means twice the scenario's d0.
        max_iterations: Newton iterations per pose.
        convergence_fraction: task errors must fall below this fraction of their tolerance.
        stationarity_tolerance: bound on :math:`|Z^\\top\\nabla H|` [rad].
        max_step: longest Newton step (∞-norm) [rad].
        fd_step: central-difference step of the extra rows [rad].
        singular_threshold: reciprocal condition number of :math:`J_e` below which the step is
            damped least squares.
        damping: :math:`\\lambda` of the damped least-squares step.
    """

    weight: float = 0.02
    influence_distance: float | None = None
    max_iterations: int = 50
    convergence_fraction: float = 0.01
    stationarity_tolerance: float = 1e-9
    max_step: float = 0.2
    fd_step: float = 1e-6
    singular_threshold: float = 1e-8
    damping: float = 1e-3

    def __post_init__(self) -> None:
        if self.influence_distance is not None and self.influence_distance <= 0.0:
            raise OptionError("influence_distance", self.influence_distance, "> 0 or None")
        if not 0.0 < self.convergence_fraction < 1.0:
            raise OptionError("convergence_fraction", self.convergence_fraction, "in (0, 1)")
        for name in ("max_step", "fd_step", "damping"):
            if getattr(self, name) <= 0.0:
                raise OptionError(name, getattr(self, name), "> 0")


def null_basis(jac: FloatArray, reference: FloatArray | None = None) -> FloatArray:
    """Orthonormal basis ``(n, n - m)`` of the null space of ``jac`` (m × n, m < n).

    With ``reference``, the basis is rotated to the one closest to it (orthogonal Procrustes:
    :math:`Z R` with :math:`R = U V^\\top`, :math:`U S V^\\top = Z^\\top Z_{ref}`), which makes
    Z(q) continuous around the reference's configuration.
    """
    m = jac.shape[0]
    basis = np.linalg.svd(jac)[2][m:].T
    if reference is None:
        return basis
    u, _, vt = np.linalg.svd(basis.T @ reference)
    return basis @ (u @ vt)


@dataclass
class ExtendedJacobianStepSolver:
    """One pose of the EJM: Newton's method on the extended system from ``q_prev``."""

    options: ExtendedJacobianOptions = field(default_factory=ExtendedJacobianOptions)

    def criterion_gradient(self, step: StepProblem, q: FloatArray) -> FloatArray:
        """:math:`\\nabla H_i = (q - q_{i-1}) + w \\nabla U` ``(n,)`` [rad]."""
        problem = step.problem
        clearance, jac_c = clearance_jacobian(problem, q)
        influence = influence_of(problem, self.options.influence_distance)
        _, grad_u = repulsive_potential(clearance, jac_c, influence)
        return (q - step.q_prev) + self.options.weight * grad_u

    def extra_rows(self, step: StepProblem, q: FloatArray, basis: FloatArray) -> FloatArray:
        """:math:`Z^\\top\\nabla H` at q with Z aligned to ``basis`` ``(n - m,)``."""
        jac = task_jacobian(step.problem, q, step.target)
        return null_basis(jac, basis).T @ self.criterion_gradient(step, q)

    def residual(self, step: StepProblem, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Task error ``(m,)`` and the null-space basis Z(q) ``(n, n - m)`` at q."""
        basis = null_basis(task_jacobian(step.problem, q, step.target))
        return task_error(step.problem, q, step.target), basis

    def extended_jacobian(self, step: StepProblem, q: FloatArray, basis: FloatArray) -> FloatArray:
        """:math:`J_e` ``(n, n)``: the task Jacobian over central differences of the extra rows."""
        h = self.options.fd_step
        columns = [
            (self.extra_rows(step, q + h * e, basis) - self.extra_rows(step, q - h * e, basis))
            / (2.0 * h)
            for e in np.eye(q.size)
        ]
        return np.vstack([task_jacobian(step.problem, q, step.target), np.column_stack(columns)])

    def newton_step(self, jac_e: FloatArray, rhs: FloatArray) -> tuple[FloatArray, bool]:
        """Solve :math:`J_e \\Delta q = F`; damped least squares near a singularity.

        The damped step is formed from the SVD :math:`J_e = U S V^\\top` as
        :math:`V\\,\\mathrm{diag}(s/(s^2 + \\lambda^2))\\,U^\\top F`, equal to
        :math:`J_e^\\top (J_e J_e^\\top + \\lambda^2 I)^{-1} F` but still solvable when rows are
        so large (a clamped repulsive field) that :math:`\\lambda^2` is lost beside
        :math:`J_e J_e^\\top` in floating point.
        """
        u, singular, vt = np.linalg.svd(jac_e)
        if singular[-1] <= self.options.singular_threshold * singular[0]:
            lam2 = self.options.damping**2
            return vt.T @ ((singular / (singular**2 + lam2)) * (u.T @ rhs)), True
        return np.asarray(np.linalg.solve(jac_e, rhs), dtype=np.float64), False

    def solve_step(self, step: StepProblem) -> StepOutcome:
        opts = self.options
        goal = opts.convergence_fraction * step.problem.tolerance
        q = np.asarray(step.q_prev, dtype=float).copy()
        n = q.size
        evaluations, damped = 0, 0
        for iteration in range(opts.max_iterations + 1):
            error, basis = self.residual(step, q)
            stationarity = basis.T @ self.criterion_gradient(step, q)
            evaluations += 1
            if np.all(np.abs(error) <= goal) and np.all(
                np.abs(stationarity) <= opts.stationarity_tolerance
            ):
                message = f"damped least squares at {damped} iterations" if damped else ""
                return StepOutcome(q, evaluations, iteration, message)
            if iteration == opts.max_iterations:
                break
            jac_e = self.extended_jacobian(step, q, basis)
            evaluations += 2 * n
            delta, was_damped = self.newton_step(jac_e, np.concatenate([error, -stationarity]))
            damped += was_damped
            longest = float(np.max(np.abs(delta)))
            if not np.isfinite(longest):
                break
            if longest > opts.max_step:
                delta = delta * (opts.max_step / longest)
            q = q + delta
        return StepOutcome(
            q,
            evaluations,
            opts.max_iterations,
            f"extended-Jacobian iteration did not converge in {opts.max_iterations} iterations"
            + (f" ({damped} damped)" if damped else ""),
        )


register(
    Method(
        "extended_jacobian",
        ExtendedJacobianOptions,
        sequential_method(
            "extended_jacobian", lambda problem, options, rng: ExtendedJacobianStepSolver(options)
        ),
        "Extended Jacobian Method: task plus null-space stationarity of a step-and-obstacle "
        "criterion, Newton per pose (no per-step box)",
        kinds=frozenset({"planar", "urdf"}),
        step_box=never,
    )
)
