"""Robot kinds as plug-ins: each kind brings its scenario reader, problem, verifier, file copies
and drawing.

A kind is registered by its own module (``redres.planar.kind``, ``redres.spatial.kind``), which
this registry imports the first time the kind is asked for, after checking the extras it
needs; nothing here knows a concrete kind. Code outside a kind reaches it only through
:func:`kind_of` (a scenario's kind) and :func:`get_kind` (a kind by name), never by testing a
scenario's or a problem's type. Adding a kind (a DH table, an arm on a rail) is one package
with a ``kind`` module, plus its line in :data:`KIND_MODULES`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from redres.errors import MissingExtraError, UnknownNameError
from redres.extras import URDF, Extra

if TYPE_CHECKING:
    from redres.core.problem import Problem
    from redres.core.robot import FloatArray
    from redres.scenario.model import InputFile, Scenario
    from redres.scenario.schema import Table
    from redres.verify.verdict import Verification


@dataclass(frozen=True)
class RobotKind:
    """What a robot kind provides.

    Attributes:
        name: the kind's name, as ``[robot] kind = ...`` writes it.
        label: how messages name an arm of this kind ("a planar arm").
        parse: reads a scenario file's root table ``(root, text, base_dir)`` into the kind's
            scenario.
        build_problem: the kind's :class:`~redres.core.problem.Problem` of a scenario.
        verify: its independent verifier ``(scenario, trajectory, *, check_box,
            expect_complete, resume)`` (``resume``: figures of the poses already checked,
            :class:`~redres.verify.verdict.PoseFigures`).
        input_files: the files a scenario of this kind reads besides its TOML and a poses CSV
            (a URDF given by ``file``), which a result folder's copy carries
            (:class:`redres.scenario.model.InputFile`).
        pose_ik: numeric IK of one pose from many starts ``(scenario, starts (B, n), target)
            -> (B, n)``, or of one pose per start (``target (B, m)``): start configurations
            (:mod:`redres.scenario.start`), reachability (:mod:`redres.scenario.reachability`).
        pose_branches: analytic IK of one pose ``(scenario, seed (n,), target, grid) ->``
            :class:`PoseBranches` or ``None`` (none by default: numeric starts only).
        reachable_poses: which poses ``(N, m)`` the arm meets exactly, proven in closed form
            ``(scenario, targets) -> bool (N,)``, or ``None`` (none by default: the numeric
            check of :mod:`redres.scenario.reachability` decides every pose).
        branch_labels: the IK branch of each configuration ``(scenario, q (B, n)) -> [str]``
            ("shoulder/elbow/wrist" for 6R arms, "" where the kind defines none; none by
            default), as ``redres ik`` prints it.
        clearance_summary: extra ``summary.json`` entries on what the clearance means
            ``(scenario, trajectory) -> dict`` (planar: what was constrained, the whole links'
            own minimum; none by default).
        drawing: the module of :mod:`redres.plots` that draws it (the plots sit at the edge,
            so the kind names the module instead of importing it).
    """

    name: str
    label: str
    parse: Callable[[Table, str, Path | None], Scenario]
    build_problem: Callable[[Any], Problem]
    verify: Callable[..., Verification]
    pose_ik: Callable[[Any, FloatArray, FloatArray], FloatArray]
    drawing: str
    clearance_summary: Callable[[Any, FloatArray], dict[str, Any]] = lambda scenario, q: {}
    input_files: Callable[[Any], list[InputFile]] = lambda scenario: []
    pose_branches: Callable[[Any, FloatArray, FloatArray, int], PoseBranches | None] = (
        lambda scenario, seed, target, grid: None
    )
    branch_labels: Callable[[Any, FloatArray], list[str]] = lambda scenario, q: [""] * len(q)
    reachable_poses: Callable[[Any, FloatArray], FloatArray | None] = lambda scenario, targets: None


@dataclass(frozen=True)
class PoseBranches:
    """A kind's analytic IK branches of one pose (:attr:`RobotKind.pose_branches`).

    Attributes:
        q: the branches ``(B, n)`` [rad], each on the pose, within the joint limits.
        solver: who found them ("EAIK").
        values: redundant-coordinate values solved (1 for an arm without redundancy).
        coordinates: the redundant coordinates' names ("tool_angle", a locked joint's).
        complete: every solution of the pose (no redundant coordinate), so numeric starts
            could add none.
        unavailable: why there are none ("" when the solver ran).
    """

    q: FloatArray
    solver: str
    values: int
    coordinates: tuple[str, ...]
    complete: bool
    unavailable: str = ""


KIND_MODULES: dict[str, tuple[str, tuple[Extra, ...], str]] = {
    "planar": ("redres.planar.kind", (), "planar"),
    "urdf": ("redres.spatial.kind", (URDF,), "spatial (URDF)"),
}
"""Each kind's module (which calls :func:`register_kind`), the extras it cannot load without,
and how messages name its arms (known without loading the kind)."""

KINDS: dict[str, RobotKind] = {}


def register_kind(kind: RobotKind) -> None:
    """Add a kind to the registry (called by the kind's own module)."""
    KINDS[kind.name] = kind


def kind_names() -> list[str]:
    """The names of every known kind, loaded or not."""
    return sorted(set(KIND_MODULES) | set(KINDS))


def get_kind(name: str) -> RobotKind:
    """The kind called ``name``, its module loaded on first use.

    Raises:
        UnknownNameError: no such kind.
        MissingExtraError: the kind needs an extra that is not installed.
    """
    if name not in KINDS:
        if name not in KIND_MODULES:
            raise UnknownNameError("robot kind", name, kind_names())
        module, extras, _ = KIND_MODULES[name]
        for extra in extras:
            if extra.required and not extra.installed:
                raise MissingExtraError(extra.package, extra.name, f"a {KIND_MODULES[name][2]} arm")
        importlib.import_module(module)
    return KINDS[name]


def kind_label(name: str) -> str:
    """How messages name an arm of kind ``name`` ("spatial (URDF)"), without loading it."""
    if name in KINDS:
        return KINDS[name].label
    return KIND_MODULES[name][2] if name in KIND_MODULES else name


def kind_of(scenario: Scenario) -> RobotKind:
    """The kind of ``scenario``'s robot."""
    return get_kind(scenario.kind)


def build_problem(scenario: Scenario) -> Problem:
    """Turn a scenario into its kind's problem (the robot model built from its spec)."""
    return kind_of(scenario).build_problem(scenario)
