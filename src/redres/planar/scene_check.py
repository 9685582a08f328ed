"""Load-time sanity of a planar scene: an obstacle must not swallow the robot or its path.

An obstacle radius typed in the wrong unit (15 for 0.015 m) is a valid number, and the run
then ends in a puzzle (``best clearance -14.85 m < d0``). Two cases are certainly not what
the user meant, and are refused when the scenario is read, in one line naming the key:

* the robot's base lies inside the obstacle (:math:`\\|b - c\\| < r`): the first link starts
  inside it;
* every target position of the path lies inside it (:math:`\\|p_i - c\\| < r` for all i, up
  to rounding: a path on its surface is inside by the last bits of cos and sin).

A path that only passes through an obstacle (the paper's end-effector runs on its circle) is
not refused: only control points and links keep d0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from redres.errors import ScenarioError

ON_SURFACE = 1e-9
"""Relative distance inside an obstacle's radius that still counts as on its surface."""


def check_obstacles_against_scene(
    source: str, base: Sequence[float], targets: np.ndarray, obstacles: Sequence[Any]
) -> None:
    """Refuse an obstacle that contains the base or every target position.

    Args:
        source: the scenario file (for the message).
        base: the robot's base ``(x, y)`` [m].
        targets: the path's poses ``(N, 3)`` ``(x, y, phi)`` [m, m, rad].
        obstacles: the scene's obstacles; those with a ``center`` and a ``radius`` (discs)
            are checked.

    Raises:
        ScenarioError: naming ``obstacles[k].radius``, what it contains, and its value.
    """
    points = np.asarray(targets, dtype=float).reshape(-1, 3)[:, :2]
    for k, obstacle in enumerate(obstacles):
        center, radius = getattr(obstacle, "center", None), getattr(obstacle, "radius", None)
        if center is None or radius is None:
            continue
        cx, cy = float(center[0]), float(center[1])
        key = f"obstacles[{k}].radius"
        from_base = math.hypot(float(base[0]) - cx, float(base[1]) - cy)
        if from_base < radius:
            raise ScenarioError(
                source,
                key,
                f"the obstacle contains the robot's base ({from_base:.4g} m from its centre; "
                "a radius in metres?)",
                radius,
            )
        if points.shape[0]:
            farthest = float(np.max(np.hypot(points[:, 0] - cx, points[:, 1] - cy)))
            # A path on the obstacle's surface (the paper's runs on its circle) is no typo: its
            # targets' distances are the radius up to the rounding of cos and sin.
            if farthest < radius * (1.0 - ON_SURFACE):
                raise ScenarioError(
                    source,
                    key,
                    f"the obstacle contains the whole path (every target within "
                    f"{farthest:.4g} m of its centre; a radius in metres?)",
                    radius,
                )
