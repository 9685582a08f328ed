r"""What every solver sees: a whole-path problem and its per-pose step problems.

At pose i, with the previous configuration :math:`q_{i-1}` and the target :math:`x_{d,i}`,
the step problem is

.. math::

    \min_q \; \|q - q_{i-1}\|_p \quad \text{s.t.} \quad c(q) \le 0,\;
    q_{lo} \le q \le q_{hi},\; |q - q_{i-1}| \le \Delta\theta,

where :math:`c` stacks the task constraints (the pose within its tolerance) and the
clearance constraints (:math:`d_0 - d_k(q)` [m]) in their natural units. Each robot kind
(``core.kinds``) has its own :class:`Problem`: :class:`redres.planar.problem.PlanarProblem`
and :class:`redres.spatial.problem.SpatialProblem` are siblings, and a solver that only uses
what this module declares works on both.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, cast

import numpy as np

from redres.core.robot import FloatArray, Robot

Norm = Literal[1, 2, "inf"]
"""The norm of one joint step: the 1-norm, the Euclidean norm or the largest joint's change."""

NORM_CODES: dict[Norm, int] = {1: 1, 2: 2, "inf": 0}
"""The step norm as the integer the compiled kernels take."""


def step_norm(dq: FloatArray, norm: Norm) -> FloatArray:
    """Norm of joint steps ``(..., n)`` along the last axis: 1, 2 or ``"inf"``."""
    a = np.abs(dq)
    if norm == 1:
        return np.sum(a, axis=-1)
    if norm == 2:
        return np.sqrt(np.sum(a * a, axis=-1))
    return np.max(a, axis=-1)


