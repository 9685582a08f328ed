"""The per-pose methods' one runner: the step box, the seed and keep-going come from the run's
settings (the run plan), not from each method."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import redres
from redres.core.problem import StepProblem
from redres.methods import METHODS, Method, RunSettings, plan_run, sequential_method, when_asked
from redres.methods.sequential import StepOutcome


class _Recorder:
    """Stays at the previous configuration and keeps each step problem."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.draw = float(rng.random())
        self.steps: list[StepProblem] = []

    def solve_step(self, step: StepProblem) -> StepOutcome:
        self.steps.append(step)
        return StepOutcome(np.asarray(step.q_prev, dtype=float), 1, 1)


def _runner() -> tuple[Any, list[_Recorder]]:
    made: list[_Recorder] = []

    def make(problem: Any, options: Any, rng: np.random.Generator) -> _Recorder:
        made.append(_Recorder(rng))
        return made[-1]

    return sequential_method("recorder", make), made


@pytest.mark.parametrize("use_box", [True, False])
def test_the_step_box_is_the_settings(paper_problem: redres.Problem, use_box: bool) -> None:
    run, made = _runner()
    result = run(paper_problem, None, RunSettings(seed=3, keep_going=True, use_box=use_box))
    assert result.method == "recorder"
    steps = made[0].steps
    assert len(steps) == paper_problem.n_poses  # keep-going: every pose, though none is met
    box = paper_problem.step_box(True)
    assert box is not None
    width = steps[0].upper - steps[0].q_prev
    assert np.all(width <= box + 1e-12) == use_box


def test_the_seed_is_the_settings(paper_problem: redres.Problem) -> None:
    run, made = _runner()
    for seed in (5, 5, 6):
        run(paper_problem, None, RunSettings(seed=seed))
    assert made[0].draw == made[1].draw != made[2].draw
    assert made[0].draw == float(np.random.default_rng(5).random())


@pytest.mark.parametrize(
    ("name", "options", "expected"),
    [
        ("pattern_search", None, True),
        ("gradient_projection", None, False),
        ("reduced_pattern_search", None, False),
        ("reduced_pattern_search", {"use_step_box": True}, True),
    ],
)
def test_the_plan_decides_the_box_by_the_method_rule(
    name: str, options: dict[str, Any] | None, expected: bool
) -> None:
    plan = plan_run(name, options)
    assert plan.imposes_step_box == METHODS[name].imposes_step_box(plan.options) == expected


@pytest.mark.parametrize("use_step_box", [True, False])
def test_resolve_hands_the_plan_box_to_the_runner(
    paper_problem: redres.Problem, monkeypatch: pytest.MonkeyPatch, use_step_box: bool
) -> None:
    from redres.solvers.pattern_search.reduced import ReducedPatternSearchOptions

    run, made = _runner()
    method = Method("recorder", ReducedPatternSearchOptions, run, "test", step_box=when_asked)
    monkeypatch.setitem(METHODS, "recorder", method)
    result = redres.resolve(
        paper_problem, "recorder", {"use_step_box": use_step_box}, keep_going=True
    )
    assert result.plan is not None and result.plan.imposes_step_box == use_step_box
    box = paper_problem.step_box(True)
    assert box is not None
    width = made[0].steps[0].upper - made[0].steps[0].q_prev
    assert np.all(width <= box + 1e-12) == use_step_box
