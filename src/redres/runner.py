"""Running a scenario end to end: problem, method, independent verification, output files.

This is what the CLI calls. The verdict it reports is the verifier's: a method whose result
the verification rejects is reported with status ``rejected``, never as a success.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Iterable, Mapping
from contextlib import nullcontext
from dataclasses import dataclass
from typing import Any

import numpy as np

from redres.core.kinds import kind_of
from redres.core.plan import RunPlan
from redres.core.problem import Problem
from redres.core.result import Result, Status
from redres.errors import UnreachablePoseError
from redres.methods.kernel_load import load_kernels, with_timings
from redres.methods.registry import check_method_kind, plan_run, resolve
from redres.results.folder import CORE, OWNED, STEPS, SUMMARY, TIMED, TRAJECTORY, ResultFolder
from redres.results.json_text import json_text
from redres.results.scenario_copy import INPUTS, scenario_copy
from redres.results.summary import summary_dict
from redres.results.trajectory import steps_csv, trajectory_csv
from redres.scenario.model import Scenario
from redres.scenario.reachability import Reachability, reachability
from redres.verify import GrowingCheck, Verification, verify_result

CHECKPOINT_INTERVAL_S = 1.0


@dataclass(frozen=True)
class Run:
    """A finished (or stopped) run: the result, its verification and its summary."""

    scenario: Scenario
    result: Result
    verification: Verification
    summary: dict[str, Any]


def checked(
    scenario: Scenario, result: Result, plan: RunPlan, growing: GrowingCheck | None = None
) -> tuple[Result, Verification]:
    """The result with its status downgraded to ``rejected`` if the verification fails.

    The step box is checked exactly when ``plan`` says the method imposed it. ``growing``
    (a checkpoint's) checks only the poses added since its previous call.
    """
    if growing is None:
        verification = verify_result(scenario, result, check_box=plan.imposes_step_box)
    else:
        verification = growing(
            result.trajectory, check_box=plan.imposes_step_box, expect_complete=result.success
        )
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


def scenario_copy_files(
    scenario: Scenario, plan: RunPlan, users: Iterable[str] = ()
) -> dict[str, bytes]:
    """``scenario.toml`` and the input files it names, as bytes by their name in the result
    folder (:mod:`redres.results.scenario_copy`; the kind says which files it reads,
    :attr:`redres.core.kinds.RobotKind.input_files`).

    With them a result folder is self-contained: ``redres plot`` and ``redres report`` rebuild
    the scenario from the folder alone. When the run did not use the file's ``[solver]``, a
    comment at the top says which method ran. ``users`` are the top-level names the user holds
    in the folder: no copy goes there (the copies' folder is ``inputs-2``, ... when the user
    holds ``inputs``).
    """
    inputs = kind_of(scenario).input_files(scenario)
    taken = set(users)
    folder, counter = INPUTS, 2
    while folder in taken:
        folder, counter = f"{INPUTS}-{counter}", counter + 1
    header = settings_header(scenario, plan)
    return scenario_copy(scenario, header, (*OWNED, *taken), inputs, folder)


def run_files(run: Run) -> dict[str, bytes]:
    """``trajectory.csv``, ``steps.csv`` and ``summary.json`` of ``run``, as bytes."""
    return {
        TRAJECTORY: trajectory_csv(np.asarray(run.result.trajectory, dtype=float)).encode(),
        STEPS: steps_csv(run.result.steps).encode("utf-8"),
        SUMMARY: json_text(run.summary).encode("utf-8"),
    }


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
        scenario.solver.method if method is None else method,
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
    on_stage: Callable[[str], None] | None = None,
    check_reachability: bool | None = None,
) -> Run:
    """Solve ``scenario`` with ``method`` (default: the scenario's), verify, and write files.

    The run's settings are decided once (:func:`plan_scenario_run`, or ``plan`` when the
    caller decided them) and travel on the result (``run.result.plan``).

    With ``out_dir``, partial outputs are written at most every ``CHECKPOINT_INTERVAL_S`` while
    the method runs, so an interrupted run leaves its last complete state on disk. The folder
    is locked for the run (a second run on it raises :class:`~redres.errors.FolderBusyError`)
    and each write replaces its whole set of files at once (:class:`ResultFolder`), so the
    scenario copy, trajectory, records, summary and timed files always belong to the same run.

    ``on_stage`` is told what runs next: ``loading`` (the robot, the kernels), ``solving``,
    ``verifying`` (for a progress log).

    Unless ``check_reachability`` is false (default: the file's ``[solver]
    check_reachability``, true), every pose is first checked to be reachable ignoring
    obstacles (:mod:`redres.scenario.reachability`): an unreachable pose stops the run with
    :class:`~redres.errors.UnreachablePoseError` before anything is written, unless the plan
    keeps going, and then ``summary.json``'s ``reachability`` names the poses.
    """
    stage = on_stage or (lambda text: None)
    stage("loading")
    if plan is None:
        plan = plan_scenario_run(scenario, method, options, keep_going=keep_going)
    check_method_kind(plan.method, scenario.kind)  # refuse before any work
    if scenario.timing is not None:  # a missing extra fails before the solve, not after it
        from redres.timing.parametrize import import_toppra

        import_toppra()
    problem = kind_of(scenario).build_problem(scenario)
    reach = reachable_or_stop(scenario, plan.keep_going, check_reachability, problem)
    folder = None if out_dir is None else ResultFolder(out_dir)
    with nullcontext() if folder is None else folder.locked():
        if folder is not None:
            inputs = kind_of(scenario).input_files(scenario)
            folder.check_inputs((scenario.source, scenario.poses_file, *(f.source for f in inputs)))
            folder.check_writable(CORE + (TIMED if scenario.timing is not None else ()))
        return _solve_and_write(scenario, plan, problem, folder, on_progress, stage, reach)


def reachable_or_stop(
    scenario: Scenario,
    keep_going: bool = False,
    check: bool | None = None,
    problem: Problem | None = None,
) -> Reachability | None:
    """The reachability of ``scenario``'s poses (``None`` when not checked: ``check`` false,
    or ``None`` and the file's ``[solver] check_reachability = false``); ``problem``: the
    scenario's, when the caller has built it.

    Raises:
        UnreachablePoseError: a pose is unreachable and the run does not keep going.
    """
    if not (scenario.solver.check_reachability if check is None else check):
        return None
    reach = reachability(scenario, problem=problem)
    if not reach.ok and not keep_going:
        where = f"{scenario.source}: " if scenario.source else ""
        raise UnreachablePoseError(
            f"{where}{reach.message()} (--keep-going solves the rest)",
            tuple(p.pose for p in reach.refused),
        )
    return reach


def _solve_and_write(
    scenario: Scenario,
    plan: RunPlan,
    problem: Problem,
    folder: ResultFolder | None,
    on_progress: Callable[[Result], None] | None,
    stage: Callable[[str], None],
    reach: Reachability | None = None,
) -> Run:
    """The solve of :func:`run_scenario`, with checkpoints into ``folder`` (locked)."""
    options_dict = plan.options_dict
    # scenario.toml goes with the first outputs, not before the solve: a run that fails
    # before its first pose (a missing extra, a refused arm) leaves the folder as it was.
    copy: dict[str, bytes] = {}
    # A checkpoint verifies the poses solved since the previous one (the final verification
    # checks them all); spacing checkpoints by four times their cost keeps them, the files
    # they write included, under a fifth of the run.
    next_write, interval = [time.monotonic() + CHECKPOINT_INTERVAL_S], [CHECKPOINT_INTERVAL_S]
    growing = GrowingCheck(scenario)
    wrote_complete = [False]

    def write(run: Run, extra: dict[str, bytes] | None = None) -> None:
        if folder is None:
            return
        if not copy:
            copy.update(scenario_copy_files(scenario, plan, folder.entries()[1]))
        folder.replace({**copy, **run_files(run), **(extra or {})})

    # Compiled kernels are loaded before the solve and timed apart (summary: load_time_s).
    load_time_s = load_kernels(problem, plan.method, plan.options, plan.seed)

    def make_run(result: Result, checkpoint: bool = False) -> Run:
        if result.plan is None:  # a checkpoint's partial result: the run's plan all the same
            result = dataclasses.replace(result, plan=plan)
        result, verification = checked(scenario, result, plan, growing if checkpoint else None)
        summary = summary_dict(scenario, result, verification, options_dict)
        if reach is not None:
            summary["reachability"] = reach.as_dict()
        if scenario.start != "given":  # the start was solved at load time: say how
            summary["start"] = scenario.start
        return Run(scenario, result, verification, with_timings(summary, load_time_s))

    def on_step(partial: Result) -> None:
        if on_progress is not None:
            on_progress(partial)
        # A global method's seed that has met every pose is written at once, interval or not:
        # what follows (the graph search, the refinement, the bound) calls back no more.
        complete = len(partial.steps) == partial.n_poses and not wrote_complete[0]
        if folder is not None and (complete or time.monotonic() >= next_write[0]):
            wrote_complete[0] = wrote_complete[0] or complete
            started = time.monotonic()
            stopped = dataclasses.replace(
                partial,
                status=Status.INTERRUPTED,
                message=f"in progress: {len(partial.steps)} of {partial.n_poses} poses",
            )
            write(make_run(stopped, checkpoint=True))
            interval[0] = max(CHECKPOINT_INTERVAL_S, 4.0 * (time.monotonic() - started))
            next_write[0] = time.monotonic() + interval[0]

    stage("solving")
    result = resolve(problem, plan=plan, on_step=on_step)
    stage("verifying")
    from redres.timing.run import finish_timing

    run, timed = finish_timing(make_run(result))
    write(run, timed)
    return run


def load_result_dir(folder: str | os.PathLike[str]) -> tuple[Scenario, Any, dict[str, Any]]:
    """Read back a result folder: its scenario, trajectory ``(k + 1, n)`` and summary."""
    return ResultFolder(folder).read(need_summary=True)
