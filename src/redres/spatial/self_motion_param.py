r"""The self-motion of a spatial arm, parametrised by its redundant coordinates.

A full pose fixes 6 of the chain's n joint coordinates up to finitely many branches; the
redundant coordinates :math:`s \in \mathbb{R}^r` are

- the rotation :math:`\psi` about the tool z-axis when that axis is free (``free_axis``): the
  target rotation becomes :math:`R_d R_z(\psi)`, :math:`\psi \in [-\pi, \pi)`, periodic;
- the n − 6 *locked* joints, held at their values (default: the first set of
  :func:`lock_candidates` with which EAIK solves a few known poses, the last n − 6 joints
  tried first, which :mod:`~redres.spatial.analytic_ik` folds into the tool so that one
  analytic solver serves every value; with none, the last n − 6 and the numeric IK; a scenario
  may name others with the method option ``locked_joints``).

For each s, :class:`SelfMotion` returns every branch :math:`q_k(s)` (closed form through
EAIK, or the numeric fallback), each joint mapped to the representative
:math:`q + 2\pi m` inside its limits nearest a reference configuration (joints with a range
of 2π or more have several), and which branches exist, are within the limits and keep d0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
from typing import Literal

import numpy as np

from redres.core.angles import TWO_PI
from redres.core.robot import FloatArray
from redres.errors import OptionError
from redres.spatial.analytic_ik import BranchSolver
from redres.spatial.chain import SerialChain
from redres.spatial.problem import SpatialProblem
from redres.spatial.rotations import quaternion_to_matrix

BOX_POINTS = 9
"""Fewest values of a locked joint's axis within its step box (:meth:`SelfMotion.grid_axes`)."""
MAX_LOCK_TRIALS = 64
"""Most sets of locked joints tried for an analytic decomposition (``locked_joints = "auto"``)."""


def lock_candidates(n: int) -> list[tuple[int, ...]]:
    """Sets of n − 6 joints (0-based) to lock, in the order they are tried: the last n − 6
    (one analytic solver serves every value, see :mod:`~redres.spatial.analytic_ik`), then
    every other set, lowest joints first."""
    default = tuple(range(6, n))
    others = [c for c in combinations(range(n), n - 6) if c != default]
    return [default, *others][:MAX_LOCK_TRIALS]


def _auto_locked(
    chain: SerialChain, backend: Literal["auto", "eaik", "numeric"], seed: int
) -> tuple[tuple[int, ...], str, BranchSolver | None]:
    """The first set of :func:`lock_candidates` with which EAIK decomposes the chain, a note
    saying so, and its solver; else the default set with the numeric IK (no solver built)."""
    candidates = lock_candidates(chain.n_joints)
    if backend == "numeric":
        return candidates[0], "the last joints (numeric IK asked for)", None
    for k, locked in enumerate(candidates):
        solver = BranchSolver(chain, locked, "auto", seed)
        if solver.backend == "eaik" and _solves_known_poses(solver, seed):
            if k == 0:
                note = "automatic (EAIK solves the arm with the last joints locked)"
                return locked, note, solver
            return (
                locked,
                (
                    f"automatic (EAIK cannot solve the arm with joint(s) "
                    f"{', '.join(str(j + 1) for j in candidates[0])} locked; first of "
                    f"{k + 1} sets tried that it solves)"
                ),
                solver,
            )
    if backend == "eaik":
        raise OptionError(
            "ik_backend",
            "eaik",
            f"an arm EAIK decomposes (none of {len(candidates)} sets of locked joints)",
        )
    return (
        candidates[0],
        (
            f"automatic (EAIK solves the arm with none of {len(candidates)} sets of locked "
            "joints: numeric IK from seeded starts)"
        ),
        None,
    )


PROBE_POSES = 4
"""Poses of random configurations an analytic solver must solve to be chosen automatically."""


