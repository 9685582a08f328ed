r"""Every inverse-kinematics branch of a spatial chain, some joints locked: EAIK or numeric.

With the locked joints held at given values the chain has six free joints, and a full tip pose
:math:`T_d` has finitely many solutions (up to 16, 8 for the usual industrial wrists).
EAIK (Ostermeier et al., analytic IK by subproblem decomposition; the ``ik`` extra) finds them
all in closed form when its kinematic classifier knows a decomposition.

EAIK is handed the chain as joint axes :math:`h_j` and offsets :math:`p_{j-1,j}` at the zero
configuration (product of exponentials, base frame), with no tool offset, so its end frame is
:math:`W(q) = E_1(q_1)\cdots E_n(q_n)\,M_W`, :math:`M_W = (I, o_n(0))` at the last joint's
reference point. The URDF tip is :math:`T(q) = E_1\cdots E_n\,M` with :math:`M = T(0)`, so

.. math::

    T(q) = W(q)\,Y, \qquad Y = M_W^{-1} M, \qquad W_d = T_d\,Y^{-1}.

Locked joints after the last free one are folded into the tool: with the free joints at zero
the chain's own forward kinematics gives :math:`G(v) = E_{k+1}(v_{k+1})\cdots E_n(v_n) M`, so
:math:`Y(v) = M_W^{-1} G(v)` with :math:`M_W` at the last free joint, and one EAIK robot
serves every locked value. Other locked joints are handed to EAIK as ``fixed_axes`` (one robot
per value, built once and kept). Solutions flagged least-squares (``is_LS``) are dropped, and
every branch is re-checked by redres' own forward kinematics (:data:`EXACT_TOLERANCE`).

Chains EAIK cannot decompose (or with other than six free joints) fall back to damped Newton
(:func:`redres.spatial.ik.solve_ik`) from a fixed set of seeded starts plus warm starts,
duplicates merged: not guaranteed to find every branch, and :attr:`BranchSolver.backend`
says which was used.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, Literal

import numpy as np

from redres.core.angles import wrap_to_pi
from redres.core.robot import FloatArray
from redres.errors import MissingExtraError
from redres.spatial.chain import SerialChain
from redres.spatial.ik import damped_step, task_residuals
from redres.spatial.rotations import rotation_angle

Backend = Literal["eaik", "numeric"]
MAX_BRANCHES = 16
"""Most IK solutions of a 6R chain (the 16 of the general 6R, Raghavan & Roth 1993)."""
EXACT_TOLERANCE = 1e-9
"""A branch is exact when its tip is within this [m] and [rad] of the pose (EAIK's own are
~1e-15; the filter drops least-squares and near-singular garbage)."""
NUMERIC_SEEDS = 48
"""Seeded starts of the numeric fallback per pose (besides the warm starts)."""


def import_eaik() -> Any:
    """The ``eaik`` HP-robot class, or :class:`MissingExtraError` naming the ``ik`` extra."""
    try:
        from eaik.IK_HP import HPRobot
    except ImportError:
        raise MissingExtraError("eaik", "ik", "analytic inverse kinematics") from None
    return HPRobot


@contextmanager
def quiet_stdout() -> Iterator[None]:
    """File descriptor 1 sent to the null device (C++ code printing past Python's streams)."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no descriptor 1 (an embedded interpreter): nothing to silence
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _inverse(rot: FloatArray, pos: FloatArray) -> tuple[FloatArray, FloatArray]:
    rt = np.swapaxes(rot, -1, -2)
    return rt, -(rt @ pos[..., None])[..., 0]


class BranchSolver:
    """All IK branches of full tip poses of ``chain`` with the joints ``locked`` held.

    Args:
        chain: the robot.
        locked: 0-based indices of the joints held at given values (the redundant joints).
        backend: ``"auto"`` (EAIK when it is installed and decomposes the chain, else numeric),
            ``"eaik"`` (fail if it cannot) or ``"numeric"``.
        seed: seed of the numeric fallback's starts.
    """

    def __init__(
        self,
        chain: SerialChain,
        locked: tuple[int, ...] = (),
        backend: Literal["auto", "eaik", "numeric"] = "auto",
        seed: int = 0,
    ) -> None:
        self.chain = chain
        self.locked = tuple(sorted(locked))
        n = chain.n_joints
        self.free = tuple(j for j in range(n) if j not in self.locked)
        self._robots: dict[tuple[float, ...], Any] = {}
        self._fold = bool(self.locked) and min(self.locked) > max(self.free, default=-1)
        self.backend: Backend = "numeric"
        if backend != "numeric" and len(self.free) == 6:
            self.backend = "eaik" if self._try_eaik(required=backend == "eaik") else "numeric"
        elif backend == "eaik":
            raise ValueError(f"EAIK needs 6 free joints, the chain has {len(self.free)}")
        rng = np.random.default_rng(seed)
        lo = np.maximum(chain.limits[:, 0], -np.pi)
        hi = np.minimum(chain.limits[:, 1], np.pi)
        self._seeds = rng.uniform(lo, hi, size=(NUMERIC_SEEDS, n))

    # -- EAIK -------------------------------------------------------------------------------
    def _hp(self, joints: tuple[int, ...]) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Axes H, offsets P (tool offset 0) and the end frame's point at the zero config."""
        rot, pos = self.chain.frames(np.zeros(self.chain.n_joints))
        h = np.array([rot[j + 1] @ self.chain.axes[j] for j in joints])
        o = np.array([pos[j + 1] for j in joints])
        p = np.vstack([o[0], np.diff(o, axis=0), np.zeros(3)])
        return h, p, o[-1]

    def _try_eaik(self, required: bool) -> bool:
        try:
            hp_robot = import_eaik()
        except MissingExtraError:
            if required:
                raise
            return False
        joints = self.free if self._fold else tuple(range(self.chain.n_joints))
        h, p, end_point = self._hp(joints)
        self._hp_robot, self._h, self._p = hp_robot, h, p
        self._end_point = end_point
        probe = self._robot(tuple(0.0 for _ in self.locked))
        ok = bool(probe.hasKnownDecomposition())
        if required and not ok:
            raise ValueError("EAIK knows no decomposition of this chain")
        return ok

    def _robot(self, values: tuple[float, ...]) -> Any:
        key = () if self._fold else values
        robot = self._robots.get(key)
        if robot is None:
            fixed = [] if self._fold else [(j, v) for j, v in zip(self.locked, values, strict=True)]
            # EAIK prints a line on stdout for every chain it cannot decompose.
            with quiet_stdout():
                try:
                    robot = self._hp_robot(self._h, self._p, fixed)
                except RuntimeError:
                    robot = None
                known = robot is not None and robot.hasKnownDecomposition()
            if not known:
                return _NoDecomposition()
            if len(self._robots) >= 4096:
                self._robots.clear()
            self._robots[key] = robot
        return robot

    def _tool(self, values: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Y ``(B, 3, 3)``, ``(B, 3)`` of the module docstring for locked values ``(B, L)``."""
        q = np.zeros((values.shape[0], self.chain.n_joints))
        if self._fold:
            q[:, list(self.locked)] = values
        g_rot, g_pos = self.chain.tip_transform(q)
        return g_rot, g_pos - self._end_point

    def _eaik(self, rot: FloatArray, pos: FloatArray, values: FloatArray) -> FloatArray:
        b = rot.shape[0]
        y_rot, y_pos = self._tool(values)
        yi_rot, yi_pos = _inverse(y_rot, y_pos)
        w_rot = rot @ yi_rot
        w_pos = pos + (rot @ yi_pos[..., None])[..., 0]
        poses = np.zeros((b, 4, 4))
        poses[:, :3, :3] = w_rot
        poses[:, :3, 3] = w_pos
        poses[:, 3, 3] = 1.0
        out = np.full((b, MAX_BRANCHES, self.chain.n_joints), np.nan)
        groups: dict[tuple[float, ...], list[int]] = {}
        for k in range(b):  # one robot serves every locked value folded into the tool
            key = () if self._fold else tuple(values[k].tolist())
            groups.setdefault(key, []).append(k)
        for key, rows in groups.items():
            robot = self._robot(key)
            if len(rows) == 1:
                solutions = [robot.IK(poses[rows[0]])]
            else:
                solutions = robot.IK_batched([poses[k] for k in rows], 1)
            self._place(solutions, rows, values, out)
        return out

    def _place(
        self, solutions: list[Any], rows: list[int], values: FloatArray, out: FloatArray
    ) -> None:
        """EAIK's exact solutions (not ``is_LS``) of the poses ``rows`` into ``out[rows]``, in
        EAIK's order, at most ``MAX_BRANCHES`` a pose, the locked joints at ``values[rows]``;
        in array operations over every solution at once (poses have 0 to 16 of them)."""
        n = self.chain.n_joints
        found = [np.asarray(sol.Q, dtype=float) for sol in solutions]
        width = next((q.shape[-1] for q in found if q.size), 0)
        if width == 0:
            return
        counts = np.array([q.size // width for q in found])
        q = np.concatenate([x.reshape(-1, width) for x in found])
        exact = ~np.concatenate(
            [np.asarray(sol.is_LS, dtype=bool).reshape(-1) for sol in solutions]
        )
        pose = np.repeat(np.arange(len(found)), counts)[exact]
        q = q[exact]
        # Rank of each exact solution among its pose's (poses in order, so a running index
        # minus the index of the pose's first one).
        first = np.searchsorted(pose, np.arange(len(found)))
        rank = np.arange(pose.size) - first[pose]
        kept = rank < MAX_BRANCHES
        pose, rank, q = pose[kept], rank[kept], q[kept]
        target = np.asarray(rows)[pose]
        if width == n:
            out[target, rank] = q
        else:  # the free joints only: put the locked values back
            block = np.empty((q.shape[0], n))
            block[:, list(self.free)] = q
            block[:, list(self.locked)] = values[target]
            out[target, rank] = block

    # -- numeric fallback -------------------------------------------------------------------
    def _numeric(
        self, rot: FloatArray, pos: FloatArray, values: FloatArray, warm: FloatArray | None
    ) -> FloatArray:
        n = self.chain.n_joints
        b = rot.shape[0]
        starts = self._seeds if warm is None else np.vstack([warm.reshape(-1, n), self._seeds])
        out = np.full((b, MAX_BRANCHES, n), np.nan)
        mask = np.ones(n, bool)
        mask[list(self.locked)] = False
        for k in range(b):
            q0 = starts.copy()
            q0[:, list(self.locked)] = values[k]
            q = _newton(self.chain, q0, pos[k], rot[k], mask)
            _, _, e_pos, e_rot = task_residuals(self.chain, q, pos[k], rot[k], False)
            good = (e_pos <= 1e-10) & (e_rot <= 1e-10)
            found: list[FloatArray] = []
            for branch in q[good]:
                if all(np.max(np.abs(wrap_to_pi(branch - f))) > 1e-6 for f in found):
                    found.append(branch)
                if len(found) == MAX_BRANCHES:
                    break
            if found:
                out[k, : len(found)] = np.array(found)
        return out

    # -- front door -------------------------------------------------------------------------
    def branches(
        self,
        rot: FloatArray,
        pos: FloatArray,
        values: FloatArray | None = None,
        warm: FloatArray | None = None,
        check: bool = True,
    ) -> tuple[FloatArray, np.ndarray]:
        """Branches ``(B, K, n)`` and which are solutions ``(B, K)``, K ≤ ``MAX_BRANCHES``
        the most any pose has (absent branches are zeros, marked invalid).

        Args:
            rot, pos: tip poses ``(B, 3, 3)``, ``(B, 3)`` [m].
            values: locked joints' values ``(B, L)`` [rad] (L = ``len(locked)``).
            warm: extra starts for the numeric fallback ``(k, n)`` (ignored by EAIK).
            check: re-check every branch by forward kinematics (:meth:`exact`); without it the
                caller must check those it uses.

        Angles are EAIK's (in (-π, π]); joint limits are not applied here.
        """
        rot = np.asarray(rot, dtype=float).reshape(-1, 3, 3)
        pos = np.asarray(pos, dtype=float).reshape(-1, 3)
        b = rot.shape[0]
        vals = np.zeros((b, 0)) if values is None else np.asarray(values, float).reshape(b, -1)
        if self.backend == "eaik":
            q = self._eaik(rot, pos, vals)
        else:
            q = self._numeric(rot, pos, vals, warm)
        valid = np.all(np.isfinite(q), axis=-1)
        safe = np.where(valid[..., None], q, 0.0)
        if check:
            rows, cols = np.nonzero(valid)  # the forward kinematics of existing branches only
            valid[rows, cols] = self.exact(safe[rows, cols], rot[rows], pos[rows])
        width = int(np.max(np.nonzero(valid.any(axis=0))[0], initial=-1)) + 1
        return safe[:, : max(width, 1)], valid[:, : max(width, 1)]

    def exact(self, q: FloatArray, rot: FloatArray, pos: FloatArray) -> np.ndarray:
        """Whether configurations ``(m, n)`` put the tip on their poses to
        :data:`EXACT_TOLERANCE` (redres' own forward kinematics)."""
        t_rot, t_pos = self.chain.tip_transform(q)
        error_p = np.linalg.norm(t_pos - pos, axis=-1)
        error_r = rotation_angle(t_rot, rot)
        return np.asarray((error_p <= EXACT_TOLERANCE) & (error_r <= EXACT_TOLERANCE))


class _NoDecomposition:
    """Stand-in robot for a locked value EAIK cannot decompose: no solution."""

    def hasKnownDecomposition(self) -> bool:  # noqa: N802
        return False

    def IK(self, pose: FloatArray) -> Any:  # noqa: N802
        return _Empty()

    def IK_batched(self, poses: list[FloatArray], workers: int) -> list[Any]:  # noqa: N802
        return [_Empty() for _ in poses]


class _Empty:
    Q = np.zeros((0, 6))
    is_LS = np.zeros(0, bool)


def _newton(
    chain: SerialChain, q: FloatArray, pos: FloatArray, rot: FloatArray, mask: np.ndarray
) -> FloatArray:
    r"""Levenberg-Marquardt from every start ``(S, n)`` (joints outside ``mask`` held), no
    limits: the branches are mapped into the limits afterwards, like EAIK's.

    Each start keeps its own damping λ: a step that lowers :math:`\|r\|^2` is taken and λ
    shrinks (down to :data:`MIN_DAMPING`, where the step is Newton's to ~1e-12), one that does
    not is refused and λ grows. A start at a singular configuration or crossing one (parallel
    axes, a zero-length link) therefore takes short, well-posed steps instead of a solve of a
    singular system, and a start whose residual is not finite stops where it is.
    """
    q = q.copy()
    damping = np.full(q.shape[0], START_DAMPING)
    residual, jac, e_pos, e_rot = task_residuals(chain, q, pos, rot, False)
    cost = np.sum(residual * residual, axis=-1)
    for _ in range(NEWTON_STEPS):
        done = (e_pos <= 1e-13) & (e_rot <= 1e-13)
        active = ~done & np.isfinite(cost)
        if not np.any(active):
            break
        step = damped_step(jac[..., mask], residual, damping)
        trial = q.copy()
        trial[:, mask] += np.where(active[:, None], step, 0.0)
        r_t, j_t, p_t, o_t = task_residuals(chain, trial, pos, rot, False)
        c_t = np.sum(r_t * r_t, axis=-1)
        better = active & np.isfinite(c_t) & (c_t < cost)
        q = np.where(better[:, None], trial, q)
        residual = np.where(better[:, None], r_t, residual)
        jac = np.where(better[:, None, None], j_t, jac)
        e_pos, e_rot = np.where(better, p_t, e_pos), np.where(better, o_t, e_rot)
        cost = np.where(better, c_t, cost)
        damping = np.where(
            better, np.maximum(damping / 4.0, MIN_DAMPING), np.minimum(damping * 4.0, 1e3)
        )
    return q


NEWTON_STEPS = 60
"""Levenberg-Marquardt iterations of the numeric fallback (each one trial step)."""
START_DAMPING = 1e-2
"""λ [m] of a fresh start: far from a solution, short steps converge from more starts."""
MIN_DAMPING = 1e-7
"""Smallest λ [m]: λ² = 1e-14 stays representable beside :math:`J J^\top` ~ 1."""
