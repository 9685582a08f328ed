"""Pieces every subcommand shares: exit codes, the parser class, scenario loading."""

from __future__ import annotations

import argparse
import errno
import os
import shutil
import sys
import textwrap
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from redres.cli.progress import _isatty
from redres.cli.signals import EXIT_INTERRUPTED as EXIT_INTERRUPTED  # 130, as shells report SIGINT
from redres.core.plan import RunPlan
from redres.errors import OutputError, OutputWriteError, ScenarioError, UnknownNameError
from redres.methods.registry import METHODS, method_names
from redres.results.folder import check_folder_name
from redres.scenario.file import load_scenario
from redres.scenario.model import Scenario

EXIT_OK, EXIT_UNMET, EXIT_INPUT, EXIT_WRITE = 0, 1, 2, 3


TABLE_WIDTH = 100
"""Characters a compare/sweep table fits by default when stdout is not a terminal."""


class HelpFormatter(argparse.HelpFormatter):
    """argparse's help, wrapped between words only: ``dynamic_programming`` and ``built-in``
    stay whole (argparse's default breaks long words and hyphens)."""

    def _split_lines(self, text: str, width: int) -> list[str]:
        text = " ".join(text.split())
        return textwrap.wrap(text, width, break_long_words=False, break_on_hyphens=False)


class Parser(argparse.ArgumentParser):
    """argparse with exit code 2 and a one-line message for usage errors."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_INPUT, f"error: {message} (see '{self.prog} --help')\n")


def add_scenario_argument(parser: argparse.ArgumentParser) -> None:
    """The optional positional ``scenario``: a TOML file or a built-in name."""
    parser.add_argument(
        "scenario",
        nargs="?",
        default="paper-circle",
        help="a TOML file or a built-in name (default: paper-circle)",
    )


def add_wide_flag(parser: argparse.ArgumentParser) -> None:
    """``--wide``: every column of the table, whatever the terminal's width."""
    parser.add_argument(
        "--wide",
        action="store_true",
        help=f"print every column of the table (default: fit the terminal, {TABLE_WIDTH} "
        "columns when not a terminal)",
    )


def table_width(args: argparse.Namespace) -> int | None:
    """The width the printed table must fit: ``None`` with ``--wide``, else the terminal's
    (``TABLE_WIDTH`` when stdout is not a terminal: a log keeps the compact table)."""
    if getattr(args, "wide", False):
        return None
    if not _isatty(sys.stdout):
        return TABLE_WIDTH
    return shutil.get_terminal_size((TABLE_WIDTH, 24)).columns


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


def uses_numba(method: str) -> bool:
    """Whether ``method`` runs numba kernels (that may compile on a first run)."""
    from redres.methods.registry import method_extras

    return "numba" in sys.modules or any(e.package == "numba" for e in method_extras(method))


def note_unchecked_obstacles(scenario: Scenario) -> None:
    """Say on stderr which of the file's obstacles are checked against nothing on the arm.

    Control points, link capsules and explicit capsules are checked against every obstacle;
    the collision geometry (``geometry = "collision"``) against the obstacles of its pairs
    (all but those ``ignore_pairs`` leaves out of every pair).
    """
    clearance = scenario.clearance
    parts = ("control_points", "links", "link_radii", "capsules")
    if not scenario.obstacles or any(getattr(clearance, part, ()) for part in parts):
        return
    collision = getattr(clearance, "collision", None)
    checked = {p.second for p in collision.pairs if p.with_obstacle} if collision else set()
    unchecked = [k for k in range(len(scenario.obstacles)) if k not in checked]
    if not unchecked:
        return
    if collision is None:
        print(
            f"note: {scenario.source}: {len(scenario.obstacles)} obstacle(s) but no "
            "clearance.control_points (or links): nothing on the arm is checked against them",
            file=sys.stderr,
        )
        return
    names = ", ".join(
        getattr(scenario.obstacles[k], "name", "") or f"obstacles[{k}]" for k in unchecked
    )
    print(
        f"note: {scenario.source}: obstacle(s) {names} are in no collision pair (ignore_pairs): "
        "nothing on the arm is checked against them",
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


def note_dropped_options(scenario: Scenario, plan: RunPlan) -> None:
    """Say on stderr that the file's solver options do not reach another method."""
    if plan.method != scenario.solver.method and scenario.solver.options:
        print(
            f"note: {scenario.source}: solver.options are for {scenario.solver.method}; "
            f"{plan.method} runs with "
            + ("its default options" if plan.options_source == "defaults" else "--set's options"),
            file=sys.stderr,
        )


def note_no_step_box(scenario: Scenario, plan: RunPlan) -> None:
    """Say on stderr that a box method runs without a per-step box (no ``step_bounds_deg``)."""
    if scenario.solver.step_bounds is None and plan.imposes_step_box:
        print(
            f"note: {scenario.source}: no solver.step_bounds_deg: {plan.method} searches each "
            "pose without a per-step box, so one step may turn joints by whole turns",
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
        kind = OutputWriteError if error.errno in WRITE_ERRNOS else OutputError
        raise kind(f"--out {path}: cannot create the folder ({error.strerror})") from None
    if not os.access(path, os.W_OK):
        if read_only_file_system(path):  # the README's exit 3, as a full disk
            raise OutputWriteError(f"--out {path}: cannot write there (Read-only file system)")
        raise OutputError(f"--out {path}: the folder is not writable")
    return path


WRITE_ERRNOS = frozenset({errno.EROFS, errno.ENOSPC, errno.EDQUOT, errno.EIO})
"""Errors of the file system rather than of the path given: exit 3, not 2."""


def read_only_file_system(path: Path) -> bool:
    """Whether ``path`` (an existing folder) is on a file system mounted read-only."""
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except OSError:
        return False
