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
from redres.methods import get_method, make_options, resolve
from redres.problem import build_problem
from redres.result import Result, Status
from redres.scenario import Scenario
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
    """Write the scenario's TOML (and its poses CSV) into the result folder as ``scenario.toml``.

    With it a result folder is self-contained: ``redres plot`` and ``redres report`` rebuild
    the scenario from the folder alone. When ``method`` is not the file's own, a comment at the
    top says which method ran.
    """
    header = settings_header(scenario, method, own_options)
    if isinstance(scenario, SpatialScenario):
        from redres.spatial.running import write_spatial_scenario_copy

        write_spatial_scenario_copy(out_dir, scenario, header)
        return
    write_text_atomic(out_dir / "scenario.toml", header + scenario.text)
    if scenario.poses_file is not None:
        for line in scenario.text.splitlines():
            key, _, value = line.partition("=")
            if key.strip() == "file":
                relative = value.split("#")[0].strip().strip("\"'")
                if not Path(relative).is_absolute():
                    source = Path(scenario.poses_file).read_text(encoding="utf-8")
                    write_text_atomic(out_dir / relative, source)


def write_outputs(out_dir: Path, run: Run) -> None:
    """Write ``trajectory.csv``, ``steps.csv`` and ``summary.json`` atomically."""
    write_trajectory(out_dir / "trajectory.csv", run.result.trajectory)
    write_text_atomic(out_dir / "steps.csv", steps_csv(run.result.steps))
    write_text_atomic(out_dir / "summary.json", summary_json(run.summary))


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
    the method runs, so an interrupted run leaves its last complete state on disk.
    """
    method = method or scenario.solver.method
    spec = get_method(method)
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
    options_dict = options_as_dict(opts)
    # A method that can impose the box on request (use_step_box) is checked against it then.
    check_box = bool(getattr(opts, "use_step_box", spec.uses_step_box))
    last_write = [time.monotonic()]
    folder = None if out_dir is None else Path(out_dir)
    copied = [False]

    def write(run: Run) -> None:
        if folder is None:
            return
        # scenario.toml goes with the first outputs, not before the solve: a run that fails
        # before its first pose (a missing extra, a refused arm) leaves the folder as it was.
        if not copied[0]:
            write_scenario_copy(folder, scenario, method, own_options=options is None)
            copied[0] = True
        write_outputs(folder, run)

    solved = build_problem(scenario) if problem is None else problem
    # Compiled kernels are loaded before the solve and timed apart (summary: load_time_s).
    load_time_s = load_kernels(solved, method, opts, scenario.seed)

    def make_run(result: Result) -> Run:
        result, verification = checked(scenario, result, check_box)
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

    result = resolve(
        solved,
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
    import json

    from redres.io.trajectory import read_trajectory
    from redres.scenario_file import load_scenario

    path = Path(folder)
    scenario = load_scenario(path / "scenario.toml")
    trajectory = read_trajectory(path / "trajectory.csv")
    summary = json.loads((path / "summary.json").read_text(encoding="utf-8"))
    return scenario, trajectory, summary
