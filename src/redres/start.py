r"""A start configuration: inverse kinematics of pose 1, ranked by clearance and seed distance.

:func:`ik_candidates` is the one place that lists configurations reaching a pose: the kind's
numeric multi-start IK (:func:`redres.spatial.ik.pose_ik` for URDF arms,
:func:`redres.planar.ik.pose_ik` for planar arms), started from the seed and from
``samples - 1`` configurations drawn uniformly within the joint limits (±π around the seed for
an unlimited joint) by a seeded generator. Analytic branches (EAIK) plug in there.
:func:`start_solutions` scores the distinct candidates with the scenario's own check
(tolerance, d0, limits) and sorts them: those that meet pose 1 first, nearest the seed
(Euclidean distance [rad]) first. ``redres ik`` prints them; ``initial_joints = "ik"`` takes
the first at load time (:func:`resolve_ik_start`).
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from typing import Any, TypeVar, cast

import numpy as np

from redres.errors import ScenarioError
from redres.kinds import build_problem, kind_of
from redres.robots.base import FloatArray
from redres.scenario import Scenario

DEFAULT_SAMPLES = 64
DISTINCT_RAD = 1e-4  # candidates closer than this (max over joints) are one solution


@dataclass(frozen=True)
class StartSolution:
    """One configuration reaching pose 1.

    Attributes:
        q: the joints [rad].
        position_error_m, orientation_error_rad: pose errors as the scenario measures them.
        clearance_m: smallest clearance from the obstacles [m] (inf without any).
        distance_rad: ‖q − seed‖₂ [rad].
        meets: within tolerance, clearance ≥ d0 and inside the joint limits.
    """

    q: tuple[float, ...]
    position_error_m: float
    orientation_error_rad: float
    clearance_m: float
    distance_rad: float
    meets: bool


def default_seed(scenario: Scenario) -> FloatArray:
    """The middle of the joint limits (0 for an unlimited joint)."""
    limits = scenario.robot.joint_limits
    n = scenario.robot.n_joints
    if limits is None:
        return np.zeros(n)
    lo, hi = np.asarray(limits, dtype=float).T
    return np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)


def _starts(
    scenario: Scenario, seed: FloatArray, samples: int, rng: np.random.Generator
) -> FloatArray:
    n = scenario.robot.n_joints
    limits = scenario.robot.joint_limits
    lo, hi = seed - np.pi, seed + np.pi
    if limits is not None:
        bounds = np.asarray(limits, dtype=float)
        finite = np.isfinite(bounds[:, 0]) & np.isfinite(bounds[:, 1])
        lo, hi = np.where(finite, bounds[:, 0], lo), np.where(finite, bounds[:, 1], hi)
    return np.vstack([seed, rng.uniform(lo, hi, size=(max(samples - 1, 0), n))])


def ik_candidates(
    scenario: Scenario, seed: FloatArray, samples: int, rng: np.random.Generator
) -> FloatArray:
    """Configurations ``(B, n)`` that (may) reach pose 1, from the seed and random starts, by
    the scenario's kind (:attr:`redres.kinds.RobotKind.pose_ik`); unconverged ones are scored
    later."""
    starts = _starts(scenario, np.asarray(seed, dtype=float), samples, rng)
    target = np.asarray(scenario.targets[0], dtype=float)
    return kind_of(scenario).pose_ik(scenario, starts, target)


def start_solutions(
    scenario: Scenario,
    seed: FloatArray | None = None,
    *,
    samples: int = DEFAULT_SAMPLES,
    rng: np.random.Generator | None = None,
) -> list[StartSolution]:
    """The distinct IK solutions of pose 1 found, best first (see the module docstring).

    Args:
        scenario: the scenario (its pose 1, tolerance, obstacles, d0 and limits).
        seed: the seed configuration [rad]; default the middle of the limits.
        samples: starts of the numeric solver (the seed and ``samples - 1`` random ones).
        rng: the generator of the random starts (default seeded with the scenario's seed).
    """
    seed_q = default_seed(scenario) if seed is None else np.asarray(seed, dtype=float)
    rng = np.random.default_rng(scenario.seed) if rng is None else rng
    problem = build_problem(scenario)
    limits = problem.robot.joint_limits
    target = np.asarray(scenario.targets[0], dtype=float)
    found: list[StartSolution] = []
    for q in ik_candidates(scenario, seed_q, samples, rng):
        errors, clearances, constraints = problem.check(q, target)
        inside = limits is None or bool(np.all((q >= limits[:, 0]) & (q <= limits[:, 1])))
        if not errors[0] <= 10 * problem.task_tolerances[0]:
            continue  # a start that did not converge: no solution
        if any(np.max(np.abs(q - np.asarray(s.q))) < DISTINCT_RAD for s in found):
            continue
        found.append(
            StartSolution(
                q=tuple(float(v) for v in q),
                position_error_m=float(errors[0]),
                orientation_error_rad=float(errors[1]),
                clearance_m=float(np.min(clearances)) if clearances.size else float("inf"),
                distance_rad=float(np.linalg.norm(q - seed_q)),
                meets=bool(np.all(constraints <= 0.0)) and inside,
            )
        )
    return sorted(found, key=lambda s: (not s.meets, s.distance_rad))


def initial_joints_line(q: tuple[float, ...]) -> str:
    """The scenario line that starts from ``q`` (shortest round-trip floats)."""
    return "initial_joints = [" + ", ".join(repr(v) for v in q) + "]"


_IK_LINE = re.compile(r"""^(\s*initial_joints\s*=\s*)["']ik["']""", re.MULTILINE)


ScenarioT = TypeVar("ScenarioT", bound=Scenario)


def resolve_ik_start(scenario: ScenarioT) -> ScenarioT:
    """``scenario`` starting from the best IK solution of pose 1 (``initial_joints = "ik"``).

    The scenario's text gets the numbers in place of ``"ik"``, so the copy in a result folder
    starts where the run did, whatever later versions of the solver would find.
    """
    solutions = [s for s in start_solutions(scenario) if s.meets]
    if not solutions:
        raise ScenarioError(
            scenario.source,
            "robot.initial_joints",
            "no IK solution of pose 1 meets the tolerance, d0 and the joint limits",
            "ik",
        )
    best = solutions[0].q
    numbers = "[" + ", ".join(repr(v) for v in best) + "]"
    text = _IK_LINE.sub(
        lambda m: m.group(1) + numbers + '  # was "ik": IK of pose 1 at load time',
        scenario.text,
        count=1,
    )
    robot = dataclasses.replace(cast(Any, scenario.robot), initial_joints=best)
    return dataclasses.replace(scenario, robot=robot, text=text)
