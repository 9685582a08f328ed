r"""Configurations of one pose on its self-motion manifold: joints, step cost and feasibility.

A sample is a value :math:`s` of the first r joints and an elbow branch; the closed form of
:mod:`~redres.planar.self_motion` gives its configuration, made continuous with
respect to a reference :math:`q^{ref}` (the previous pose's joints). It is feasible when

.. math::

    |\cos\theta| \le 1 \;(\text{wrist reachable}),\quad
    d_{kl}(q) \ge d_0 \;(\text{every control point / link and obstacle}),\quad
    q_{lo} \le q \le q_{hi}

where the bounds are the joint limits, intersected with the per-step box when it is imposed.
The task itself holds exactly (to rounding) for every reachable sample.

With numba, planar arms of up to 7 joints are evaluated by the compiled stages of
:mod:`~redres.solvers.self_motion.fast_samples` (the whole evaluation in the default chart,
everything after the closed form in the others), with the NumPy code's numbers to the last bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from redres.core.problem import step_norm
from redres.core.robot import FloatArray
from redres.methods.sequential import StepOutcome
from redres.planar.problem import PlanarProblem
from redres.planar.self_motion import SelfMotion, make_continuous
from redres.solvers.self_motion import fast_samples
from redres.solvers.self_motion import options as _options
from redres.solvers.self_motion.zoom import zoom_minimize

TieBreak = _options.TieBreak
"""Secondary cost among configurations of equal step cost.

