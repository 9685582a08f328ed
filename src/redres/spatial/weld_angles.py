r"""A welder's orientation tolerance: the travel and work angles of the torch, and its twist.

At pose i, with path positions :math:`p_i` and desired tool axis :math:`z_d` (the target
rotation's third column), the **path frame** is

.. math::

    t = \frac{\Delta p_i}{\|\Delta p_i\|},\quad
    b = \frac{z_d \times t}{\|z_d \times t\|},\quad t' = b \times z_d,

with :math:`\Delta p_i = p_{i+1} - p_{i-1}` (central difference; one-sided,
:math:`p_2 - p_1` and :math:`p_N - p_{N-1}`, at the ends). :math:`(t', b, z_d)` is right-handed
and orthonormal: :math:`t'` is the travel direction made perpendicular to the desired axis, b
points across the seam. A pose whose tangent is (nearly) parallel to :math:`z_d` (an approach
along the tool axis) or zero has no such frame: it takes the tangent of the nearest pose (by
index, the earlier on a tie) that has one. A pose equal to an earlier one (the same seven
numbers) takes that pose's frame, so a pose's frame depends on its numbers alone.

With the actual tool axis z (third column of the tool rotation R):

.. math::

    \alpha = \operatorname{atan2}(z\cdot t', z\cdot z_d)\ \text{(travel, lead/lag)},\qquad
    \beta = \operatorname{atan2}(z\cdot b, z\cdot z_d)\ \text{(work)},

and, where the rotation about the torch axis is not free, the **twist** about it: with
:math:`M = R_d^\top R` (columns :math:`x, y` of R against :math:`x_d, y_d` of :math:`R_d`),

.. math::

    \gamma = \operatorname{atan2}(M_{10} - M_{01},\ M_{00} + M_{11})
           = 2\operatorname{atan2}(w_z, w),

the twist angle of the swing-twist split of M (quaternion :math:`(w, w_x, w_y, w_z)`).

Derivatives for first-order methods, with :math:`\dot z = \omega \times z` and
:math:`s = z\cdot t'`, :math:`c = z\cdot z_d`:
:math:`\partial\alpha/\partial\omega = (c\, z\times t' - s\, z\times z_d)/(s^2 + c^2)`
(β alike with b), and with :math:`N = M_{10} - M_{01}`, :math:`D = M_{00} + M_{11}`:
:math:`\partial N/\partial\omega = x\times y_d - y\times x_d`,
:math:`\partial D/\partial\omega = x\times x_d + y\times y_d`,
:math:`\partial\gamma/\partial\omega = (D\,\partial N - N\,\partial D)/(N^2 + D^2)`.

The verifier (:mod:`redres.spatial.verify`) computes the same angles with its own code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from redres.core.robot import FloatArray
from redres.spatial.rotations import quaternion_to_matrix

if TYPE_CHECKING:
    from redres.spatial.scenario import SpatialScenario

_PARALLEL = 1e-9
"""|z_d × t| below this: the tangent runs along the tool axis (no frame of its own)."""


class NoPathFrame(ValueError):
    """No pose of the path has a tangent across its tool axis."""


def path_frames(positions: FloatArray, axes: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The travel directions t' and binormals b ``(N, 3)`` of the poses (module docstring).

    Args:
        positions: the path's positions ``(N, 3)`` [m].
        axes: the desired tool axes :math:`z_d` ``(N, 3)`` (unit).

    Raises:
        NoPathFrame: fewer than two distinct positions, or every tangent along its tool axis.
    """
    positions = np.asarray(positions, dtype=float)
    axes = np.asarray(axes, dtype=float)
    count = positions.shape[0]
    if count < 2:
        raise NoPathFrame("a path of one pose has no travel direction")
    delta = np.empty_like(positions)
    delta[1:-1] = positions[2:] - positions[:-2]
    delta[0] = positions[1] - positions[0]
    delta[-1] = positions[-1] - positions[-2]
    length = np.linalg.norm(delta, axis=1)
    tangent = delta / np.where(length > 0.0, length, 1.0)[:, None]
    across = np.cross(axes, tangent)
    valid = (length > 0.0) & (np.linalg.norm(across, axis=1) > _PARALLEL)
    if not np.any(valid):
        raise NoPathFrame("every pose's travel direction runs along its tool axis")
    found = np.flatnonzero(valid)
    for i in np.flatnonzero(~valid):  # the nearest pose with a frame, the earlier on a tie
        nearest = found[np.argmin(np.abs(found - i) * 2 + (found > i))]
        tangent[i] = tangent[nearest]
        across[i] = np.cross(axes[i], tangent[i])
        if np.linalg.norm(across[i]) <= _PARALLEL:
            raise NoPathFrame(f"pose {i + 1}: its tool axis runs along pose {nearest + 1}'s path")
    binormal = across / np.linalg.norm(across, axis=1)[:, None]
    travel = np.cross(binormal, axes)
    return travel, binormal


