r"""A planar arm's reach in closed form: the poses its tool can meet exactly.

With the orientation :math:`\varphi` of pose :math:`(x, y, \varphi)` fixed, the last link is
fixed too, so the pose is met exactly when the wrist point
:math:`w = p - l_n(\cos\varphi, \sin\varphi)` lies in the annulus the first n − 1 links sweep
around the base b (revolute joints without limits, n − 1 ≥ 2 links):

.. math::

    r_{in} = \max(0,\; 2\max_{j<n} l_j - \sum_{j<n} l_j) \;\le\; \|w - b\|
    \;\le\; r_{out} = \sum_{j<n} l_j .

:func:`wrist_shortfall` is how far [m] the wrist lies outside it (0 inside). A pose inside is
reachable (orientation and position exact); one outside may still be met within the
tolerance, or not at all, which the numeric check decides
(:mod:`redres.scenario.reachability`).
"""

from __future__ import annotations

import numpy as np

from redres.core.robot import FloatArray
from redres.planar.scenario import PlanarScenario


def wrist_shortfall(lengths: FloatArray, base: FloatArray, targets: FloatArray) -> FloatArray:
    """How far [m] each target's wrist point lies outside the annulus ``(...,)`` (module
    docstring); ``targets`` ``(..., 3)`` as ``(x [m], y [m], phi [rad])``."""
    lengths = np.asarray(lengths, dtype=float)
    targets = np.asarray(targets, dtype=float)
    phi = targets[..., 2]
    wrist_x = targets[..., 0] - lengths[-1] * np.cos(phi) - base[0]
    wrist_y = targets[..., 1] - lengths[-1] * np.sin(phi) - base[1]
    distance = np.hypot(wrist_x, wrist_y)
    outer = float(np.sum(lengths[:-1]))
    inner = max(0.0, 2.0 * float(np.max(lengths[:-1])) - outer)
    return np.maximum(np.maximum(distance - outer, inner - distance), 0.0)


def reachable_poses(scenario: PlanarScenario, targets: FloatArray) -> FloatArray | None:
    """Which ``targets`` ``(N, 3)`` the arm meets exactly (bool ``(N,)``), in closed form; ``None``
    for an arm with joint limits (the annulus ignores them: the numeric check decides)."""
    spec = scenario.robot
    if spec.joint_limits is not None:
        return None
    shortfall = wrist_shortfall(np.array(spec.link_lengths), np.array(spec.base), targets)
    return np.asarray(shortfall <= 0.0)
