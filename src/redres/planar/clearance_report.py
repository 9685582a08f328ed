r"""What a planar run's clearance means: which pair binds, and the whole links' clearance.

A planar scenario constrains its *control points* (and the links listed in
``clearance.links``) to keep d0 from every obstacle; the rest of each link is free to come
closer. A run reported ``min clearance 15.000 mm`` while link 4 came within 11.8 mm of the
obstacle. So the summary gives both figures, each with the pose and the pair where it
occurs, and says what was constrained:

* the constrained minimum :math:`\min_i \min_{p, o} (\|p_i - c_o\| - r_o)` over the control
  points p (and the constrained links' closest points), the figure d0 is checked against;
* the whole-link minimum :math:`\min_i \min_{L, o} d(\overline{J_{L-1} J_L}, c_o) - r_o` over
  every link segment of the arm, constrained or not.

Computed from the trajectory and the scenario alone, with the kinematics written out here
(cumulative joint angles) and the verifier's distance of each obstacle shape
(:data:`~redres.planar.verify_shapes.DISTANCES`): nothing comes from a solver or the model.
:func:`whole_link_clearance` gives the pictures the same whole-link figure per pose.

:func:`clearance_pair_names` names the entries of a planar problem's
:meth:`~redres.core.problem.Problem.clearances` vector, so an unmet pose can say which pair binds
(:meth:`~redres.core.problem.Problem.binding_pair`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from redres.planar.verify_shapes import DISTANCES
from redres.scenario.model import Scenario


@dataclass(frozen=True)
class Closest:
    """The smallest clearance of a set of pairs over the poses, and where it occurs.

    Attributes:
        clearance_m: the clearance [m] (negative inside the obstacle).
        pose: the pose (1..N).
        part: what on the arm: ``control point 2 (link 3 at 0.5)`` or ``link 4``.
        obstacle: the obstacle's name, or its key in the scenario file, ``obstacles[0]``.
    """

    clearance_m: float
    pose: int
    part: str
    obstacle: str

    def as_dict(self) -> dict[str, Any]:
        return {"pose": self.pose, "part": self.part, "obstacle": self.obstacle}

    @property
    def where(self) -> str:
        """``pose 34, link 4 and obstacles[0]``."""
        return f"pose {self.pose}, {self.part} and {self.obstacle}"


def obstacle_label(index: int, obstacle: Any = None) -> str:
    """An obstacle as messages name it: its own ``name`` when it has one, else its key in the
    scenario file, ``obstacles[0]``."""
    name = getattr(obstacle, "name", "")
    return name if isinstance(name, str) and name else f"obstacles[{index}]"


def control_point_label(index: int, link: int, fraction: float) -> str:
    """``control point 2 (link 3 at 0.5)``: 1-based, as the file's rows read."""
    return f"control point {index + 1} (link {link} at {fraction:g})"


def constrained_label(scenario: Scenario) -> str:
    """What keeps d0: ``control points``, ``links 2, 3``, both, or ``nothing``."""
    parts = []
    if scenario.clearance.control_points:
        parts.append("control points")
    links = scenario.clearance.links
    if links:
        n = scenario.robot.n_joints
        parts.append(
            "whole links" if set(links) == set(range(1, n + 1)) else
            ("link " if len(links) == 1 else "links ") + ", ".join(str(k) for k in links)
        )  # fmt: skip
    return " and ".join(parts) or "nothing"


def _joints(scenario: Scenario, trajectory: np.ndarray) -> np.ndarray:
    """Joint positions ``(k, n + 1, 2)`` [m] of rows ``(k, n)``: base, then each link's end."""
    robot: Any = scenario.robot  # a planar arm's description (link lengths, base)
    lengths = np.asarray(robot.link_lengths, dtype=float)
    angles = np.cumsum(trajectory, axis=1)  # absolute angle of each link
    steps = np.stack([lengths * np.cos(angles), lengths * np.sin(angles)], axis=-1)
    base = np.asarray(robot.base, dtype=float)
    start = np.broadcast_to(base, (trajectory.shape[0], 1, 2))
    return np.concatenate([start, base + np.cumsum(steps, axis=1)], axis=1)


def _closest(values: np.ndarray, parts: list[str], obstacles: list[str]) -> Closest | None:
    """The smallest of ``values`` ``(poses, parts, obstacles)``."""
    if values.size == 0:
        return None
    i, p, o = np.unravel_index(int(np.argmin(values)), values.shape)
    return Closest(float(values[i, p, o]), int(i) + 1, parts[p], obstacles[o])


def _point_clearance(points: np.ndarray, obstacle: Any) -> np.ndarray:
    """Clearance [m] of points ``(..., 2)`` from an obstacle, by the verifier's distance of
    its shape (:data:`~redres.planar.verify_shapes.DISTANCES`)."""
    distance = DISTANCES[obstacle.kind][0]
    flat = np.asarray(points, dtype=float).reshape(-1, 2).tolist()
    values = [distance((x, y), obstacle) for x, y in flat]
    return np.array(values, dtype=float).reshape(np.shape(points)[:-1])


def _segment_clearance(a: np.ndarray, b: np.ndarray, obstacle: Any) -> np.ndarray:
    """Clearance [m] of segments ``[a, b]`` ``(..., 2)`` from an obstacle (as
    :func:`_point_clearance`, the verifier's segment distance)."""
    distance = DISTANCES[obstacle.kind][1]
    starts = np.asarray(a, dtype=float).reshape(-1, 2).tolist()
    ends = np.asarray(b, dtype=float).reshape(-1, 2).tolist()
    values = [distance(tuple(p), tuple(q), obstacle) for p, q in zip(starts, ends, strict=True)]
    return np.array(values, dtype=float).reshape(np.shape(a)[:-1])