def _solves_known_poses(solver: BranchSolver, seed: int) -> bool:
    """Whether ``solver`` finds an exact branch of the tip poses of a few seeded random
    configurations (with their locked values): EAIK reports a decomposition for some singular
    chains (parallel axes among the free joints) and then returns no solution at all."""
    chain = solver.chain
    rng = np.random.default_rng(seed)
    lo = np.maximum(chain.limits[:, 0], -np.pi)
    hi = np.minimum(chain.limits[:, 1], np.pi)
    q = rng.uniform(lo, hi, size=(PROBE_POSES, chain.n_joints))
    rot, pos = chain.tip_transform(q)
    _, valid = solver.branches(rot, pos, q[:, list(solver.locked)])
    return bool(np.all(valid.any(axis=1)))


@dataclass(frozen=True)
class Coordinate:
    """One redundant coordinate: the free tool angle (``joint`` None) or a locked joint."""

    name: str
    joint: int | None
    lower: float
    upper: float
    periodic: bool


@dataclass(frozen=True)
class Unchecked:
    """Branches before their check: configurations ``(S, K, n)``, which exist within the limits
    ``(S, K)``, and each row's tip pose ``(S, 3, 3)``, ``(S, 3)``."""

    q: FloatArray
    exists: np.ndarray
    rot: FloatArray
    pos: FloatArray


@dataclass(frozen=True)
class States:
    """Branches of a batch of coordinate values: configurations ``(S, K, n)`` [rad], which
    exist and lie within the limits ``(S, K)``, and which also keep d0 ``(S, K)``."""

    q: FloatArray
    exact: np.ndarray
    feasible: np.ndarray