class Problem(ABC):
    """A whole-path problem: robot, targets ``(N, m)``, start, norm, step box, constraints.

    Concrete problems are frozen dataclasses holding these attributes:

    Attributes:
        kind: the robot kind's name (:mod:`redres.core.kinds`), ``"planar"`` or ``"urdf"``.
        robot: the robot model (:class:`~redres.core.robot.Robot`).
        targets: poses 1..N, one row each, in the kind's pose layout.
        initial_joints: configuration before pose 1 [rad].
        tolerance: per-component bounds of the task constraints (the kind says which).
        min_distance: clearance d0 [m].
        norm: step norm p.
        step_bounds: per-step box half-widths :math:`\\Delta\\theta` [rad] or ``None``: a
            search box, used by the methods that impose it
            (:attr:`~redres.core.plan.RunPlan.imposes_step_box`).
        max_step: the step limit :math:`|q_{i,j} - q_{i-1,j}| \\le s_j` [rad] (continuous
            joints' steps taken mod 2π) or ``None``: a constraint of the problem, imposed by
            every method and checked by every verifier whatever the method.
        name: scenario name.
    """

    kind: ClassVar[str]
    tolerance_region: ClassVar[Literal["box", "balls"]] = "box"
    """The shape of a pose's tolerance set: a box on the task components (``tolerance``), or a
    ball on the position and one on the orientation (the spatial kind's)."""
    serial_chain_packable: ClassVar[bool] = False
    """Its robot is a serial chain the compiled serial-chain evaluation can pack
    (:mod:`redres.solvers.pattern_search.serial_kernel` checks the obstacles and the numbers)."""
    loads_compiled_code: ClassVar[bool] = False
    """Its evaluations load compiled code on first use (a spatial arm's pinocchio model), so a
    run loads it before the solve (:mod:`redres.methods.kernel_load`)."""
    robot: Robot
    targets: FloatArray
    initial_joints: FloatArray
    tolerance: FloatArray
    min_distance: float
    norm: Norm
    step_bounds: FloatArray | None
    name: str
    max_step: FloatArray | None = None

    @property
    def n_poses(self) -> int:
        return int(self.targets.shape[0])

    @property
    def n_joints(self) -> int:
        return self.robot.n_joints

    @property
    @abstractmethod
    def has_clearance(self) -> bool:
        """Whether any clearance constraint applies."""

    @abstractmethod
    def task_errors(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Position error [m] and orientation error [rad] ``(..., 2)``, as
        :attr:`task_tolerances`."""

    @property
    @abstractmethod
    def task_tolerances(self) -> tuple[float, float]:
        """Tolerances of :meth:`task_errors`: position [m], orientation [rad]."""

    @abstractmethod
    def clearances(self, q: FloatArray) -> FloatArray:
        """Every clearance term of ``q``, ``(..., c)`` [m]."""

    @abstractmethod
    def check(self, q: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`task_errors`, :meth:`clearances` and :meth:`constraints` of ``q`` at once."""

    def constraints(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Nonlinear constraints ``c(q) <= 0``, shape ``(..., t + c)`` (module docstring)."""
        return self.check(q, target)[2]

    @abstractmethod
    def task_residual(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Signed task residual r ``(m,)`` at one configuration; ``tolerance`` bounds each
        component (the first-order model, with :meth:`task_jacobian`)."""

    @abstractmethod
    def task_jacobian(self, q: FloatArray, target: FloatArray | None = None) -> FloatArray:
        """Jacobian J ``(m, n)`` paired with :meth:`task_residual`: :math:`\\dot r = -J \\dot q`
        (moving by :math:`J^+ r` reduces r). ``target``: the pose, for a residual measured in
        the pose's own frame (a welder's angles); other problems ignore it."""

    @abstractmethod
    def clearance_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Clearances ``(c,)`` [m] and their Jacobian ``(c, n)`` [m/rad] at one configuration,
        in the order of :meth:`clearances`."""

    def first_order(
        self, q: FloatArray, target: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Task residual, task Jacobian, clearances and their Jacobian at one configuration
        (a kind may compute the four in one pass)."""
        clearances, jacobian = self.clearance_jacobian(q)
        return self.task_residual(q, target), self.task_jacobian(q, target), clearances, jacobian

    def reach_shortfall(self, target: FloatArray) -> float:
        """How far [m] the target lies outside the arm's reach (0 if inside or unknown)."""
        return 0.0

    def packed_circles(self) -> tuple[FloatArray, FloatArray] | None:
        """Obstacles as circle centres ``(o, 2)`` and radii ``(o,)`` [m], the packed form the
        planar compiled kernels take; ``None`` where they do not apply (another kind, another
        shape), and the methods take their NumPy paths."""
        return None

    def clearance_pair_names(self) -> list[str]:
        """A name per entry of :meth:`clearances` (robot part and obstacle), or ``[]`` where
        the kind does not name them."""
        return []

    @property
    def clearance_floors(self) -> FloatArray | float:
        """d0 [m] of each clearance row (a scalar when every row has the same)."""
        return self.min_distance

    def clearance_shifts(self) -> FloatArray | float:
        """What to add to a clearance row and its d0 for the figures a user reads [m]: 0,
        except for rows the problem shifts so that one d0 serves them (a URDF arm's tool body
        in capsule geometry, :mod:`redres.spatial.tool_bodies`)."""
        return 0.0

    def binding_pair(self, clearances: FloatArray) -> str:
        """The name of the pair nearest its own d0 in one configuration's ``clearances``, or
        ``""`` when the pairs are not named."""
        values = np.asarray(clearances, dtype=float).reshape(-1)
        # Asked at every pose's record, the names of a (frozen) problem never change.
        memo: dict[str, list[str]] = self.__dict__.setdefault("_pair_names_memo", {})
        if values.size and "names" not in memo:
            memo["names"] = self.clearance_pair_names()
        names = memo["names"] if values.size else []
        if len(names) != values.size or not names:
            return ""
        return names[int(np.argmin(values - self.clearance_floors))]

    def first_poses(self, count: int) -> Problem:
        """The same problem over its first ``count`` poses only."""
        # Every concrete problem is a frozen dataclass (module docstring).
        shorter: Problem = dataclasses.replace(cast(Any, self), targets=self.targets[:count])
        return shorter

    def step_box(self, use_box: bool = True) -> FloatArray | None:
        """Half-widths ``(n,)`` [rad] of the box every step keeps: the step limit
        (:attr:`max_step`, always) intersected with the search box (``step_bounds``, when
        ``use_box``); ``None`` when neither applies."""
        box = self.step_bounds if use_box else None
        if self.max_step is None:
            return None if box is None else np.asarray(box, dtype=float)
        limit = np.asarray(self.max_step, dtype=float)
        return limit if box is None else np.minimum(np.asarray(box, dtype=float), limit)

    def search_box(self, q_prev: FloatArray, use_box: bool = True) -> tuple[FloatArray, FloatArray]:
        """Bounds of the step: joint limits intersected with ``q_prev ± step_box(use_box)``
        [rad] (:meth:`step_box`)."""
        lower = np.full(self.n_joints, -np.inf)
        upper = np.full(self.n_joints, np.inf)
        box = self.step_box(use_box)
        if box is not None:
            lower = q_prev - box
            upper = q_prev + box
        limits = self.robot.joint_limits
        if limits is not None:
            lower = np.maximum(lower, limits[:, 0])
            upper = np.minimum(upper, limits[:, 1])
        return lower, upper

    def step(self, index: int, q_prev: FloatArray, use_box: bool = True) -> StepProblem:
        """The step problem of pose ``index`` (1-based) from ``q_prev``: within the joint
        limits and the step limit, and the search box when ``use_box``."""
        lower, upper = self.search_box(np.asarray(q_prev, dtype=float), use_box)
        return StepProblem(self, index, self.targets[index - 1], np.asarray(q_prev), lower, upper)


@dataclass(frozen=True)
class StepProblem:
    """One pose of the sequential strategy: objective, constraints and bounds."""

    problem: Problem
    index: int
    target: FloatArray
    q_prev: FloatArray
    lower: FloatArray
    upper: FloatArray

    def objective(self, q: FloatArray) -> FloatArray:
        """Step cost :math:`\\|q - q_{i-1}\\|_p`, shape ``(...)`` [rad]."""
        return step_norm(np.asarray(q) - self.q_prev, self.problem.norm)

    def constraints(self, q: FloatArray) -> FloatArray:
        """Nonlinear constraints ``c(q) <= 0``, shape ``(..., t + c)``."""
        return self.problem.constraints(q, self.target)

    def in_bounds(self, q: FloatArray) -> np.ndarray:
        """Whether configurations ``(..., n)`` lie in the bounds."""
        # The method, not np.all: its Python wrapper costs more than the test of 4 joints.
        return np.asarray(((q >= self.lower) & (q <= self.upper)).all(axis=-1))

    def is_feasible(self, q: FloatArray) -> bool:
        """Strict feasibility of one configuration: every constraint ``<= 0`` and in bounds."""
        return self.check(q)[2]

    def check(self, q: FloatArray) -> tuple[FloatArray, FloatArray, bool]:
        """Task errors, clearances (:meth:`Problem.check`) and :meth:`is_feasible` of one
        configuration, the kinematics computed once."""
        task, clearances, constraints = self.problem.check(q, self.target)
        return task, clearances, bool((constraints <= 0.0).all() and self.in_bounds(q))