def link_clearances(joints: np.ndarray, obstacles: Sequence[Any]) -> np.ndarray:
    """Clearance [m] of every link from its nearest obstacle, ``(k, n)``, from the joint
    positions ``(k, n + 1, 2)`` [m] (base, joints, tool tip); ``inf`` without obstacles."""
    a, b = joints[:, :-1, :], joints[:, 1:, :]
    best = np.full(a.shape[:2], np.inf)
    for obstacle in obstacles:
        best = np.minimum(best, _segment_clearance(a, b, obstacle))
    return best


def whole_link_clearance(joints: np.ndarray, obstacles: Sequence[Any]) -> np.ndarray:
    """The smallest clearance [m] of any link of each pose, ``(k,)`` (see
    :func:`link_clearances`): what a run that keeps only control points d0 away says nothing
    about, since a link can cross an obstacle's d0 ring between two control points."""
    per_link = link_clearances(joints, obstacles)
    if per_link.shape[1] == 0:
        return np.full(joints.shape[0], np.inf)
    return np.asarray(np.min(per_link, axis=1), dtype=float)


def clearance_figures(
    scenario: Scenario, trajectory: np.ndarray
) -> tuple[Closest | None, Closest | None]:
    """The constrained minimum and the whole-link minimum over poses 1.. of ``trajectory``.

    Either is ``None`` when there is nothing to measure (no obstacle, no pose, nothing
    constrained); rows with non-finite joints are skipped.
    """
    traj = np.asarray(trajectory, dtype=float)
    n = scenario.robot.n_joints
    if not scenario.obstacles or traj.ndim != 2 or traj.shape[0] < 2 or traj.shape[1] != n:
        return None, None
    rows = traj[1:]
    finite = np.all(np.isfinite(rows), axis=1)
    poses = np.flatnonzero(finite)
    if poses.size == 0:
        return None, None
    joints = _joints(scenario, rows[poses])
    starts, ends = joints[:, :-1], joints[:, 1:]
    obstacles = [obstacle_label(k, o) for k, o in enumerate(scenario.obstacles)]
    links = np.stack(
        [_segment_clearance(starts, ends, o) for o in scenario.obstacles], axis=-1
    )  # (poses, n links, obstacles)
    constrained_parts: list[str] = []
    constrained = []
    for k, (link, fraction) in enumerate(scenario.clearance.control_points):
        point = starts[:, link - 1] + fraction * (ends[:, link - 1] - starts[:, link - 1])
        constrained.append([_point_clearance(point, o) for o in scenario.obstacles])
        constrained_parts.append(control_point_label(k, link, fraction))
    for link in scenario.clearance.links:
        constrained.append(list(links[:, link - 1].T))
        constrained_parts.append(f"link {link}")
    whole = _renumber(_closest(links, [f"link {k}" for k in range(1, n + 1)], obstacles), poses)
    if not constrained:
        return None, whole
    values = np.transpose(np.asarray(constrained), (2, 0, 1))  # (poses, parts, obstacles)
    return _renumber(_closest(values, constrained_parts, obstacles), poses), whole


def _renumber(closest: Closest | None, poses: np.ndarray) -> Closest | None:
    """``closest`` with its pose counted among all poses, not only the finite ones."""
    if closest is None:
        return None
    return Closest(
        closest.clearance_m, int(poses[closest.pose - 1]) + 1, closest.part, closest.obstacle
    )


def clearance_summary(scenario: Scenario, trajectory: np.ndarray) -> dict[str, Any]:
    """The ``summary.json`` keys of a planar run's clearance (none for a spatial arm).

    ``clearance_constrained`` says what kept d0; ``min_clearance_at`` where the constrained
    minimum (``min_clearance_m``) occurs; ``min_link_clearance_m`` and
    ``min_link_clearance_at`` the whole links' minimum, constrained or not (its
    ``constrained``: whether that link is one of ``clearance.links``).
    """
    if not scenario.obstacles:
        return {}
    constrained, whole = clearance_figures(scenario, trajectory)
    constrained_links = {f"link {k}" for k in scenario.clearance.links}
    return {
        "clearance_constrained": constrained_label(scenario),
        "min_clearance_at": None if constrained is None else constrained.as_dict(),
        "min_link_clearance_m": None if whole is None else whole.clearance_m,
        "min_link_clearance_at": None
        if whole is None
        else whole.as_dict() | {"constrained": whole.part in constrained_links},
    }


def clearance_pair_names(problem: Any) -> list[str]:
    """A name per entry of a planar problem's ``clearances(q)``: ``control point 1 (link 2
    at 0.5) and obstacles[0]``, ...: control points by obstacle, then links by obstacle;
    remembered on the (frozen) problem, whose every pose record asks for them."""
    memo: dict[str, list[str]] = problem.__dict__.setdefault("_clearance_pair_names", {})
    if "names" not in memo:
        memo["names"] = _pair_names(problem)
    return list(memo["names"])


def _pair_names(problem: Any) -> list[str]:
    obstacles = [obstacle_label(j, o) for j, o in enumerate(problem.obstacles)]
    names: list[str] = []
    for k, (link, fraction) in enumerate(np.asarray(problem.control_points).reshape(-1, 2)):
        part = control_point_label(k, int(link), float(fraction))
        names.extend(f"{part} and {o}" for o in obstacles)
    for link in problem.clearance_links:
        names.extend(f"link {link} and {o}" for o in obstacles)
    return names
