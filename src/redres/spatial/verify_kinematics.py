r"""The verifier's own forward kinematics: every link's pose, batched over a trajectory.

Part of the independent spatial verifier (:mod:`redres.spatial.verify`): it reads only the
URDF as yourdfpy parsed it (each joint's parent, child, origin, axis, type and mimic) and
shares nothing with the solvers' chains (:mod:`redres.spatial.chain`, pinocchio). The rules
are yourdfpy's own (``update_cfg`` on its scene graph), written out here in NumPy over all
configurations at once. A joint of parent link :math:`P` and child link :math:`C` gives

.. math:: T_C = T_P \, O \, M(q), \qquad
    M(q) = \begin{cases}
      \operatorname{Rot}(\hat a, q) & \text{revolute, continuous} \\
      \operatorname{Trans}(q\, a)   & \text{prismatic} \\
      I                              & \text{fixed (and floating, planar off the chain)}
    \end{cases}

with :math:`O` the joint's ``<origin>``, :math:`a` its ``<axis>`` (normalised for a rotation,
as it is given for a translation) and :math:`\operatorname{Rot}(\hat a, q) = \cos q\, I +
\sin q\, [\hat a]_\times + (1 - \cos q)\, \hat a \hat a^\top` (Rodrigues). The chain's joints
take their value from the trajectory's columns; a joint off the chain stays at zero, and a
mimic joint takes :math:`m\, q_\text{mimicked} + c` (:math:`c` alone if the joint it mimics is
not actuated). Poses are expressed in the base link's frame,
:math:`{}^{B}T_L = T_B^{-1} T_L`, like ``get_transform(link, base_link)``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from redres.errors import UnsupportedRobotError

_CHAIN_TYPES = ("revolute", "continuous", "prismatic")


def _rotations(axis: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rodrigues' rotations ``(m, 3, 3)`` about the unit ``axis`` by the angles ``q`` [rad]."""
    c, s = np.cos(q)[:, None, None], np.sin(q)[:, None, None]
    x, y, z = axis
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return c * np.eye(3) + s * cross + (1.0 - c) * np.outer(axis, axis)


class VerifierKinematics:
    """Link poses of a URDF's tree for rows of the chain's joint values.

    Args:
        model: the URDF as loaded by ``yourdfpy.URDF.load``.
        base_link: the frame the poses are expressed in.
        chain: names of the chain's moving joints, in the order of the trajectory's columns.

    Raises:
        UnsupportedRobotError: a chain joint that is a mimic joint, or whose type is not
            revolute, continuous or prismatic (the solvers refuse both at load as well).
    """

    def __init__(self, model: Any, base_link: str, chain: Sequence[str]) -> None:
        joints = list(model.robot.joints)
        by_name = {joint.name: joint for joint in joints}
        self.column = {name: k for k, name in enumerate(chain)}
        for name in chain:
            joint = by_name[name]
            if joint.mimic is not None:
                raise UnsupportedRobotError(
                    f"the verifier does not support mimic joint {name!r} in the chain"
                )
            if joint.type not in _CHAIN_TYPES:
                raise UnsupportedRobotError(
                    f"the verifier does not support joint {name!r} of type {joint.type!r} "
                    "in the chain"
                )
        self.actuated = {j.name for j in joints if j.mimic is None and j.type != "fixed"}
        children: dict[str, list[Any]] = {}
        for joint in joints:
            children.setdefault(joint.parent, []).append(joint)
        child_links = {joint.child for joint in joints}
        roots = [link.name for link in model.robot.links if link.name not in child_links]
        self.order: list[Any] = []  # joints, each after the one that places its parent
        stack = roots[::-1]
        while stack:
            link = stack.pop()
            for joint in reversed(children.get(link, [])):
                self.order.append(joint)
                stack.append(joint.child)
        self.base_link = base_link
        self.roots = roots
        self._placing = {joint.child: joint for joint in joints}

    def _value(self, joint: Any, rows: np.ndarray) -> np.ndarray | None:
        """The joint's values over the rows [rad or m], ``None`` where it does not move."""
        if joint.type not in _CHAIN_TYPES:
            return None
        if joint.mimic is not None:
            mimic = joint.mimic
            source = mimic.joint
            moved = rows[:, self.column[source]] if source in self.column else 0.0
            if source not in self.actuated:
                moved = 0.0
            return np.broadcast_to(moved * mimic.multiplier + mimic.offset, rows.shape[:1])
        if joint.name in self.column:
            return rows[:, self.column[joint.name]]
        return np.zeros(rows.shape[0])

    def _joints_placing(self, links: Iterable[str]) -> set[str]:
        """Names of the joints between the roots and ``links`` (and the base link)."""
        names = set()
        for link in {*links, self.base_link}:
            while link in self._placing:
                joint = self._placing[link]
                names.add(joint.name)
                link = joint.parent
        return names

    def link_poses(
        self, rows: np.ndarray, links: Iterable[str] | None = None
    ) -> dict[str, np.ndarray]:
        """Link poses ``(m, 4, 4)`` in the base link's frame, for joint rows ``(m, n)``.

        Args:
            rows: joint values [rad or m], a column per chain joint; one row may be 1-D.
            links: the links wanted (their ancestors come too); ``None``: every link.
        """
        rows = np.atleast_2d(np.asarray(rows, dtype=float))
        count = rows.shape[0]
        identity = np.broadcast_to(np.eye(4), (count, 4, 4))
        poses: dict[str, np.ndarray] = {link: identity for link in self.roots}
        wanted = None if links is None else self._joints_placing(links)
        for joint in self.order:
            if wanted is not None and joint.name not in wanted:
                continue
            origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
            placed = poses[joint.parent] @ origin
            q = self._value(joint, rows)
            if q is not None:
                axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else joint.axis
                axis = np.asarray(axis, dtype=float)
                motion = np.zeros((count, 4, 4))
                motion[:, 3, 3] = 1.0
                if joint.type == "prismatic":
                    motion[:, :3, :3] = np.eye(3)
                    motion[:, :3, 3] = q[:, None] * axis
                else:
                    motion[:, :3, :3] = _rotations(axis / np.linalg.norm(axis), q)
                placed = placed @ motion
            poses[joint.child] = placed
        base = poses[self.base_link]
        if base is identity:
            return poses
        inverse = np.zeros((count, 4, 4))
        rotation_t = np.swapaxes(base[:, :3, :3], 1, 2)
        inverse[:, :3, :3] = rotation_t
        inverse[:, :3, 3] = -(rotation_t @ base[:, :3, 3, None])[:, :, 0]
        inverse[:, 3, 3] = 1.0
        return {link: inverse @ pose for link, pose in poses.items()}