class SelfMotion:
    """Redundant coordinates and all IK branches of a spatial problem (module docstring).

    Args:
        problem: the spatial problem.
        locked_joints: 1-based joints to lock, or ``None`` for the default (the last n − 6).
        backend: IK backend (:class:`~redres.spatial.analytic_ik.BranchSolver`).
        seed: seed of the numeric fallback.
    """

    def __init__(
        self,
        problem: SpatialProblem,
        locked_joints: tuple[int, ...] | None = None,
        backend: Literal["auto", "eaik", "numeric"] = "auto",
        seed: int = 0,
    ) -> None:
        chain = problem.spatial_chain
        n = chain.n_joints
        if n < 6:
            raise OptionError(
                "locked_joints", locked_joints, f"an arm of 6 or more joints (this one has {n})"
            )
        if locked_joints is None:
            locked, self.lock_choice, solver = _auto_locked(chain, backend, seed)
        else:
            if len(locked_joints) != n - 6 or len(set(locked_joints)) != len(locked_joints):
                raise OptionError(
                    "locked_joints", list(locked_joints), f"{n - 6} distinct joint numbers 1..{n}"
                )
            if any(not 1 <= j <= n for j in locked_joints):
                raise OptionError("locked_joints", list(locked_joints), f"joint numbers 1..{n}")
            locked = tuple(sorted(j - 1 for j in locked_joints))
            self.lock_choice, solver = "given", None
        self.problem = problem
        self.chain = chain
        self.locked = locked
        if solver is None:
            try:
                solver = BranchSolver(chain, locked, backend, seed)
            except ValueError as error:  # ik_backend = "eaik" on a chain it cannot decompose
                raise OptionError(
                    "ik_backend", backend, f"a backend for this arm ({error})"
                ) from None
        self.solver = solver
        coords: list[Coordinate] = []
        if problem.free_axis:
            coords.append(Coordinate("tool_angle", None, -np.pi, np.pi, True))
        for j in locked:
            lo, hi = (float(v) for v in chain.limits[j])
            periodic = not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo >= TWO_PI
            if periodic:
                lo, hi = -np.pi, np.pi
            coords.append(Coordinate(chain.joint_names[j], j, lo, hi, periodic))
        self.coordinates = tuple(coords)
        self.ik_calls = 0
        """IK solves (one per coordinate sample, all branches) this object has made."""
        limits = chain.limits
        revolute = np.array([t == "revolute" for t in chain.joint_types])
        self._revolute = revolute
        self._lower, self._upper = limits[:, 0], limits[:, 1]
        # Joints whose limits hold two representatives of every angle (a range of 4π, as a
        # UR's ±2π): a path may take its steps mod 2π and still find room within the limits.
        self.wrapping = revolute & ((limits[:, 1] - limits[:, 0]) >= 2.0 * TWO_PI - 1e-9)
        """Joints whose steps the path search takes mod 2π."""

    @property
    def redundancy(self) -> int:
        return len(self.coordinates)

    @property
    def backend(self) -> str:
        return self.solver.backend

    @property
    def locked_summary(self) -> str:
        """Which joints are held as redundant coordinates and why, for ``Result.info``."""
        names = ", ".join(f"{j + 1} ({self.chain.joint_names[j]})" for j in self.locked) or "none"
        return f"{names}: {self.lock_choice}, IK {self.backend}"

    # -- coordinates of a configuration -------------------------------------------------------
    def coordinates_of(self, q: FloatArray, target: FloatArray) -> FloatArray:
        r"""The coordinates ``(r,)`` of configuration q at ``target``: :math:`\psi` from
        :math:`R_d^T R(q) \approx R_z(\psi)`, locked joints' values (exact only on the pose)."""
        values = []
        if self.problem.free_axis:
            rot = self.chain.tip_transform(np.asarray(q, float))[0]
            rel = quaternion_to_matrix(np.asarray(target[3:], float)).T @ rot
            values.append(float(np.arctan2(rel[1, 0], rel[0, 0])))
        values.extend(float(q[j]) for j in self.locked)
        return np.array(values)

    # -- branches ---------------------------------------------------------------------------
    def states(
        self,
        target: FloatArray,
        s: FloatArray,
        reference: FloatArray,
        warm: FloatArray | None = None,
    ) -> States:
        """Every branch at each coordinate row of ``s`` ``(S, r)`` for one ``target`` ``(7,)``.

        Joints are mapped to their representative nearest ``reference`` ``(n,)`` (or
        ``(S, n)``); coordinates outside a locked joint's limits give no branch.
        """
        found = self.unchecked(target, s, reference, warm)
        return self.confirm(found, np.ones(found.exists.shape, bool), verdict_only=True)

    def unchecked(
        self,
        target: FloatArray,
        s: FloatArray,
        reference: FloatArray,
        warm: FloatArray | None = None,
    ) -> Unchecked:
        """As :meth:`states`, before the forward-kinematics check and the clearances (a
        caller that needs only some branches confirms those, :meth:`confirm`)."""
        s = np.asarray(s, dtype=float)
        # No redundant coordinate (6 joints, tool rotation prescribed): rows ``(S, 0)`` as given.
        s = s.reshape(-1, self.redundancy) if self.redundancy else s.reshape(len(s), 0)
        count = s.shape[0]
        self.ik_calls += count
        rot_d = quaternion_to_matrix(np.asarray(target[3:], float))
        rot = np.broadcast_to(rot_d, (count, 3, 3))
        column = 0
        if self.problem.free_axis:
            psi = s[:, 0]
            c, si = np.cos(psi), np.sin(psi)
            rz = np.zeros((count, 3, 3))
            rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1] = c, -si, si, c
            rz[:, 2, 2] = 1.0
            rot = rot_d @ rz
            column = 1
        pos = np.broadcast_to(np.asarray(target[:3], float), (count, 3))
        values = s[:, column:]
        q, exists = self.solver.branches(rot, pos, values, warm, check=False)
        q, inside = self.representatives(q, reference)
        exists &= inside
        for k, coord in enumerate(self.coordinates):
            if coord.joint is not None and not coord.periodic:
                exists &= ((s[:, k] >= coord.lower) & (s[:, k] <= coord.upper))[:, None]
        return Unchecked(q, exists, np.asarray(rot), pos)

    def confirm(self, found: Unchecked, which: np.ndarray, verdict_only: bool = False) -> States:
        """:class:`States` of ``found``, checked where ``which`` ``(S, K)`` (elsewhere marked
        not exact): the FK check of each branch, then the clearances of the exact ones
        (``verdict_only``: whether they keep d0, :meth:`SpatialProblem.clear_of`, with fewer
        distance queries; else from every pair's clearance, :meth:`SpatialProblem.clearances`)."""
        exact = found.exists & which
        rows, cols = np.nonzero(exact)
        exact[rows, cols] = self.solver.exact(found.q[rows, cols], found.rot[rows], found.pos[rows])
        return self._with_clearance(found.q, exact, verdict_only)

    def representatives(
        self, q: FloatArray, reference: FloatArray
    ) -> tuple[FloatArray, np.ndarray]:
        """Each revolute joint moved by a multiple of 2π into its limits, nearest
        ``reference``; and whether every joint found a place within its limits."""
        ref = np.asarray(reference, dtype=float)
        while ref.ndim < q.ndim:
            ref = ref[..., None, :] if ref.ndim == q.ndim - 1 else ref[None]
        turns = np.round((ref - q) / TWO_PI)
        best = q.copy()
        best_gap = np.full(q.shape, np.inf)
        for shift in (-1.0, 0.0, 1.0):
            cand = q + TWO_PI * (turns + shift)
            cand = np.where(self._revolute, cand, q)
            ok = (cand >= self._lower) & (cand <= self._upper)
            gap = np.where(ok, np.abs(cand - ref), np.inf)
            better = gap < best_gap
            best = np.where(better, cand, best)
            best_gap = np.where(better, gap, best_gap)
        return best, np.all(np.isfinite(best_gap), axis=-1)

    def _with_clearance(self, q: FloatArray, exact: np.ndarray, verdict_only: bool) -> States:
        problem = self.problem
        feasible = exact.copy()
        where = np.nonzero(exact)  # clearances of the branches that exist only
        if problem.has_clearance and where[0].size:
            # Each pair at its own d0 (a self-collision pair's may be below the obstacles'),
            # as the verifier checks it.
            floors = problem.clearance_floors
            if verdict_only:
                feasible[where] = problem.clear_of(q[where], floors)
            else:
                # Every pair's value, as the sequential check of a chosen branch computes it:
                # the per-pose search (self_motion) zooms onto d0 and its choice must pass it.
                feasible[where] = np.all(problem.clearances(q[where]) >= floors, axis=-1)
        return States(q, exact, feasible)

    # -- grids ------------------------------------------------------------------------------
    def grid_axes(
        self, samples: int, anchor: FloatArray, step_box: FloatArray | None = None
    ) -> list[FloatArray]:
        """Per coordinate, values spaced ≈ 2π/``samples`` (r = 1) or 2π/⌊samples^(1/r)⌉ over
        its range, containing ``anchor``'s value (periodic: a whole turn from it).

        With a ``step_box`` ``(n,)`` [rad] (the step from the anchor's configuration a path
        may take), a locked joint's coordinate cannot leave ``anchor ± box``: its axis spans
        that interval only, with at least :data:`BOX_POINTS` values (a limit below the
        spacing would otherwise leave the anchor alone)."""
        r = self.redundancy
        if r == 0:  # six joints, the tool's rotation prescribed: the branches alone
            return []
        per_turn = samples if r == 1 else max(4, round(samples ** (1.0 / r)))
        axes = []
        for coord, a in zip(self.coordinates, anchor, strict=True):
            h = TWO_PI / per_turn
            if step_box is not None and coord.joint is not None:
                half = float(step_box[coord.joint])
                lo, hi = a - half, a + half
                if not coord.periodic:
                    lo, hi = max(lo, coord.lower), min(hi, coord.upper)
                count = max(BOX_POINTS, math.ceil((hi - lo) / h) + 1)
                axes.append(np.unique(np.append(np.linspace(lo, hi, count), a)))
                continue
            if coord.periodic:
                axes.append(a + h * np.arange(per_turn) - h * (per_turn // 2))
            else:
                below = np.arange(a, coord.lower - 1e-12, -h)[::-1]
                above = np.arange(a + h, coord.upper + 1e-12, h)
                axes.append(np.concatenate([below, above]))
        return axes


def grid_points(axes: list[FloatArray]) -> FloatArray:
    """The product grid ``(G, r)`` of per-coordinate axes (one point of no coordinate when
    there are none, ``(1, 0)``)."""
    if not axes:
        return np.zeros((1, 0))
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
