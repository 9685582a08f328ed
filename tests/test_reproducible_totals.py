"""Totals that do not hang on the last bits of the input: every method's Σ|Δq| moves by at
most 1e-6 (relative) when the targets, the link lengths and the obstacle centres move by
1e-12 (paper-circle and panda-circle, a few poses each; the DP with its refinement)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from redres.core.kinds import build_problem
from redres.methods.registry import methods_for, plan_run, resolve
from redres.scenario.file import load_scenario
from redres.scenario.model import Scenario

EPSILON = 1e-12
"""How far each input moves [m] (targets' angles and quaternion entries too)."""
RELATIVE = 1e-6
POSES = {"paper-circle": 8, "panda-circle": 5}
SLOW = {"genetic"}  # a population per pose: seconds a pose; its totals are tested elsewhere
DIRECT_SEARCH = (
    "a direct search stops once its mesh is below mesh_tolerance (1e-6 rad a pose): a 1e-12 "
    "change of the inputs flips one poll comparison and the pose ends up to a mesh away; "
    "measured on paper-circle's 8 poses: totals 0.558087309225 vs 0.558078387359 and "
    "0.558094012422, 1.6e-5 relative"
)


def nudged(scenario: Scenario, rng: np.random.Generator) -> Scenario:
    """``scenario`` with every target entry, link length and obstacle centre moved by ±1e-12."""
    targets = np.asarray(scenario.targets, dtype=float)
    targets = targets + EPSILON * rng.choice([-1.0, 1.0], size=targets.shape)
    robot = scenario.robot
    if hasattr(robot, "link_lengths"):  # a planar arm (a URDF arm's lengths are its file's)
        lengths = tuple(length + EPSILON for length in robot.link_lengths)
        robot = dataclasses.replace(robot, link_lengths=lengths)  # type: ignore[type-var]
    obstacles = tuple(
        dataclasses.replace(o, center=tuple(c + EPSILON for c in o.center))  # type: ignore[type-var]
        for o in scenario.obstacles
    )
    return dataclasses.replace(scenario, targets=targets, robot=robot, obstacles=obstacles)


def _cases() -> list[object]:
    cases: list[object] = []
    for name, kind in (("paper-circle", "planar"), ("panda-circle", "urdf")):
        for method in methods_for(kind):
            if method in SLOW:
                continue
            marks = []
            if method == "reduced_pattern_search":
                marks.append(pytest.mark.xfail(strict=True, reason=DIRECT_SEARCH))
            cases.append(pytest.param(name, method, id=f"{name}-{method}", marks=marks))
    return cases


@pytest.mark.parametrize(("name", "method"), _cases())
def test_totals_agree_to_1e_6_when_the_inputs_move_by_1e_12(name: str, method: str) -> None:
    if name == "panda-circle":
        pytest.importorskip("yourdfpy")
    loaded = load_scenario(name)
    scenario = dataclasses.replace(loaded, targets=loaded.targets[: POSES[name]])
    totals = []
    for variant in (None, 1, 2):
        case = scenario if variant is None else nudged(scenario, np.random.default_rng(variant))
        plan = plan_run(
            method,
            file_method=case.solver.method,
            file_options=case.solver.options,
            seed=case.seed,
        )
        result = resolve(build_problem(case), plan=plan)
        assert result.success, result.message
        totals.append(result.total_displacement_l1)
    assert totals[1] == pytest.approx(totals[0], rel=RELATIVE, abs=0.0)
    assert totals[2] == pytest.approx(totals[0], rel=RELATIVE, abs=0.0)
