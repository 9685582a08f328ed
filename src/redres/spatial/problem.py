r"""The per-pose problem for a spatial arm: pose distance, orientation angle and capsule clearance.

At pose i, with target position :math:`p_d` and rotation :math:`R_d`, from :math:`q_{i-1}`:

.. math::

    \min_q \|q - q_{i-1}\|_p \quad\text{s.t.}\quad
    \|p(q) - p_d\| \le \varepsilon_p,\;
    \theta(q) \le \varepsilon_\theta,\;
    d_{co}(q) \ge d_0 \;\forall\,\text{capsule } c,\ \text{obstacle } o,\;
    q_{lo} \le q \le q_{hi},\; |q - q_{i-1}| \le \Delta\theta,

with :math:`\theta = \angle(R^T R_d)` the rotation angle between tool and target, or, with a
free tool axis, :math:`\theta = \angle(R e_z, R_d e_z)`. With a welder's angles
(``weld``, :mod:`redres.spatial.weld_angles`) the row :math:`\theta \le \varepsilon_\theta` is
replaced by :math:`|\alpha| \le \alpha_{max}`, :math:`|\beta| \le \beta_{max}` (and the twist
:math:`|\gamma| \le \gamma_{max}` without a free axis); :math:`d_{co}` is the signed distance
of the robot capsule c from obstacle o (:mod:`redres.spatial.distances`). As for planar arms
the constraints are :math:`c(q) \le 0` in their natural units: ``[pos - eps_p, theta - eps_theta,
d0 - d_co...]``.

:class:`SpatialProblem` is a sibling of the planar problem over ``Problem``,
so the sequential strategy, its step problems and every method that only uses
``objective``/``constraints``/bounds (pattern search) work unchanged. Its first-order model is
:meth:`SpatialProblem.task_residual` (a 6-vector) with :meth:`SpatialProblem.task_jacobian`,
and :meth:`SpatialProblem.clearance_jacobian`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from redres.core.problem import Problem
from redres.core.robot import FloatArray, Robot
from redres.scenario.model import Norm
from redres.spatial import first_order
from redres.spatial.chain import SerialChain
from redres.spatial.collision_model import CollisionModel
from redres.spatial.obstacles import Obstacle, capsule_clearances
from redres.spatial.rotations import (
    axis_angle_between,
    quaternion_to_matrix,
    rotation_angle,
)
from redres.spatial.scenario import SpatialScenario
from redres.spatial.tool import with_tool
from redres.spatial.urdf import load_chain
from redres.spatial.weld_angles import WeldTolerance, weld_tolerance


@dataclass(frozen=True, eq=False)
class SpatialProblem(Problem):
    """A whole-path problem for a :class:`~redres.spatial.chain.SerialChain`.

    The fields of :class:`~redres.core.problem.Problem` keep their meaning; ``targets`` are
    ``(N, 7)`` rows ``(x, y, z, qw, qx, qy, qz)`` and ``tolerance`` holds per-component bounds
    ``(6,)`` on :meth:`task_residual` whose box lies inside the true tolerance balls
    (:math:`\\varepsilon/\\sqrt 3` per component), for methods that bound each component.

    Attributes:
        chain: the robot (also ``robot``).
        obstacles: 3-D obstacles.
        position_tolerance: :math:`\\varepsilon_p` [m].
        orientation_tolerance: :math:`\\varepsilon_\\theta` [rad].
        free_axis: rotation about the tool z-axis is free.
        weld: the travel and work angle tolerances that replace the cone (None: the cone).
        capsule_links: frame of each robot capsule ``(k,)``.
        capsule_starts, capsule_ends: capsule ends in their frames ``(k, 3)`` [m].
        capsule_radii: ``(k,)`` [m].
        collision: the collision-geometry clearance (``geometry = "collision"``), which then
            replaces the capsules (:mod:`redres.spatial.collision_model`).
        capsule_names: a name per capsule ("" unnamed; a tool body's capsule has the body's).
        capsule_shifts: per capsule, how far its radius was shifted to carry a tool body's own
            d0 (:func:`redres.spatial.tool_bodies.body_capsules`) [m]; empty: none.
    """

    kind: ClassVar[str] = "urdf"
    tolerance_region: ClassVar[Literal["box", "balls"]] = "balls"
    serial_chain_packable: ClassVar[bool] = True
    loads_compiled_code: ClassVar[bool] = True  # pinocchio, the compiled serial evaluation
    robot: Robot
    targets: FloatArray
    initial_joints: FloatArray
    tolerance: FloatArray
    min_distance: float
    norm: Norm
    step_bounds: FloatArray | None
    name: str = ""
    chain: SerialChain | None = None
    obstacles: tuple[Obstacle, ...] = ()
    position_tolerance: float = 0.0
    orientation_tolerance: float = 0.0
    free_axis: bool = False
    capsule_links: FloatArray | None = None
    capsule_starts: FloatArray | None = None
    capsule_ends: FloatArray | None = None
    capsule_radii: FloatArray | None = None
    collision: CollisionModel | None = None
    capsule_names: tuple[str, ...] = ()
    capsule_shifts: tuple[float, ...] = ()
    max_step: FloatArray | None = None
    weld: WeldTolerance | None = None

    def __post_init__(self) -> None:
        rotations = quaternion_to_matrix(np.asarray(self.targets)[:, 3:])
        object.__setattr__(self, "_target_rotations", rotations)

    @property
    def spatial_chain(self) -> SerialChain:
        assert self.chain is not None  # set by build_spatial_problem
        return self.chain

    @property
    def has_clearance(self) -> bool:
        if self.collision is not None:
            return self.collision.n_pairs > 0
        return bool(self.obstacles) and self._capsules()[0].size > 0

    @property
    def clearance_floors(self) -> FloatArray | float:
        """d0 [m] of each clearance row (a scalar when every row has the same)."""
        return self.min_distance if self.collision is None else self.collision.floors

    def clearance_pair_names(self) -> list[str]:
        """What each clearance row measures: ``"forearm_link and 'fixture'"``."""
        if self.collision is not None:
            return list(self.collision.labels)
        links = self._capsules()[0]
        names = []
        for k, link in enumerate(links):
            owner = "base" if link == 0 else f"link {link}"
            named = self.capsule_names[k] if k < len(self.capsule_names) else ""
            for obstacle in self.obstacles:
                if named:  # a tool body: the pair as the verifier names it
                    names.append(f"{named} and {obstacle.name!r}")
                else:
                    names.append(f"capsule {k + 1} ({owner}) and {obstacle.name!r}")
        return names

    def clearance_shifts(self) -> FloatArray | float:
        """A tool body's row: its capsule's radius shift (clearance and d0 + shift are the
        body's own figures); 0 for every other row (capsule-major, as :meth:`clearances`)."""
        if self.collision is not None or not any(self.capsule_shifts):
            return 0.0
        per_capsule = np.zeros(self._capsules()[0].size)
        per_capsule[: len(self.capsule_shifts)] = self.capsule_shifts
        return np.repeat(per_capsule, len(self.obstacles))

    def binding_pair(self, clearances: FloatArray) -> str:
        """The name of the pair nearest to (or deepest past) its own d0 (rows may differ:
        self-collision pairs have theirs); ``""`` without pairs."""
        values = np.asarray(clearances, dtype=float).reshape(-1)
        names = self.clearance_pair_names() if values.size else []
        if len(names) != values.size or not names:
            return ""
        return names[int(np.argmin(values - self.clearance_floors))]

    def _capsules(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        empty = np.zeros((0, 3))
        links = self.capsule_links if self.capsule_links is not None else np.zeros(0, int)
        starts = self.capsule_starts if self.capsule_starts is not None else empty
        ends = self.capsule_ends if self.capsule_ends is not None else empty
        radii = self.capsule_radii if self.capsule_radii is not None else np.zeros(0)
        return links, starts, ends, radii

    def _target_rotation(self, target: FloatArray) -> FloatArray:
        target = np.asarray(target, dtype=float)
        if target.ndim != 1:
            return quaternion_to_matrix(target[..., 3:])
        # One pose's rotation is asked for at every evaluation of its step: remember it.
        memo: dict[bytes, FloatArray] = self.__dict__.setdefault("_rotation_memo", {})
        key = target.tobytes()
        found = memo.get(key)
        if found is None:
            found = quaternion_to_matrix(target[3:])
            found.flags.writeable = False
            if len(memo) >= 4096:
                memo.clear()
            memo[key] = found
        return found

    # -- errors -----------------------------------------------------------------------------
    def task_errors(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Position distance [m] and orientation angle [rad] ``(..., 2)`` (module docstring)."""
        return self._errors(q, target)[0]

    def _errors(self, q: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """:meth:`task_errors` and the welder's angles ``|α|, |β| (, |γ|)`` (None without)."""
        rot, pos = self.spatial_chain.tip_transform(q)
        target = np.asarray(target, dtype=float)
        position = np.linalg.norm(pos - target[..., :3], axis=-1)
        desired = self._target_rotation(target)
        if self.free_axis:
            angle = axis_angle_between(rot[..., :, 2], desired[..., :, 2])
        else:
            angle = rotation_angle(rot, desired)
        weld = None if self.weld is None else self.weld.errors(rot, desired, target)
        return np.stack([position, angle], axis=-1), weld

    def weld_errors(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """The welder's angles ``|α|, |β|`` (and ``|γ|`` without a free axis) ``(..., k)``
        [rad] (:mod:`redres.spatial.weld_angles`); only for a problem with ``weld``."""
        weld = self._errors(q, target)[1]
        assert weld is not None, "a problem without travel and work angles"
        return weld

    @property
    def orientation_radius(self) -> float:
        """The largest orientation angle [rad] of :meth:`task_errors` a configuration meeting
        its pose can have: the tolerance, or with a welder's angles their box's outer angle."""
        return self.orientation_tolerance if self.weld is None else self.weld.outer_angle

    def pose_errors(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Same as :meth:`task_errors` (the planar per-axis form has no spatial meaning)."""
        return self.task_errors(q, target)

    @property
    def task_tolerances(self) -> tuple[float, float]:
        return self.position_tolerance, self.orientation_tolerance

    def reach_shortfall(self, target: FloatArray) -> float:
        """How far [m] the target position lies outside the ball the tip can reach (0 inside).

        The ball (:meth:`SerialChain.reach_ball`) ignores orientation and joint limits of
        revolute joints, so a positive shortfall is certain, a zero one proves nothing.
        """
        center, radius = self.spatial_chain.reach_ball()
        distance = float(np.linalg.norm(np.asarray(target[:3], dtype=float) - center))
        return max(0.0, distance - radius) if np.isfinite(radius) else 0.0

    # -- clearance --------------------------------------------------------------------------
    def capsule_segments(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """World ends ``(..., k, 3)`` [m] of the robot capsules at q."""
        links, starts, ends, _ = self._capsules()
        chain = self.spatial_chain
        both = chain.link_points(q, np.concatenate([links, links]), np.vstack([starts, ends]))
        k = links.size
        return both[..., :k, :], both[..., k:, :]

    def clearances(self, q: FloatArray) -> FloatArray:
        """Signed clearance of every capsule from every obstacle, capsule-major ``(..., k*o)``."""
        if self.collision is not None:
            return self.collision.clearances(q)
        _, _, _, radii = self._capsules()
        if not self.obstacles or radii.size == 0:
            return np.zeros(np.shape(q)[:-1] + (0,))
        a, b = self.capsule_segments(q)
        values = capsule_clearances(a, b, radii, self.obstacles)
        return values.reshape(values.shape[:-2] + (-1,))

    def clear_of(self, q: FloatArray, floor: FloatArray | float) -> np.ndarray:
        """Whether configurations ``(..., n)`` keep every clearance row at ``floor`` [m] (a
        scalar or one per row): ``np.all(clearances(q) >= floor, axis=-1)``, with the collision
        geometry's fewer distance queries (:meth:`CollisionModel.clear_of`)."""
        if self.collision is not None:
            return self.collision.clear_of(q, floor)
        return np.all(self.clearances(q) >= floor, axis=-1)

    def constraints(self, q: FloatArray, target: FloatArray) -> FloatArray:
        """Constraints ``c(q) <= 0`` ``(..., 2 + k*o)``: task errors minus tolerances, d0 - d;
        with a welder's angles ``(..., 1 + w + k*o)``: position, then each angle
        (:meth:`weld_errors`) minus its limit, then d0 - d."""
        return self.check(q, target)[2]

    def check(self, q: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`task_errors`, :meth:`clearances` and :meth:`constraints` at once."""
        task, weld = self._errors(q, target)
        clearances = self.clearances(q)
        if weld is None or self.weld is None:
            pose_rows = task - np.array(self.task_tolerances)
        else:
            position = task[..., :1] - self.position_tolerance
            pose_rows = np.concatenate([position, weld - self.weld.limits], axis=-1)
        constraints = np.concatenate([pose_rows, self.clearance_floors - clearances], axis=-1)
        return task, clearances, constraints

    # -- first-order model for Jacobian methods ---------------------------------------------
    def task_residual(self, q: FloatArray, target: FloatArray) -> FloatArray:
        r"""Signed error ``(6,)`` of one configuration: :math:`(p_d - p, e_R)` [m, rad].

        :math:`e_R` is the rotation vector taking the tool to the target orientation
        (:func:`~redres.spatial.rotations.rotation_error_vector`); with a free axis it is
        :math:`\theta\,\widehat{z \times z_d}`, which has no component along the tool axis;
        with a welder's angles it is :math:`-(\alpha, \beta, \gamma)` (γ = 0 with a free axis),
        which :attr:`tolerance` bounds exactly.
        To first order :math:`\dot r = -J_{task}\dot q` is reversed: moving by
        :math:`J^+ r` reduces r. Computed by :func:`redres.spatial.first_order.residual`.
        """
        return first_order.residual(self, q, target)

    def task_jacobian(self, q: FloatArray, target: FloatArray | None = None) -> FloatArray:
        """Jacobian ``(6, n)`` paired with :meth:`task_residual`: the geometric one, with the
        angular rows projected off the tool axis when that axis is free; with a welder's angles
        the rows of the angles (which need the pose ``target``)."""
        return first_order.tip_jacobian(self, q, target)

    def first_order(
        self, q: FloatArray, target: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """:meth:`task_residual`, :meth:`task_jacobian` and :meth:`clearance_jacobian` at once
        (one forward-kinematics pass, :mod:`redres.spatial.first_order`)."""
        return first_order.first_order(self, q, target)

    def target_rotation(self, target: FloatArray) -> FloatArray:
        """The target's rotation matrix ``(3, 3)`` (remembered per pose)."""
        return self._target_rotation(target)

    def clearance_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        r"""Clearances ``(c,)`` [m] and their Jacobian ``(c, n)`` [m/rad] at one configuration.

        Rows are capsule-major, as :meth:`clearances`. For capsule c and obstacle o the
        gradient is :math:`\hat u^\top J(x_c)` with :math:`x_c = a + t^*(b - a)` the
        capsule-axis point closest to the obstacle's core and :math:`\hat u` the unit direction
        from the core's nearest point to it (envelope theorem). :math:`t^*` is closed-form for
        spheres, :math:`\mathrm{clip}((c - a)\cdot(b - a)/\|b - a\|^2, 0, 1)`, closed-form
        for capsules (closest points of two segments) and exact for boxes (candidate
        enumeration); for cylinders a grid and golden-section search (each shape's
        ``capsule_contact``, which gives value, witness and gradient from one evaluation).
        One forward-kinematics pass serves values and Jacobian.
        """
        q = np.asarray(q, dtype=float)
        if self.collision is not None:
            return self.collision.clearance_jacobian(q)
        links, starts, ends, radii = self._capsules()
        n = self.n_joints
        if not self.obstacles or radii.size == 0:
            return np.zeros(0), np.zeros((0, n))
        chain = self.spatial_chain
        rot, pos = chain.frames(q)
        frame_rot, frame_pos = rot[links], pos[links]
        a = frame_pos + (frame_rot @ starts[:, :, None])[:, :, 0]
        b = frame_pos + (frame_rot @ ends[:, :, None])[:, :, 0]
        # One evaluation per shape gives the value, the witness point and the gradient.
        contacts = [obstacle.capsule_contact(a, b, radii) for obstacle in self.obstacles]
        values = np.stack([c[0] for c in contacts], axis=1)  # (k, o)
        x_all = np.stack([c[1] for c in contacts], axis=1)  # (k, o, 3)
        u_all = np.stack([c[2] for c in contacts], axis=1)
        rows = chain.directional_point_jacobian(
            q, np.repeat(links, len(self.obstacles)), x_all.reshape(-1, 3), u_all.reshape(-1, 3)
        )
        return values.reshape(-1), rows


def build_spatial_problem(scenario: SpatialScenario) -> SpatialProblem:
    """The problem of a spatial scenario: the chain loaded from its URDF, capsules assembled.

    Robot capsules, in this order: one per link with a radius in ``link_radii`` (its default
    segment), the explicit ``capsules``, then every control point as a capsule of zero length
    and radius.
    """
    spec = scenario.robot
    chain = with_tool(load_chain(spec.urdf_path, spec.base_link, spec.tip_link), spec.tool)
    starts, ends = chain.link_segments()
    clearance = scenario.clearance
    links: list[int] = []
    a: list[FloatArray] = []
    b: list[FloatArray] = []
    radii: list[float] = []
    names: list[str] = []
    shifts: list[float] = []
    for k, radius in enumerate(clearance.link_radii):
        links.append(k + 1)
        a.append(starts[k])
        b.append(ends[k])
        radii.append(radius)
        names.append("")
        shifts.append(0.0)
    for capsule in clearance.capsules:
        links.append(capsule.link)
        a.append(np.array(capsule.start))
        b.append(np.array(capsule.end))
        radii.append(capsule.radius)
        names.append(capsule.name)
        shifts.append(capsule.shift)
    for link, fraction in clearance.control_points:
        point = starts[link - 1] + fraction * (ends[link - 1] - starts[link - 1])
        links.append(link)
        a.append(point)
        b.append(point)
        radii.append(0.0)
        names.append("")
    collision = None
    if clearance.collision is not None:
        collision = CollisionModel(
            spec.urdf_path,
            chain,
            clearance.collision,
            scenario.obstacles,
            exact_meshes=clearance.mesh_as == "mesh",
            margin=clearance.broad_phase_margin,
        )
    eps_p = scenario.tolerance.position
    eps_r = scenario.tolerance.orientation
    step_bounds = scenario.solver.step_bounds
    targets = np.asarray(scenario.targets, dtype=float)
    weld = weld_tolerance(scenario, targets)
    tolerance = np.array([eps_p] * 3 + [eps_r] * 3) / np.sqrt(3.0)
    if weld is not None:  # the angles' own box; a free twist's row is 0 (any bound holds)
        twist = np.pi if weld.twist is None else weld.twist
        tolerance[3:] = [weld.travel, weld.work, twist]
    return SpatialProblem(
        robot=chain,
        targets=targets,
        initial_joints=scenario.initial_joints(),
        tolerance=tolerance,
        min_distance=clearance.min_distance,
        norm=scenario.solver.norm,
        step_bounds=None if step_bounds is None else np.array(step_bounds),
        name=scenario.name,
        chain=chain,
        obstacles=scenario.obstacles,
        position_tolerance=eps_p,
        orientation_tolerance=eps_r,
        free_axis=scenario.tolerance.free_axis,
        capsule_links=np.array(links, dtype=int),
        capsule_starts=np.array(a).reshape(-1, 3),
        capsule_ends=np.array(b).reshape(-1, 3),
        capsule_radii=np.array(radii, dtype=float),
        collision=collision,
        capsule_names=tuple(names),
        capsule_shifts=tuple(shifts),
        max_step=scenario.solver.max_step_array(),
        weld=weld,
    )
