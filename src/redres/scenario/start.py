r"""A start configuration: inverse kinematics of pose 1, ranked by clearance and seed distance.

:func:`ik_candidates` is the one place that lists configurations reaching a pose:

- the kind's analytic branches (:attr:`redres.core.kinds.RobotKind.pose_branches`; for URDF arms
  :func:`redres.spatial.start_branches.pose_branches`, EAIK): every branch of the pose for a
  6-joint arm with a prescribed tool rotation, else every branch at ``grid`` values of the
  redundant coordinates (free tool angle, locked joints) including the seed's own;
- then, unless the branches are complete, the kind's numeric multi-start IK
  (:func:`redres.spatial.ik.pose_ik` for URDF arms, :func:`redres.planar.ik.pose_ik` for
  planar arms), started from the seed and from ``samples - 1`` configurations drawn uniformly
  within the joint limits (±π around the seed for an unlimited joint) by a seeded generator.

Without EAIK, or for a chain it cannot decompose, the numeric starts alone;
:meth:`Candidates.describe` says which were used. :func:`start_solutions` scores the distinct
candidates with the scenario's own check (tolerance, d0, limits) and sorts them: those that
meet pose 1 first, nearest the seed (Euclidean distance [rad]) first. ``redres ik`` prints
them; ``initial_joints = "ik"`` takes the first at load time (:func:`resolve_ik_start`).
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from dataclasses import dataclass
from typing import Any, TypeVar, cast

import numpy as np

from redres.core.kinds import PoseBranches, build_problem, kind_of
from redres.core.robot import FloatArray
from redres.errors import ScenarioError
from redres.scenario.model import Scenario

DEFAULT_SAMPLES = 64
DEFAULT_GRID = 36
"""Values of the redundant coordinates at which the analytic branches are taken."""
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
        source: who found it: the analytic solver ("EAIK") or "numeric".
    """

    q: tuple[float, ...]
    position_error_m: float
    orientation_error_rad: float
    clearance_m: float
    distance_rad: float
    meets: bool
    source: str = "numeric"


@dataclass(frozen=True)
class Candidates:
    """Configurations that (may) reach pose 1: ``q`` ``(B, n)`` [rad], the analytic branches
    first (``branches``, ``None`` when the kind has no analytic IK), then the results of
    ``starts`` numeric starts (0 when the branches are complete)."""

    q: FloatArray
    branches: PoseBranches | None
    starts: int

    @property
    def analytic(self) -> int:
        """How many rows of ``q`` are analytic branches."""
        return 0 if self.branches is None else int(self.branches.q.shape[0])

    def describe(self) -> str:
        """Which solvers listed them, for ``redres ik``."""
        numeric = f"numeric starts: {self.starts}"
        b = self.branches
        if b is None:
            return numeric
        if b.unavailable:
            return f"{numeric} ({b.unavailable})"
        analytic = f"analytic branches ({b.solver}): {self.analytic}"
        if b.complete:
            return analytic
        return f"{analytic} at {b.values} values of {', '.join(b.coordinates)}; {numeric}"


@dataclass(frozen=True)
class StartSearch:
    """The distinct solutions of pose 1, best first, and the candidates they came from."""

    solutions: list[StartSolution]
    candidates: Candidates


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
    scenario: Scenario,
    seed: FloatArray,
    samples: int,
    rng: np.random.Generator,
    grid: int = DEFAULT_GRID,
) -> Candidates:
    """Configurations that (may) reach pose 1 (see the module docstring); unconverged numeric
    ones are scored later."""
    kind = kind_of(scenario)
    seed = np.asarray(seed, dtype=float)
    target = np.asarray(scenario.targets[0], dtype=float)
    branches = kind.pose_branches(scenario, seed, target, grid)
    if branches is not None and branches.complete and not branches.unavailable:
        return Candidates(branches.q, branches, 0)
    starts = _starts(scenario, seed, samples, rng)
    numeric = kind.pose_ik(scenario, starts, target)
    analytic = np.zeros((0, seed.size)) if branches is None else branches.q
    return Candidates(np.vstack([analytic, numeric]), branches, samples)


