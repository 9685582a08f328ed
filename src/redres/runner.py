"""Running a scenario end to end: problem, method, independent verification, output files.

This is what the CLI calls. The verdict it reports is the verifier's: a method whose result
the verification rejects is reported with status ``rejected``, never as a success.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from redres.io.atomic import write_text_atomic
from redres.io.summary import summary_dict, summary_json
from redres.io.trajectory import steps_csv, write_trajectory
from redres.kernel_load import load_kernels, with_timings
from redres.kinds import kind_of
from redres.methods import check_method_kind, plan_run, resolve
from redres.plan import RunPlan
from redres.result import Result, Status
from redres.scenario import Scenario
from redres.verify import Verification, verify_result

CHECKPOINT_INTERVAL_S = 1.0


@dataclass(frozen=True)
class Run:
    """A finished (or stopped) run: the result, its verification and its summary."""

    scenario: Scenario
    result: Result
    verification: Verification
    summary: dict[str, Any]


def options_as_dict(options: Any) -> dict[str, Any]:
    """An options dataclass as a plain dict (for ``summary.json``)."""
    if dataclasses.is_dataclass(options) and not isinstance(options, type):
        return dataclasses.asdict(options)
    return {}


def checked(scenario: Scenario, result: Result, plan: RunPlan) -> tuple[Result, Verification]:
    """The result with its status downgraded to ``rejected`` if the verification fails.

    The step box is checked exactly when ``plan`` says the method imposed it.
    """
    verification = verify_result(scenario, result, check_box=plan.imposes_step_box)
    if result.success and not verification.ok:
        result = dataclasses.replace(
            result,
            status=Status.REJECTED,
            message=f"verification rejected the trajectory: {verification.failures[0]}",
        )
    return result, verification


def settings_header(scenario: Scenario, plan: RunPlan) -> str:
    """The comment heading ``scenario.toml`` when the run did not use the file's ``[solver]``.

    That is when the plan's method is not the file's own, or the run was given other options
    (as in a sweep or with ``--set``); ``summary.json`` holds the options used.
    """
    if plan.runs_file_settings(scenario.solver.method):
        return ""
    return (
        f"# redres ran this scenario with method {plan.method} and the options in "
        f"summary.json;\n# the [solver] table below is the file's own (method "
        f"{scenario.solver.method!r}).\n\n"
    )


def write_scenario_copy(out_dir: Path, scenario: Scenario, plan: RunPlan) -> None:
    """Write the scenario's TOML (and the files it names) into the result folder as
    ``scenario.toml``, through the scenario's kind.

    With it a result folder is self-contained: ``redres plot`` and ``redres report`` rebuild
    the scenario from the folder alone. When the run did not use the file's ``[solver]``, a
    comment at the top says which method ran.
    """
    kind_of(scenario).copy_files(out_dir, scenario, settings_header(scenario, plan))


def write_outputs(out_dir: Path, run: Run) -> None:
    """Write ``trajectory.csv``, ``steps.csv`` and ``summary.json`` atomically."""
    write_trajectory(out_dir / "trajectory.csv", run.result.trajectory)
    write_text_atomic(out_dir / "steps.csv", steps_csv(run.result.steps))
    write_text_atomic(out_dir / "summary.json", summary_json(run.summary))


def plan_scenario_run(
    scenario: Scenario,
    method: str | None = None,
    options: Mapping[str, Any] | None = None,
    *,
    keep_going: bool = False,
) -> RunPlan:
    """The settings of a run of ``scenario``: ``method`` (default: the file's) with
    ``options`` (default: the file's for its own method, else the method's defaults), the
    file's seed, and whether the step box is imposed."""
    return plan_run(
        method or scenario.solver.method,
        options,
        file_method=scenario.solver.method,
        file_options=scenario.solver.options,
        seed=scenario.seed,
        keep_going=keep_going,
    )


def run_scenario(
    scenario: Scenario,
    method: str | None = None,
    options: Mapping[str, Any] | None = None,
    *,
    out_dir: str | os.PathLike[str] | None = None,
    keep_going: bool = False,
    on_progress: Callable[[Result], None] | None = None,
    plan: RunPlan | None = None,
) -> Run:
    """Solve ``scenario`` with ``method`` (default: the scenario's), verify, and write files.

    The run's settings are decided once (:func:`plan_scenario_run`, or ``plan`` when the
    caller decided them) and travel on the result (``run.result.plan``).

    With ``out_dir``, partial outputs are written at most every ``CHECKPOINT_INTERVAL_S`` while
    the method runs, so an interrupted run leaves its last complete state on disk.
    """
    if plan is None:
        plan = plan_scenario_run(scenario, method, options, keep_going=keep_going)
    check_method_kind(plan.method, scenario.kind)  # refuse before any work
    if scenario.timing is not None:  # a missing extra fails before the solve, not after it
        from redres.timing import import_toppra

        import_toppra()
    problem = kind_of(scenario).build_problem(scenario)
    options_dict = plan.options_dict
    last_write = [time.monotonic()]
    folder = None if out_dir is None else Path(out_dir)
    copied = [False]

    def write(run: Run) -> None:
        if folder is None:
            return
        # scenario.toml goes with the first outputs, not before the solve: a run that fails
        # before its first pose (a missing extra, a refused arm) leaves the folder as it was.
        if not copied[0]:
            write_scenario_copy(folder, scenario, plan)
            copied[0] = True
        write_outputs(folder, run)

    # Compiled kernels are loaded before the solve and timed apart (summary: load_time_s).
    load_time_s = load_kernels(problem, plan.method, plan.options, plan.seed)

    def make_run(result: Result) -> Run:
        if result.plan is None:  # a checkpoint's partial result: the run's plan all the same
            result = dataclasses.replace(result, plan=plan)
        result, verification = checked(scenario, result, plan)
        summary = summary_dict(scenario, result, verification, options_dict)
        return Run(scenario, result, verification, with_timings(summary, load_time_s))

    def on_step(partial: Result) -> None:
        if on_progress is not None:
            on_progress(partial)
        if folder is not None and time.monotonic() - last_write[0] >= CHECKPOINT_INTERVAL_S:
            stopped = dataclasses.replace(
                partial,
                status=Status.INTERRUPTED,
                message=f"in progress: {len(partial.steps)} of {partial.n_poses} poses",
            )
            write(make_run(stopped))
            last_write[0] = time.monotonic()

    result = resolve(problem, plan=plan, on_step=on_step)
    from redres.timed_run import finish_timing  # [timing]: the timed files, in one hook

    run = finish_timing(make_run(result), folder)
    write(run)
    return run


def load_result_dir(folder: str | os.PathLike[str]) -> tuple[Scenario, Any, dict[str, Any]]:
    """Read back a result folder: its scenario, trajectory ``(k + 1, n)`` and summary."""
    import json

    from redres.io.trajectory import read_trajectory
    from redres.scenario_file import load_scenario

    path = Path(folder)
    scenario = load_scenario(path / "scenario.toml")
    trajectory = read_trajectory(path / "trajectory.csv")
    summary = json.loads((path / "summary.json").read_text(encoding="utf-8"))
    return scenario, trajectory, summary
