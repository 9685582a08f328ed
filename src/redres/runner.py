"""Running a scenario end to end: problem, method, independent verification, output files.

This is what the CLI calls. The verdict it reports is the verifier's: a method whose result
the verification rejects is reported with status ``rejected``, never as a success.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Mapping
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from redres.io.atomic import write_bytes_atomic
from redres.io.summary import summary_dict, summary_json
from redres.io.trajectory import steps_csv, trajectory_csv
from redres.methods import get_method, make_options, resolve
from redres.problem import build_problem
from redres.result import Result, Status
from redres.result_folder import OWNED, STEPS, SUMMARY, TRAJECTORY, ResultFolder
from redres.scenario import Scenario
from redres.scenario_copy import scenario_copy
from redres.spatial.scenario import SpatialScenario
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


def checked(
    scenario: Scenario, result: Result, check_box: bool = True
) -> tuple[Result, Verification]:
    """The result with its status downgraded to ``rejected`` if the verification fails."""
    verification = verify_result(scenario, result, check_box=check_box)
    if result.success and not verification.ok:
        result = dataclasses.replace(
            result,
            status=Status.REJECTED,
            message=f"verification rejected the trajectory: {verification.failures[0]}",
        )
    return result, verification


def settings_header(scenario: Scenario, method: str, own_options: bool) -> str:
    """The comment heading ``scenario.toml`` when the run did not use the file's ``[solver]``.

    That is when ``method`` is not the file's own, or the run was given other options
    (``own_options`` false, as in a sweep); ``summary.json`` holds the options used.
    """
    if method == scenario.solver.method and own_options:
        return ""
    return (
        f"# redres ran this scenario with method {method} and the options in summary.json;\n"
        f"# the [solver] table below is the file's own (method {scenario.solver.method!r}).\n\n"
    )


def write_scenario_copy(
    out_dir: Path, scenario: Scenario, method: str, own_options: bool = True
) -> None:
    """Write the scenario copy (``scenario.toml`` and its ``inputs/``) into ``out_dir`` alone.

    :func:`run_scenario` writes the copy together with the run's files, as one set; this is
    for a folder that only needs the scenario (see :mod:`redres.scenario_copy`).
    """
    header = settings_header(scenario, method, own_options)
    for name, data in scenario_copy(scenario, header, OWNED).items():
        write_bytes_atomic(Path(out_dir) / name, data)


def run_files(run: Run) -> dict[str, bytes]:
    """``trajectory.csv``, ``steps.csv`` and ``summary.json`` of ``run``, as bytes."""
    return {
        TRAJECTORY: trajectory_csv(np.asarray(run.result.trajectory, dtype=float)).encode(),
        STEPS: steps_csv(run.result.steps).encode("utf-8"),
        SUMMARY: summary_json(run.summary).encode("utf-8"),
    }


def write_outputs(out_dir: Path, run: Run) -> None:
    """Write ``trajectory.csv``, ``steps.csv`` and ``summary.json``, each atomically."""
    for name, data in run_files(run).items():
        write_bytes_atomic(Path(out_dir) / name, data)


def run_scenario(
    scenario: Scenario,
    method: str | None = None,
    options: Mapping[str, Any] | None = None,
    *,
    out_dir: str | os.PathLike[str] | None = None,
    keep_going: bool = False,
    on_progress: Callable[[Result], None] | None = None,
) -> Run:
    """Solve ``scenario`` with ``method`` (default: the scenario's), verify, and write files.

    With ``out_dir``, partial outputs are written at most every ``CHECKPOINT_INTERVAL_S`` while
    the method runs, so an interrupted run leaves its last complete state on disk. The folder
    is locked for the run (a second run on it raises :class:`~redres.errors.FolderBusyError`)
    and each write replaces its whole set of files at once (:class:`ResultFolder`), so the
    scenario copy, trajectory, records and summary always belong to the same run.
    """
    method = scenario.solver.method if method is None else method
    get_method(method)  # an unknown name fails before any work
    problem = None
    if isinstance(scenario, SpatialScenario):  # refuse unsupported methods before any work
        from redres.spatial.running import spatial_problem

        problem = spatial_problem(scenario, method)
    opts_source = (
        options
        if options is not None
        else (scenario.solver.options if method == scenario.solver.method else {})
    )
    opts = make_options(method, opts_source)
    folder = None if out_dir is None else ResultFolder(out_dir)
    with nullcontext() if folder is None else folder.locked():
        if folder is not None:
            urdf = getattr(scenario.robot, "urdf_path", None)
            folder.check_inputs((scenario.source, scenario.poses_file, urdf))
        return _solve_and_write(
            scenario, method, opts, options is None, problem, folder, keep_going, on_progress
        )


def _solve_and_write(
    scenario: Scenario,
    method: str,
    opts: Any,
    own_options: bool,
    problem: Any,
    folder: ResultFolder | None,
    keep_going: bool,
    on_progress: Callable[[Result], None] | None,
) -> Run:
    """The solve of :func:`run_scenario`, with checkpoints into ``folder`` (locked)."""
    spec = get_method(method)
    options_dict = options_as_dict(opts)
    # A method that can impose the box on request (use_step_box) is checked against it then.
    check_box = bool(getattr(opts, "use_step_box", spec.uses_step_box))
    # scenario.toml goes with the first outputs, not before the solve: a run that fails
    # before its first pose (a missing extra, a refused arm) leaves the folder as it was.
    copy: dict[str, bytes] = {}
    # A checkpoint verifies the whole partial trajectory, so its cost grows with the poses
    # solved; spacing checkpoints by four times their cost keeps them under a fifth of the run.
    next_write, interval = [time.monotonic() + CHECKPOINT_INTERVAL_S], [CHECKPOINT_INTERVAL_S]

    def write(run: Run) -> None:
        if folder is None:
            return
        if not copy:
            header = settings_header(scenario, method, own_options)
            copy.update(scenario_copy(scenario, header, OWNED))
        folder.replace({**copy, **run_files(run)})

    def make_run(result: Result) -> Run:
        result, verification = checked(scenario, result, check_box)
        return Run(
            scenario,
            result,
            verification,
            summary_dict(scenario, result, verification, options_dict),
        )

    def on_step(partial: Result) -> None:
        if on_progress is not None:
            on_progress(partial)
        if folder is not None and time.monotonic() >= next_write[0]:
            started = time.monotonic()
            stopped = dataclasses.replace(
                partial,
                status=Status.INTERRUPTED,
                message=f"in progress: {len(partial.steps)} of {partial.n_poses} poses",
            )
            write(make_run(stopped))
            interval[0] = max(CHECKPOINT_INTERVAL_S, 4.0 * (time.monotonic() - started))
            next_write[0] = time.monotonic() + interval[0]

    result = resolve(
        build_problem(scenario) if problem is None else problem,
        method,
        opts,
        seed=scenario.seed,
        keep_going=keep_going,
        on_step=on_step,
    )
    run = make_run(result)
    write(run)
    return run


def load_result_dir(folder: str | os.PathLike[str]) -> tuple[Scenario, Any, dict[str, Any]]:
    """Read back a result folder: its scenario, trajectory ``(k + 1, n)`` and summary."""
    scenario, trajectory, summary = ResultFolder(folder).read(need_summary=True)
    return scenario, trajectory, summary