def start_search(
    scenario: Scenario,
    seed: FloatArray | None = None,
    *,
    samples: int = DEFAULT_SAMPLES,
    rng: np.random.Generator | None = None,
    grid: int = DEFAULT_GRID,
) -> StartSearch:
    """The distinct IK solutions of pose 1 found, best first (see the module docstring).

    Args:
        scenario: the scenario (its pose 1, tolerance, obstacles, d0 and limits).
        seed: the seed configuration [rad]; default the middle of the limits.
        samples: starts of the numeric solver (the seed and ``samples - 1`` random ones).
        rng: the generator of the random starts (default seeded with the scenario's seed).
        grid: values of the redundant coordinates for the analytic branches.
    """
    seed_q = default_seed(scenario) if seed is None else np.asarray(seed, dtype=float)
    rng = np.random.default_rng(scenario.seed) if rng is None else rng
    problem = build_problem(scenario)
    limits = problem.robot.joint_limits
    target = np.asarray(scenario.targets[0], dtype=float)
    candidates = ik_candidates(scenario, seed_q, samples, rng, grid)
    solver = "numeric" if candidates.branches is None else candidates.branches.solver
    found: list[StartSolution] = []
    for row, q in enumerate(candidates.q):
        errors, clearances, constraints = problem.check(q, target)
        inside = limits is None or bool(np.all((q >= limits[:, 0]) & (q <= limits[:, 1])))
        if not errors[0] <= 10 * problem.task_tolerances[0]:
            continue  # a start that did not converge: no solution
        if any(np.max(np.abs(q - np.asarray(s.q))) < DISTINCT_RAD for s in found):
            continue  # analytic branches come first, so a duplicate keeps the exact one
        found.append(
            StartSolution(
                q=tuple(float(v) for v in q),
                position_error_m=float(errors[0]),
                orientation_error_rad=float(errors[1]),
                clearance_m=float(np.min(clearances)) if clearances.size else float("inf"),
                distance_rad=float(np.linalg.norm(q - seed_q)),
                meets=bool(np.all(constraints <= 0.0)) and inside,
                source=solver if row < candidates.analytic else "numeric",
            )
        )
    solutions = sorted(found, key=lambda s: (not s.meets, s.distance_rad))
    return StartSearch(solutions, candidates)


def start_solutions(
    scenario: Scenario,
    seed: FloatArray | None = None,
    *,
    samples: int = DEFAULT_SAMPLES,
    rng: np.random.Generator | None = None,
    grid: int = DEFAULT_GRID,
) -> list[StartSolution]:
    """:attr:`StartSearch.solutions` of :func:`start_search` (the same arguments)."""
    return start_search(scenario, seed, samples=samples, rng=rng, grid=grid).solutions


def initial_joints_line(q: tuple[float, ...]) -> str:
    """The scenario line that starts from ``q`` (shortest round-trip floats)."""
    return "initial_joints = [" + ", ".join(repr(v) for v in q) + "]"


_IK_LINE = re.compile(
    r"""[ \t]*initial_joints\s*=\s*["'](ik|free)["'][ \t]*(#.*)?$""", re.MULTILINE
)
_IK_VALUE = re.compile(r"""(\binitial_joints\s*=\s*)["'](ik|free)["']""")
_ROBOT_HEADER = re.compile(r"""^[ \t]*\[[ \t]*robot[ \t]*\][ \t]*(#.*)?$""", re.MULTILINE)


ScenarioT = TypeVar("ScenarioT", bound=Scenario)


