"""Pieces every subcommand shares: exit codes, the parser class, scenario loading."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from redres.cli.signals import stop_on_signals
from redres.errors import OutputError, ScenarioError, UnknownNameError
from redres.methods import METHODS, method_names
from redres.result_folder import check_folder_name
from redres.scenario import Scenario
from redres.scenario_file import load_scenario

EXIT_OK, EXIT_UNMET, EXIT_INPUT, EXIT_WRITE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class Parser(argparse.ArgumentParser):
    """argparse with exit code 2 and a one-line message for usage errors."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_INPUT, f"error: {message} (see '{self.prog} --help')\n")


def load_with_method(name: str, method: str | None) -> tuple[Scenario, str]:
    """Load a scenario and pick the method (``--method`` or the scenario's), checking both."""
    scenario = load_scenario(name)
    note_unchecked_obstacles(scenario)
    chosen = scenario.solver.method if method is None else method  # --method "" is no name
    if chosen not in METHODS:
        if method is None:
            raise ScenarioError(
                scenario.source,
                "solver.method",
                f"unknown method (valid: {', '.join(method_names())})",
                chosen,
            )
        raise UnknownNameError("method", chosen, METHODS)
    return scenario, chosen


def note_unchecked_obstacles(scenario: Scenario) -> None:
    """Say on stderr that the file's obstacles are checked against nothing on the arm."""
    clearance = scenario.clearance
    parts = ("control_points", "links", "link_radii", "capsules")
    if scenario.obstacles and not any(getattr(clearance, part, ()) for part in parts):
        print(
            f"note: {scenario.source}: {len(scenario.obstacles)} obstacle(s) but no "
            "clearance.control_points (or links): nothing on the arm is checked against them",
            file=sys.stderr,
        )


def default_out_dir(scenario: Scenario, suffix: str) -> Path:
    """``results/<label>-<suffix>``: the label is the file's stem for a scenario file.

    A built-in is labelled by its name. A file is labelled by its own name, not by its
    ``name`` key: ``redres show paper-circle > my.toml`` copies ``name = "paper-circle"``, and
    running the edited copy must not land in (and overwrite) the built-in's folder.
    """
    from_file = not scenario.source.startswith("<")  # "<builtin NAME>", "<string>"
    label = Path(scenario.source).stem if from_file else scenario.name
    return Path("results") / f"{label}-{suffix}"


def note_dropped_options(scenario: Scenario, method: str) -> None:
    """Say on stderr that the file's solver options do not reach another method."""
    if method != scenario.solver.method and scenario.solver.options:
        print(
            f"note: {scenario.source}: solver.options are for {scenario.solver.method}; "
            f"{method} runs with its default options",
            file=sys.stderr,
        )


def note_no_step_box(scenario: Scenario, method: str) -> None:
    """Say on stderr that a box method runs without a per-step box (no ``step_bounds_deg``)."""
    from redres.methods import get_method

    if scenario.solver.step_bounds is None and get_method(method).uses_step_box:
        print(
            f"note: {scenario.source}: no solver.step_bounds_deg: {method} searches each pose "
            "without a per-step box, so one step may turn joints by whole turns",
            file=sys.stderr,
        )


@contextmanager
def output_folder(path: Path) -> Iterator[Path]:
    """:func:`prepare_out_dir`, and the folders this command created (the folder and any new
    parents) removed again if an error left them empty: bad input leaves nothing behind."""
    check_folder_name(path)
    created = [folder for folder in (path, *path.parents) if not folder.exists()]
    prepare_out_dir(path)
    try:
        yield path
    except BaseException:
        for folder in created:  # deepest first
            if folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()
        raise


def prepare_out_dir(path: Path) -> Path:
    """Create the result folder before any solving, or fail with a one-line error."""
    if path.exists() and not path.is_dir():
        raise OutputError(f"--out {path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"--out {path}: cannot create the folder ({error.strerror})") from None
    if not os.access(path, os.W_OK):
        raise OutputError(f"--out {path}: the folder is not writable")
    return path


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM (and SIGINT) stop a run like Ctrl-C does, within a second (:mod:`.signals`)."""
    with stop_on_signals():
        yield
