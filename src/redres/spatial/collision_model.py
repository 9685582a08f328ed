r"""Clearance from collision geometry: the URDF's own elements, scene obstacles, self-collision.

The solver side of ``[clearance] geometry = "collision"``. A pinocchio ``GeometryModel`` (the
``collision`` extra: pin, coal) holds the robot's ``<collision>`` elements on their joints and
the obstacles on the universe; meshes are convex hulls (``mesh_as = "convex_hull"``, coal's
qhull: :math:`d_{hull} \le d_{mesh}`, conservative) or exact BVH models (``mesh_as = "mesh"``).

For a configuration q every pair p of :class:`~redres.spatial.collision_pairs.PairSet` gets the
clearance :math:`c_p(q) = \min(d_p(q), d_{0,p} + m)` [m]: coal's signed distance, capped a
margin m (``broad_phase_margin``) above the pair's d0. A pair that far away cannot bind, and
the cap makes the value independent of how it was found (continuous, the same for one
configuration or a batch):

* **broad phase**: for one configuration with convex hulls, coal's collision test with a
  security margin of :math:`d_{0,p} + m` (every pair in pinocchio's C++ loop: bounding
  volumes, then GJK stopped as soon as it proves the gap) picks the pairs that may lie below
  their cap. With exact meshes, where that test traverses BVH trees, and for batches of
  configurations (:data:`BATCHED_BOUNDS_FROM`), a capsule fixed on each element's chain frame
  holds the element (batched over configurations with the chain's numpy forward
  kinematics); its distance to the obstacle (the shape's ``broad_phase_distance``) or to the
  other element's capsule is a lower bound :math:`\ell_p \le d_p` where it is positive (all
  that matters: caps are), and pairs with :math:`\ell_p \ge d_{0,p} + m` are capped without
  a distance query. The bounds of a batch are one compiled loop over configurations and
  pairs where numba is installed (:mod:`redres.spatial.broad_phase`);
* **narrow phase**: the other pairs get coal's signed distance with witness points
  :math:`p_1` (on the robot element) and :math:`p_2`, normal :math:`\hat n` from 1 to 2.

Gradients (envelope theorem, the witness points held on their bodies):
:math:`\partial d / \partial q = -\hat n^\top J(p_1)` for an obstacle pair and
:math:`\hat n^\top (J(p_2) - J(p_1))` for a link pair, with the point Jacobians of the chain
(:meth:`~redres.spatial.chain.SerialChain.point_jacobian_from_frames`). Capped pairs get a
zero row: they are inactive by the margin.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from redres.core.robot import FloatArray
from redres.errors import MissingExtraError
from redres.spatial.broad_phase import CapsuleBounds, hull_points
from redres.spatial.chain import SerialChain
from redres.spatial.collision_pairs import PairSet
from redres.spatial.meshes import bvh_model, convex_hull, import_coal, tighten
from redres.spatial.robot_geometry import GeometryError, LinkGeometry, bounding_capsule
from redres.spatial.shapes.base import SpatialShape

BATCHED_BOUNDS_FROM = 16
"""From this many configurations a batch takes the capsule broad phase, hulls or not: with the
compiled bounds, 16 configurations of ``ur5-cell`` cost about 35 % less CPU so than coal's
margin test one configuration at a time, 64 about half (8 about the same)."""


BOUND_SLACK = 1e-6
"""[m] by which a broad-phase bound must clear a floor for :meth:`CollisionModel.clear_of` to
skip coal's distance (the bounds hold exactly, their arithmetic differs from coal's in the last
bits, and a configuration a solver pushed onto d0 sits right there)."""


def import_pinocchio() -> Any:
    """The ``pinocchio`` module, or :class:`MissingExtraError` naming the ``collision`` extra."""
    try:
        import pinocchio
    except ImportError:
        raise MissingExtraError("pin", "collision", "collision geometry") from None
    return pinocchio


def element_geometry(element: LinkGeometry, exact: bool) -> Any:
    """The coal geometry of a robot element (hull of a mesh unless ``exact``)."""
    coal = import_coal()
    if element.kind == "mesh":
        builder = bvh_model if exact else convex_hull
        return builder(element.vertices, element.faces)
    if element.kind == "box":
        return coal.Box(*element.size)
    if element.kind == "cylinder":
        return coal.Cylinder(element.size[0], element.size[1])
    if element.kind == "capsule":
        return coal.Capsule(element.size[0], element.size[1])
    return coal.Sphere(element.size[0])


class CollisionModel:
    """Clearances and their Jacobian for one scenario's collision geometry (module docstring).

    Args:
        urdf_path: the URDF (pinocchio builds its kinematic model from it).
        chain: the solver's chain (broad phase and Jacobians).
        pair_set: elements, their chain frames and the pairs.
        obstacles: the scene obstacles (base frame).
        exact_meshes: ``mesh_as = "mesh"``.
        margin: broad-phase margin m [m].
        broad_phase: ``"margin_test"`` or ``"capsules"``; by default the first with hulls,
            the second with exact meshes (module docstring).
    """

    def __init__(
        self,
        urdf_path: str,
        chain: SerialChain,
        pair_set: PairSet,
        obstacles: tuple[SpatialShape, ...],
        *,
        exact_meshes: bool = False,
        margin: float = 0.05,
        broad_phase: str | None = None,
    ) -> None:
        pin = import_pinocchio()
        self._pin = pin
        self.chain = chain
        self.pair_set = pair_set
        self.margin = float(margin)
        model = pin.buildModelFromUrdf(urdf_path)
        # Joints outside the chain hold their zero (neutral) values, as the solver's and the
        # verifier's kinematics have them: lock them, so a base below one (a Fetch's torso
        # lift) is fixed to the root of the model the geometry rides on.
        outside = [
            k for k in range(1, model.njoints) if model.names[k] not in set(chain.joint_names)
        ]
        if outside:
            model = pin.buildReducedModel(model, outside, pin.neutral(model))
        data = model.createData()
        base_id = model.getFrameId(chain.base_link)
        if model.frames[base_id].parentJoint != 0:
            raise GeometryError(
                f"{urdf_path}: base link {chain.base_link!r} moves with a joint above it; "
                "collision geometry needs a base fixed to the URDF's root"
            )
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        world_base = np.asarray(data.oMf[base_id].homogeneous)
        self._base_world = np.linalg.inv(world_base)
        self._q_index, self._q_cos = self._joint_slots(model, chain)
        self._q0 = pin.neutral(model)
        geom = pin.GeometryModel()
        ends_a, ends_b, radii, hulls = [], [], [], []
        for element in pair_set.elements:
            frame_id = model.getFrameId(element.link, pin.BODY)
            frame = model.frames[frame_id]
            placement = frame.placement * pin.SE3(element.origin)
            geometry = element_geometry(element, exact_meshes)
            geom.addGeometryObject(
                pin.GeometryObject(element.name, frame.parentJoint, frame_id, placement, geometry)
            )
            # Bounding capsule in the chain frame the element rides on: the joint's frame, or
            # for elements on the root (joint 0) the base frame, which may sit off the root.
            points = element.local_points()
            a, b, radius = bounding_capsule(points)
            a, b = frame.placement.act(a), frame.placement.act(b)
            to_chain = np.asarray(frame.placement.homogeneous)
            if frame.parentJoint == 0:
                a = self._base_world[:3, :3] @ a + self._base_world[:3, 3]
                b = self._base_world[:3, :3] @ b + self._base_world[:3, 3]
                to_chain = self._base_world @ to_chain
            hulls.append(hull_points(points) @ to_chain[:3, :3].T + to_chain[:3, 3])
            ends_a.append(a)
            ends_b.append(b)
            radii.append(radius)
        n_elements = len(pair_set.elements)
        for k, obstacle in enumerate(obstacles):
            geometry, pose = obstacle.coal_geometry(exact_meshes)
            placement = pin.SE3(world_base @ pose)
            geom.addGeometryObject(pin.GeometryObject(f"obstacle {k}", 0, 0, placement, geometry))
        for pair in pair_set.pairs:
            second = n_elements + pair.second if pair.with_obstacle else pair.second
            geom.addCollisionPair(pin.CollisionPair(pair.first, second))
        self._model, self._data, self._geom = model, data, geom
        self._gdata = pin.GeometryData(geom)
        for request in self._gdata.distanceRequests:
            tighten(request)
        self.floors = np.array([p.min_distance for p in pair_set.pairs], dtype=float)
        self.caps = self.floors + self.margin
        for request, cap in zip(self._gdata.collisionRequests, self.caps, strict=True):
            request.security_margin = float(cap)  # "in collision" = closer than d0 + m
            request.num_max_contacts = 1
        self._results = list(self._gdata.collisionResults)
        self._cap_list = [float(c) for c in self.caps]
        # Which broad phase: coal's margin test is cheap on convex shapes and dear on BVH
        # meshes, where the capsule bounds (batched) win (benchmarks/bench_collision.py).
        choice = broad_phase or ("capsules" if exact_meshes else "margin_test")
        if choice not in ("margin_test", "capsules"):
            raise ValueError(f"broad_phase must be 'margin_test' or 'capsules', not {choice!r}")
        self._margin_test = choice == "margin_test"
        self._frames = np.array(pair_set.frames, dtype=int)
        self._local_a = np.array(ends_a).reshape(-1, 3)
        self._local_b = np.array(ends_b).reshape(-1, 3)
        self._radii = np.array(radii, dtype=float)
        self._first = np.array([p.first for p in pair_set.pairs], dtype=int)
        self._second = np.array([p.second for p in pair_set.pairs], dtype=int)
        self._with_obstacle = np.array([p.with_obstacle for p in pair_set.pairs], dtype=bool)
        self.labels = tuple(p.label for p in pair_set.pairs)
        self._bounds = CapsuleBounds(
            self._frames, self._local_a, self._local_b, self._radii, pair_set.pairs, obstacles
        )
        self._bounds.hold_points(tuple(hulls))
        self._exact_meshes = exact_meshes

    @staticmethod
    def _joint_slots(model: Any, chain: SerialChain) -> tuple[np.ndarray, np.ndarray]:
        """Where each chain joint sits in pinocchio's q: an index, and whether it is (cos, sin)."""
        index, as_cos = [], []
        for name in chain.joint_names:
            joint = model.joints[model.getJointId(name)]
            index.append(joint.idx_q)
            as_cos.append(joint.nq == 2)  # continuous joints are stored as (cos q, sin q)
        return np.array(index, dtype=int), np.array(as_cos, dtype=bool)

    def pin_configuration(self, q: FloatArray) -> FloatArray:
        """pinocchio's configuration vector of a chain configuration ``(n,)``."""
        out = self._q0.copy()
        if not self._q_cos.any():
            out[self._q_index] = q
            return out
        for k, (i, as_cos) in enumerate(zip(self._q_index, self._q_cos, strict=True)):
            if as_cos:
                out[i], out[i + 1] = np.cos(q[k]), np.sin(q[k])
            else:
                out[i] = q[k]
        return out

    def pin_configurations(self, q: FloatArray) -> FloatArray:
        """pinocchio's configuration vectors ``(B, nq)`` of chain configurations ``(B, n)``."""
        out = np.tile(self._q0, (q.shape[0], 1))
        plain = ~self._q_cos
        out[:, self._q_index[plain]] = q[:, plain]
        out[:, self._q_index[~plain]] = np.cos(q[:, ~plain])
        out[:, self._q_index[~plain] + 1] = np.sin(q[:, ~plain])
        return out

    @property
    def n_pairs(self) -> int:
        return len(self.labels)

    def lower_bounds(self, rot: FloatArray, pos: FloatArray) -> FloatArray:
        r"""Broad-phase bounds :math:`\ell_p \le d_p` ``(B, P)`` [m] from chain frames: each
        element's bounding capsule against the obstacle or the other element's capsule
        (:class:`redres.spatial.broad_phase.CapsuleBounds`)."""
        return self._bounds(rot, pos)

    def _narrow(self, q: FloatArray, pairs: np.ndarray, placed: bool = False) -> list[Any]:
        """coal's signed distance of ``pairs`` at q (``placed``: the geometry is already there)."""
        pin = self._pin
        if not placed:
            pin.updateGeometryPlacements(
                self._model, self._data, self._geom, self._gdata, self.pin_configuration(q)
            )
        return [pin.computeDistance(self._geom, self._gdata, int(p)) for p in pairs]

    def candidates_by_margin_test(self, q: FloatArray) -> np.ndarray:
        """Pairs ``(k,)`` of one configuration that coal cannot prove farther than
        :math:`d_{0,p} + m` apart (its collision test with that security margin, all pairs in
        pinocchio's C++ loop): the broad phase of a single configuration."""
        self._pin.computeCollisions(
            self._model, self._data, self._geom, self._gdata, self.pin_configuration(q), False
        )
        return np.array([r.isCollision() for r in self._results], dtype=bool)

    def clearances(self, q: FloatArray) -> FloatArray:
        r"""Clearance ``(..., P)`` [m] of every pair, :math:`\min(d_p, d_{0,p} + m)` (module
        docstring), pairs in order."""
        q = np.asarray(q, dtype=float)
        if q.ndim == 1 and self._margin_test:  # the solvers' case: no batch bookkeeping
            return self._one(q)
        flat = q.reshape(-1, q.shape[-1])
        values = np.tile(self.caps, (flat.shape[0], 1))
        if self._margin_test and flat.shape[0] < BATCHED_BOUNDS_FROM:
            for b, qb in enumerate(flat):
                values[b] = self._one(qb)
            return values.reshape(q.shape[:-1] + (self.n_pairs,))
        # A batch: the capsule bounds of every configuration at once (a few array operations
        # for the whole batch) leave about as few pairs to coal as its margin test does one
        # configuration at a time; the values are the same either way (both are lower bounds).
        rot, pos = self.chain.frames(flat)
        rows, pairs = np.nonzero(self.lower_bounds(rot, pos) < self.caps)
        if rows.size:  # the elements' own points, for the pairs their capsules leave open
            closer = self._bounds.tighter(rot, pos, rows, pairs) < self.caps[pairs]
            rows, pairs = rows[closer], pairs[closer]
        if rows.size:
            # Plain loops over Python ints: per configuration one placement, then coal.
            pin, model, data, geom, gdata = (
                self._pin,
                self._model,
                self._data,
                self._geom,
                self._gdata,
            )
            configurations = self.pin_configurations(flat)
            caps, found = self._cap_list, []
            placed = -1
            for row, pair in zip(rows.tolist(), pairs.tolist(), strict=True):
                if row != placed:
                    pin.updateGeometryPlacements(model, data, geom, gdata, configurations[row])
                    placed = row
                found.append(min(pin.computeDistance(geom, gdata, pair).min_distance, caps[pair]))
            values[rows, pairs] = found
        return values.reshape(q.shape[:-1] + (self.n_pairs,))

    def clear_of(self, q: FloatArray, floor: FloatArray | float) -> np.ndarray:
        r"""Whether configurations ``(..., n)`` keep every pair at ``floor`` [m] (a scalar or
        ``(P,)``) or more: ``np.all(clearances(q) >= floor, axis=-1)``, decided with fewer
        distance queries. A pair whose broad-phase bound is at least its floor keeps it
        (:math:`d_p \ge \ell_p`, and the caps lie above the floors), so only the pairs bounded
        below their floor (plus :data:`BOUND_SLACK`) go to coal, and a configuration's queries
        stop at its first pair below (the sampled layers need the verdict, not the values)."""
        q = np.asarray(q, dtype=float)
        flat = q.reshape(-1, q.shape[-1])
        floors = np.broadcast_to(np.asarray(floor, dtype=float), (self.n_pairs,))
        if flat.shape[0] < BATCHED_BOUNDS_FROM or np.any(self.caps < floors + BOUND_SLACK):
            return np.all(self.clearances(q) >= floors, axis=-1)
        rot, pos = self.chain.frames(flat)
        # A bound from a hull's vertex against a face is the distance itself, but for its last
        # bits (coal's are others): only a bound clear of the floor by BOUND_SLACK decides.
        open_below = floors + BOUND_SLACK
        rows, pairs = np.nonzero(self.lower_bounds(rot, pos) < open_below)
        if rows.size:
            closer = self._bounds.tighter(rot, pos, rows, pairs) < open_below[pairs]
            rows, pairs = rows[closer], pairs[closer]
        clear = np.ones(flat.shape[0], dtype=bool)
        if rows.size:
            pin, geom, gdata = self._pin, self._geom, self._gdata
            model, data = self._model, self._data
            configurations = self.pin_configurations(flat)
            floor_list = floors.tolist()
            placed = -1
            for row, pair in zip(rows.tolist(), pairs.tolist(), strict=True):
                if not clear[row]:  # already below a floor: its other pairs cannot clear it
                    continue
                if row != placed:
                    pin.updateGeometryPlacements(model, data, geom, gdata, configurations[row])
                    placed = row
                if pin.computeDistance(geom, gdata, pair).min_distance < floor_list[pair]:
                    clear[row] = False
        return clear.reshape(q.shape[:-1])

    def _one(self, q: FloatArray) -> FloatArray:
        """:meth:`clearances` of one configuration with the margin test, in plain loops."""
        pin, geom, gdata = self._pin, self._geom, self._gdata
        pin.computeCollisions(
            self._model, self._data, geom, gdata, self.pin_configuration(q), False
        )
        values = self.caps.copy()
        caps = self._cap_list
        for k, result in enumerate(self._results):
            if result.isCollision():
                values[k] = min(pin.computeDistance(geom, gdata, k).min_distance, caps[k])
        return values

    def _candidates(self, q: FloatArray) -> tuple[np.ndarray, bool]:
        """Pairs of one configuration that may lie below their cap, and whether the geometry
        has been placed at q on the way."""
        if self._margin_test:
            return np.flatnonzero(self.candidates_by_margin_test(q)), True
        rot, pos = self.chain.frames(q)
        pairs = np.flatnonzero(self.lower_bounds(rot[None], pos[None])[0] < self.caps)
        tight = self._bounds.tighter(rot[None], pos[None], np.zeros_like(pairs), pairs)
        return pairs[tight < self.caps[pairs]], False

    def clearance_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Clearances ``(P,)`` [m] and their Jacobian ``(P, n)`` [m/rad] at one configuration
        (zero rows where the clearance is capped)."""
        q = np.asarray(q, dtype=float)
        n = self.chain.n_joints
        rot, pos = self.chain.frames(q)
        values = self.caps.copy()
        rows = np.zeros((self.n_pairs, n))
        pairs, placed = self._candidates(q)
        results = self._narrow(q, pairs, placed=placed)
        distance = np.array([r.min_distance for r in results])
        near = distance < self.caps[pairs]
        pairs, results, distance = (
            pairs[near],
            [r for r, k in zip(results, near, strict=True) if k],
            distance[near],
        )
        values[pairs] = distance
        if pairs.size == 0:
            return values, rows
        to_base = self._base_world
        p1 = np.array([r.getNearestPoint1() for r in results]) @ to_base[:3, :3].T + to_base[:3, 3]
        p2 = np.array([r.getNearestPoint2() for r in results]) @ to_base[:3, :3].T + to_base[:3, 3]
        normals = self._normals(results, p1, p2, distance)
        first_frames = self._frames[self._first[pairs]]
        jac1 = self.chain.point_jacobian_from_frames(rot, pos, first_frames, p1)
        own = np.einsum("kd,kdn->kn", normals, jac1)
        selfs = ~self._with_obstacle[pairs]
        grad = -own
        if selfs.any():
            second_frames = self._frames[self._second[pairs[selfs]]]
            jac2 = self.chain.point_jacobian_from_frames(rot, pos, second_frames, p2[selfs])
            grad[selfs] = np.einsum("kd,kdn->kn", normals[selfs], jac2) - own[selfs]
        rows[pairs] = grad
        return values, rows

    def _normals(
        self, results: list[Any], p1: FloatArray, p2: FloatArray, distance: FloatArray
    ) -> FloatArray:
        """Unit normals ``(k, 3)`` from body 1 to body 2 in the base frame: from the witness
        points where they are apart (coal leaves the normal unset for exact meshes), else coal's."""
        gap = p2 - p1
        norm = np.linalg.norm(gap, axis=1, keepdims=True)
        from_points = gap / np.where(norm > 1e-9, norm, 1.0) * np.sign(distance)[:, None]
        coal_normals = np.array([r.normal for r in results]).reshape(-1, 3)
        usable = np.abs(np.linalg.norm(coal_normals, axis=1) - 1.0) < 1e-6
        fallback = np.where(usable[:, None], coal_normals @ self._base_world[:3, :3].T, 0.0)
        return np.asarray(np.where(norm > 1e-9, from_points, fallback))

    def all_distances(self, q: FloatArray) -> int:
        """pinocchio's ``computeDistances`` on every pair of one configuration (no broad phase,
        no values read back): the floor of what the geometry costs, for benchmarks."""
        return int(
            self._pin.computeDistances(
                self._model, self._data, self._geom, self._gdata, self.pin_configuration(q)
            )
        )