@dataclass(frozen=True, eq=False)
class WeldTolerance:
    """The travel and work angle tolerances of a problem, with each pose's path frame.

    Attributes:
        travel: :math:`|\\alpha|` at most this [rad].
        work: :math:`|\\beta|` at most this [rad].
        twist: :math:`|\\gamma|` at most this [rad]; ``None``: the rotation about the torch
            axis is free.
        travel_dirs, binormals: t' and b of each pose ``(N, 3)`` (:func:`path_frames`).
        targets: the poses ``(N, 7)`` whose frames these are.
    """

    travel: float
    work: float
    twist: float | None
    travel_dirs: FloatArray
    binormals: FloatArray
    targets: FloatArray

    def __post_init__(self) -> None:
        lookup: dict[bytes, int] = {}
        for i, row in enumerate(np.ascontiguousarray(self.targets, dtype=float)):
            lookup.setdefault(row.tobytes(), i)  # an equal later pose takes the first's frame
        object.__setattr__(self, "_lookup", lookup)

    @property
    def limits(self) -> FloatArray:
        """Tolerances of :meth:`errors`' columns ``(k,)`` [rad]: travel, work (, twist)."""
        values = [self.travel, self.work] + ([] if self.twist is None else [self.twist])
        return np.array(values)

    @property
    def inner_angle(self) -> float:
        """The largest angle [rad] whose cone about :math:`z_d` (free axis) or rotation ball
        about :math:`R_d` lies inside the tolerance: each of α, β (and γ) is at most the
        angle between the axes (the whole rotation's angle)."""
        return float(np.min(self.limits))

    @property
    def outer_angle(self) -> float:
        """The largest angle [rad] between the tool axes (free axis) or of the whole rotation
        a pose within the tolerance can have: the box's corner,
        :math:`\\arctan\\sqrt{\\tan^2\\alpha + \\tan^2\\beta}`, plus the twist when bounded."""
        corner = math.atan(math.hypot(math.tan(self.travel), math.tan(self.work)))
        return corner + (0.0 if self.twist is None else self.twist)

    def frame(self, target: FloatArray) -> tuple[FloatArray, FloatArray]:
        """t' and b of a target row ``(7,)`` or rows ``(..., 7)`` (``(..., 3)`` each)."""
        rows = np.ascontiguousarray(target, dtype=float)
        flat = rows.reshape(-1, rows.shape[-1])
        lookup: dict[bytes, int] = self.__dict__["_lookup"]
        try:
            index = np.array([lookup[row.tobytes()] for row in flat], dtype=int)
        except KeyError:
            raise ValueError("a target that is not one of the problem's poses") from None
        shape = rows.shape[:-1] + (3,)
        return self.travel_dirs[index].reshape(shape), self.binormals[index].reshape(shape)

    def errors(self, rot: FloatArray, desired: FloatArray, target: FloatArray) -> FloatArray:
        """:math:`|\\alpha|, |\\beta|` (and :math:`|\\gamma|`) ``(..., k)`` [rad]."""
        travel, binormal = self.frame(target)
        angles = np.abs(weld_angles(rot, desired, travel, binormal))
        return angles if self.twist is not None else angles[..., :2]

    def residual_jacobian(
        self, rot: FloatArray, desired: FloatArray, target: FloatArray, angular: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Residual ``(3,)`` :math:`-(\\alpha, \\beta, \\gamma)` [rad] of one configuration and
        its Jacobian ``(3, n)`` (:math:`\\dot r = -J\\dot q`); with a free torch axis the
        third entry and row are 0. ``angular``: the angular rows of the world Jacobian."""
        travel, binormal = self.frame(target)
        values, gradients = weld_angle_gradients(rot, desired, travel, binormal)
        if self.twist is None:
            values[2] = 0.0
            gradients[2] = 0.0
        return -values, gradients @ angular


def weld_angles(
    rot: FloatArray, desired: FloatArray, travel: FloatArray, binormal: FloatArray
) -> FloatArray:
    """Travel, work and twist angles ``(..., 3)`` [rad] of tool rotations ``(..., 3, 3)``
    against targets ``(..., 3, 3)`` in the path frames ``(..., 3)`` (module docstring)."""
    z = rot[..., :, 2]
    z_d = desired[..., :, 2]
    cos = np.sum(z * z_d, axis=-1)
    alpha = np.arctan2(np.sum(z * travel, axis=-1), cos)
    beta = np.arctan2(np.sum(z * binormal, axis=-1), cos)
    m = np.swapaxes(desired, -1, -2) @ rot
    gamma = np.arctan2(m[..., 1, 0] - m[..., 0, 1], m[..., 0, 0] + m[..., 1, 1])
    return np.stack([alpha, beta, gamma], axis=-1)


def weld_angle_gradients(
    rot: FloatArray, desired: FloatArray, travel: FloatArray, binormal: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The angles ``(3,)`` of one rotation and their gradients ``(3, 3)`` with respect to the
    tool's angular velocity ω (module docstring)."""
    x, y, z = rot[:, 0], rot[:, 1], rot[:, 2]
    x_d, y_d, z_d = desired[:, 0], desired[:, 1], desired[:, 2]
    cos = float(z @ z_d)
    d_cos = np.cross(z, z_d)
    rows = []
    values = []
    for direction in (travel, binormal):
        sin = float(z @ direction)
        values.append(math.atan2(sin, cos))
        rows.append((cos * np.cross(z, direction) - sin * d_cos) / (sin * sin + cos * cos))
    num = float(y_d @ x - x_d @ y)
    den = float(x_d @ x + y_d @ y)
    d_num = np.cross(x, y_d) - np.cross(y, x_d)
    d_den = np.cross(x, x_d) + np.cross(y, y_d)
    values.append(math.atan2(num, den))
    rows.append((den * d_num - num * d_den) / (num * num + den * den))
    return np.array(values), np.array(rows)


def weld_tolerance(scenario: SpatialScenario, targets: FloatArray) -> WeldTolerance | None:
    """The welder's angles of a scenario with their path frames (None: the cone)."""
    spec = scenario.tolerance
    if spec.travel_angle is None or spec.work_angle is None:
        return None
    travel, binormal = path_frames(targets[:, :3], quaternion_to_matrix(targets[:, 3:])[:, :, 2])
    return WeldTolerance(
        spec.travel_angle, spec.work_angle, spec.twist_angle, travel, binormal, targets
    )