The 1-norm cost is exactly flat wherever every joint moves the same way: then
:math:`\\sum_j |\\Delta q_j| = |\\sum_j \\Delta q_j| = |\\Delta\\varphi|`, the same along the
self-motion (the ∞-norm has flat stretches too). Its minimiser is then an interval, and which
point of it a grid finds would depend on the resolution. ``"redundant_joints"`` takes the one
whose redundant joints move least, :math:`\\|\\Delta s\\|_2` (an end of the interval, where the
motion is sparsest); ``"euclidean"`` the one with the least :math:`\\|\\Delta q\\|_2`; ``"none"``
leaves it to the grid.
"""

TIE_WEIGHT = 1e-9
"""Weight of the secondary cost: far below any difference of step cost that matters [rad], far
above the rounding of the step cost (~1e-17 rad), so the order is in effect lexicographic."""


@dataclass(frozen=True)
class Samples:
    """Evaluated samples, every array with the samples' leading shape ``(...)``.

    Attributes:
        q: configurations ``(..., n)`` [rad], continuous with respect to the reference.
        cost: step cost :math:`\\|q - q^{ref}\\|_p` ``(...)`` [rad] plus the tie-break term,
            ``inf`` where infeasible.
        feasible: ``(...)`` every constraint holds.
        reachable: ``(...)`` the wrist is reachable (the configuration exists).
        clearance: ``(...)`` smallest clearance [m] (``inf`` without obstacles).
    """

    q: FloatArray
    cost: FloatArray
    feasible: np.ndarray
    reachable: np.ndarray
    clearance: FloatArray


@dataclass(frozen=True)
class PoseSampler:
    """Evaluates samples of one pose against a problem's constraints.

    Attributes:
        motion: the closed-form self-motion map.
        problem: the whole-path problem (clearance, norm, joint limits).
        target: the pose ``(x [m], y [m], phi [rad])``.
        reference: configuration the joints are made continuous with and the cost measured
            from [rad].
        lower, upper: joint bounds ``(n,)`` [rad] (limits, and the box if imposed).
        tie_break: which secondary cost breaks ties of the step cost (see
            :data:`TieBreak`).
    """

    motion: SelfMotion
    problem: PlanarProblem
    target: FloatArray
    reference: FloatArray
    lower: FloatArray
    upper: FloatArray
    tie_break: TieBreak = "none"

    @cached_property
    def _packed(self) -> fast_samples.PackedPose | None:
        """The compiled kernels' constants where they apply (:func:`fast_samples.supported`)."""
        if not fast_samples.supported(self.motion, self.problem, self.target, self.reference):
            return None
        return fast_samples.pack(
            self.motion,
            self.problem,
            self.target,
            self.reference,
            self.lower,
            self.upper,
            self.tie_break,
            TIE_WEIGHT,
        )

    def both_branches(self, params: FloatArray) -> Samples:
        """Evaluate both elbow branches of ``params`` ``(..., r)``; arrays get a branch axis
        ``(..., 2)`` (``q``: ``(..., 2, n)``)."""
        if self._packed is not None and self._packed.wrist.ndim == 1 and np.ndim(params) == 2:
            return Samples(*fast_samples.evaluate_pairs(self._packed, np.asarray(params)))
        if self._packed is not None:
            params = np.asarray(params, dtype=float)[..., None, :]
            signs = np.array([1.0, -1.0])
            return Samples(*fast_samples.evaluate(self._packed, params, signs, branch_axis=True))
        q, reachable = self.motion.configurations(self.target, params)
        return self._evaluate(q, reachable)

    def one_branch(self, params: FloatArray, branch: np.ndarray) -> Samples:
        """Evaluate ``params`` ``(..., r)`` on the elbow branch ``branch`` ``(...)`` (0 or 1)."""
        sign = 1.0 - 2.0 * np.asarray(branch, dtype=float)
        if self._packed is not None:
            return Samples(*fast_samples.evaluate(self._packed, params, sign))
        q, reachable = self.motion.branch(self.target, params, sign)
        return self._evaluate(q, reachable)

    def zoom(
        self,
        centers: FloatArray,
        values: FloatArray,
        payload: FloatArray,
        branch: np.ndarray,
        half_width: float,
        tolerance: float,
        points: int,
    ) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
        """:func:`~.zoom.zoom_minimize` of r = 1 brackets ``centers ± half_width``, bracket i on
        elbow branch ``branch[i]`` (0 or 1), its cost :meth:`one_branch`'s; ``payload`` holds
        the configurations ``(b, n)``."""

        def cost(x: FloatArray, rows: np.ndarray) -> tuple[FloatArray, FloatArray]:
            found = self.one_branch(x[..., None], branch[rows][:, None])
            return found.cost, found.q

        return zoom_minimize(cost, centers, values, payload, half_width, tolerance, points)

    def scan_and_zoom(
        self,
        grid: FloatArray,
        window: float,
        periodic: bool,
        candidates: int,
        spacing: float,
        tolerance: float,
        points: int,
    ) -> tuple[FloatArray | None, int, int, float] | None:
        """The scalar solve of :class:`~.planar.SelfMotionStepSolver` in one compiled call
        (:func:`~.fast_samples.scan_and_zoom`), or ``None`` where the kernels do not apply."""
        packed = self._packed
        if packed is None or packed.wrist.ndim != 1:
            return None
        found = (grid, window, periodic, candidates, spacing, tolerance, points)
        return fast_samples.scan_and_zoom(packed, *found)

    @cached_property
    def _constants(self) -> tuple[fast_samples.PackedProblem, FloatArray] | None:
        """The compiled stages' constants for configurations of any chart, where they apply."""
        if not fast_samples.applies(self.motion, self.problem, self.reference):
            return None
        constants = fast_samples.pack_problem(self.motion, self.problem, self.tie_break, TIE_WEIGHT)
        return constants, fast_samples.pack_bounds(self.lower, self.upper, self.reference)

    def _evaluate(self, q: FloatArray, reachable: np.ndarray) -> Samples:
        if self._constants is not None:
            found = fast_samples.evaluate_configurations(*self._constants, q, reachable)
            return Samples(found[0], found[1], found[2], reachable, found[3])
        problem = self.problem
        q = make_continuous(q, self.reference, problem.robot.joint_limits)
        clearances = problem.clearances(q)
        if clearances.shape[-1]:
            clearance = np.min(clearances, axis=-1)
        else:
            clearance = np.full(q.shape[:-1], np.inf)
        inside = np.all((q >= self.lower) & (q <= self.upper), axis=-1)
        feasible = reachable & inside & (clearance >= problem.min_distance)
        dq = q - self.reference
        cost = step_norm(dq, problem.norm)
        # The Euclidean norm has no flat stretches: its minimiser needs no tie-break.
        if problem.norm != 2 and self.tie_break == "redundant_joints":
            cost = cost + TIE_WEIGHT * step_norm(dq[..., : self.motion.redundancy], 2)
        elif problem.norm != 2 and self.tie_break == "euclidean":
            cost = cost + TIE_WEIGHT * step_norm(dq, 2)
        cost = np.where(feasible, cost, np.inf)
        return Samples(q, cost, feasible, reachable, clearance)


def infeasible_outcome(sampler: PoseSampler, samples: Samples, evaluations: int) -> StepOutcome:
    """The least bad sample and a message saying which constraint no sample meets."""
    total = samples.reachable.size
    reachable = int(np.count_nonzero(samples.reachable))
    if reachable == 0:
        return StepOutcome(
            sampler.reference,
            evaluations,
            0,
            f"no configuration: the wrist is out of reach for all {total} self-motion samples",
        )
    clear = np.where(samples.reachable, samples.clearance, -np.inf)
    index = np.unravel_index(int(np.argmax(clear)), clear.shape)
    q = samples.q[index]
    d0 = sampler.problem.min_distance
    inside = samples.reachable & np.all(
        (samples.q >= sampler.lower) & (samples.q <= sampler.upper), axis=-1
    )
    clear_ok = samples.reachable & (samples.clearance >= d0)
    reason = (
        f"no feasible configuration among {reachable} reachable self-motion samples: "
        f"{int(np.count_nonzero(clear_ok))} keep clearance >= d0 (best "
        f"{float(np.max(clear)):.4g} m), {int(np.count_nonzero(inside))} lie within the bounds, "
        "none both"
    )
    return StepOutcome(q, evaluations, 0, reason)
