"""The verifier's own seam frames and torch angles (a welder's tolerance), from the targets.

Part of the independent spatial verifier (:mod:`redres.spatial.verify`): written out here on
plain floats, sharing nothing with :mod:`redres.spatial.weld_angles`, which states the same
definitions for the solvers. For pose i with positions p and desired torch axis z_d:
t = (p_{i+1} - p_{i-1}) / |·| (one-sided at the two ends), b = z_d × t / |z_d × t|,
t' = b × z_d; with the actual axis z, travel α = atan2(z·t', z·z_d), work
β = atan2(z·b, z·z_d), and the twist about the torch axis γ = atan2(M10 - M01, M00 + M11),
M = R_dᵀR.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Vec = tuple[float, float, float]


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(a: Vec) -> tuple[Vec, float]:
    size = math.sqrt(_dot(a, a))
    return ((a[0] / size, a[1] / size, a[2] / size) if size > 0.0 else a), size


def _column(r: np.ndarray, k: int) -> Vec:
    return (float(r[0, k]), float(r[1, k]), float(r[2, k]))


def seam_frames(
    targets: np.ndarray, rotation_of: Callable[[np.ndarray], np.ndarray]
) -> list[tuple[Vec, Vec]]:
    """Each pose's travel direction t' and binormal b (module docstring).

    A pose whose t is zero or runs along z_d (|z_d × t| <= 1e-9) borrows t from the nearest
    pose that has a frame (the earlier on a tie); a pose equal in all seven numbers to an
    earlier one takes that pose's frame.

    Args:
        targets: rows ``(x, y, z, qw, qx, qy, qz)``.
        rotation_of: the verifier's quaternion-to-matrix conversion.
    """
    rows = [tuple(float(v) for v in row) for row in targets]
    count = len(rows)
    axes = [_column(rotation_of(np.asarray(row[3:])), 2) for row in rows]
    tangents: list[Vec | None] = []
    for i in range(count):
        before, after = rows[max(i - 1, 0)], rows[min(i + 1, count - 1)]
        t, length = _unit((after[0] - before[0], after[1] - before[1], after[2] - before[2]))
        across = _unit(_cross(axes[i], t))[1] if length > 0.0 else 0.0
        tangents.append(t if across > 1e-9 else None)
    have = [i for i, t in enumerate(tangents) if t is not None]
    frames: list[tuple[Vec, Vec]] = []
    first_of: dict[tuple[float, ...], int] = {}
    for i in range(count):
        earlier = first_of.setdefault(rows[i], i)
        if earlier < i:
            frames.append(frames[earlier])
            continue
        chosen = tangents[i]
        if chosen is None:
            chosen = tangents[min(have, key=lambda k: (abs(k - i), k))]
        assert chosen is not None  # the scenario was refused at load otherwise
        b = _unit(_cross(axes[i], chosen))[0]
        frames.append((_cross(b, axes[i]), b))
    return frames


def torch_angles(r: np.ndarray, rd: np.ndarray, frame: tuple[Vec, Vec]) -> tuple[float, ...]:
    """Travel, work and twist angles [rad] of tool rotation r against target rd in the pose's
    seam frame ``(t', b)`` (module docstring)."""
    z, z_d = _column(r, 2), _column(rd, 2)
    travel, binormal = frame
    along = _dot(z, z_d)
    x, y, x_d, y_d = _column(r, 0), _column(r, 1), _column(rd, 0), _column(rd, 1)
    return (
        math.atan2(_dot(z, travel), along),
        math.atan2(_dot(z, binormal), along),
        math.atan2(_dot(y_d, x) - _dot(x_d, y), _dot(x_d, x) + _dot(y_d, y)),
    )


@dataclass(frozen=True)
class PositionOnly:
    """A pose tolerance whose cone is replaced (by a welder's angles): position only."""

    position: float
    orientation: float = math.inf