def meets_pose_1(scenario: Scenario, q: FloatArray | tuple[float, ...]) -> bool:
    """Whether ``q`` meets pose 1 of ``scenario``: within tolerance, clearance at least d0,
    inside the joint limits (the check :func:`start_search` scores solutions with)."""
    problem = build_problem(scenario)
    q = np.asarray(q, dtype=float)
    limits = problem.robot.joint_limits
    if q.shape != (problem.n_joints,) or not np.all(np.isfinite(q)):
        return False
    _, _, constraints = problem.check(q, np.asarray(scenario.targets[0], dtype=float))
    inside = limits is None or bool(np.all((q >= limits[:, 0]) & (q <= limits[:, 1])))
    return bool(np.all(constraints <= 0.0)) and inside


def resolve_ik_start(scenario: ScenarioT, *, free: bool = False) -> ScenarioT:
    """``scenario`` starting from the best IK solution of pose 1 (``initial_joints = "ik"``).

    With ``free`` (``initial_joints = "free"`` or none), the same configuration is the
    solution's own at pose 1: pose 1 is solved as any pose, with no previous configuration to
    stay near, so the solution nearest the middle of the limits that meets it (clearance
    included) is taken; the trajectory's first row is that configuration, the step to pose 1
    is nil and the total counts the steps between poses 1..N (``scenario.start`` says
    ``"free"``).

    The solution is remembered per scenario content, in the process and in the user's cache
    folder (:mod:`redres.scenario.start_cache`), and checked again before it is reused. The
    scenario's text gets the numbers in place of ``"ik"`` (or ``"free"``, or a line added
    under ``[robot]`` when it had none), so the copy in a result folder starts where the run
    did, whatever later versions of the solver would find.
    """
    from redres.scenario.start_cache import cached_start

    def solve() -> tuple[float, ...]:
        solutions = [s for s in start_solutions(scenario) if s.meets]
        if not solutions:
            raise ScenarioError(
                scenario.source,
                "robot.initial_joints",
                "no IK solution of pose 1 meets the tolerance, d0 and the joint limits",
                "free" if free else "ik",
            )
        return solutions[0].q

    best, _ = cached_start(scenario, solve, lambda q: meets_pose_1(scenario, q))
    robot = dataclasses.replace(cast(Any, scenario.robot), initial_joints=best)
    text = text_with_start(scenario.text, best)
    return dataclasses.replace(scenario, robot=robot, text=text, start="free" if free else "ik")


def text_with_start(text: str, q: tuple[float, ...]) -> str:
    """The scenario ``text`` with ``initial_joints = "ik"`` (or ``"free"``) replaced by the
    numbers ``q``, or with a line ``initial_joints = [...]`` added under ``[robot]`` when the
    text has none (a free start).

    The value is edited where it is written, whatever the spelling of the key (a line of
    ``[robot]``, a dotted ``robot.initial_joints``, an inline table), each candidate checked
    by parsing the result; a plain line also gets a comment saying what it was. A text none
    of them fits is returned as it is (a reload then finds the start again, remembered).
    """
    numbers = "[" + ", ".join(repr(v) for v in q) + "]"
    expected = tomllib.loads(text)
    absent = "initial_joints" not in expected["robot"]
    expected["robot"]["initial_joints"] = list(q)
    candidates = []
    for match in _IK_VALUE.finditer(text):
        line_start = text.rfind("\n", 0, match.start()) + 1
        whole_line = _IK_LINE.match(text, line_start) is not None
        note = f'  # was "{match.group(2)}": {_CHOSEN}' if whole_line else ""
        candidates.append(
            text[: match.start()] + match.group(1) + numbers + note + text[match.end() :]
        )
    if absent:
        for match in _ROBOT_HEADER.finditer(text):
            line = f"initial_joints = {numbers}  # none given (a free start): {_CHOSEN}\n"
            end = match.end() + 1 if text[match.end() : match.end() + 1] == "\n" else match.end()
            prefix = text[:end] if text[:end].endswith("\n") else text[:end] + "\n"
            candidates.append(prefix + line + text[end:])
    for edited in candidates:
        try:
            if tomllib.loads(edited) == expected:
                return edited
        except tomllib.TOMLDecodeError:
            continue
    return text


_CHOSEN = "IK of pose 1 at load time"
