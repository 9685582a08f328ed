"""``redres compare``: several methods on one scenario; a table, ``compare.csv``, ``compare.json``.

Exit codes: 0 when the comparison ran and its files were written, even if some methods
failed (their rows say why: failing rows are results); 2 for invalid input (a bad scenario, an
unknown method name), before anything runs; 130 when interrupted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from redres.cli.catalog import robot_kinds
from redres.cli.common import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    add_scenario_argument,
    add_wide_flag,
    default_out_dir,
    prepare_out_dir,
    table_width,
    uses_numba,
)
from redres.cli.progress import progress_bar
from redres.cli.progress_log import progress_log
from redres.cli.signals import stop_on_signals
from redres.compare import (
    CompareRow,
    ComparisonInterrupted,
    compare_methods,
    format_table,
    write_comparison,
)
from redres.core.kinds import kind_label
from redres.errors import RedresError
from redres.methods.registry import get_method, method_names
from redres.runner import reachable_or_stop
from redres.scenario.file import load_scenario


def register(sub: Any) -> None:
    compare = sub.add_parser(
        "compare", help="run several methods on one scenario and tabulate them side by side"
    )
    add_scenario_argument(compare)
    compare.add_argument(
        "--methods",
        help="comma-separated method names (default: every method that takes the scenario's "
        f"arm, of: {', '.join(method_names())}; the others are skipped with the reason)",
    )
    compare.add_argument(
        "--out",
        type=Path,
        help="comparison folder (default results/<scenario>-compare; <scenario>: the file's stem "
        "or the built-in's name)",
    )
    compare.add_argument(
        "--keep-going",
        action="store_true",
        help="carry every method past poses it cannot meet",
    )
    compare.add_argument(
        "--plot",
        action="store_true",
        help="also write compare.png of the methods that wrote a trajectory (redres plot DIR "
        "draws each method's pictures)",
    )
    add_wide_flag(compare)
    compare.set_defaults(handler=cmd_compare)


def parse_methods(text: str | None) -> list[str] | None:
    """``"a, b,c"`` as ``["a", "b", "c"]``; ``None`` (all methods) when not given."""
    if text is None:
        return None
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise RedresError(f"--methods {text!r}: no method names given")
    return names


def cmd_compare(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.plot:  # fail before solving when the pictures cannot be drawn
        from redres.plots.backend import require_matplotlib

        require_matplotlib()
    asked = parse_methods(args.methods)
    names = asked or method_names()
    for name in names:  # unknown names fail before anything is created
        get_method(name)
    if asked is None:  # by default only the methods that take the arm; a named one keeps its row
        names = skip_refused(names, scenario.kind)
    reachable_or_stop(scenario, args.keep_going)  # once, before any folder: not once a method
    out_dir = prepare_out_dir(args.out or default_out_dir(scenario, "compare"))
    # One step per method, drawn only on a terminal: logs and pipes stay quiet but for a line
    # at each method's start and end and one every 10 s (progress_log).
    compiles = any(uses_numba(name) for name in names)
    log = progress_log(scenario.n_poses, "compare")
    with log, progress_bar(len(names), "compare", unit="method", compiles=compiles) as bar:
        started = 0

        def progress(name: str) -> None:
            nonlocal started
            if started:  # the previous method has finished
                bar.update(1)
            started += 1
            bar.describe(name)
            bar.write(f"compare: [{started}/{len(names)}] {name}: started")
            log.restart(scenario.n_poses, f"compare {scenario.name} {name}")

        def done(row: CompareRow) -> None:
            bar.write(f"compare: [{started}/{len(names)}] {row.method}: {row_outcome(row)}")

        try:
            with stop_on_signals():
                rows = compare_methods(
                    scenario,
                    names,
                    out_dir,
                    keep_going=args.keep_going,
                    on_method=progress,
                    on_row=done,
                    on_progress=log.on_result,
                    on_stage=log.stage,
                )
        except ComparisonInterrupted as stop:
            write_comparison(out_dir, scenario, stop.rows)
            print(f"interrupted: {len(stop.rows)} of {len(names)} methods written to {out_dir}")
            print(format_table(stop.rows, width=table_width(args)))
            return EXIT_INTERRUPTED
        bar.update(1)
    write_comparison(out_dir, scenario, rows)
    plural = "" if len(rows) == 1 else "s"
    print(f"scenario {scenario.name}: {len(rows)} method{plural}, written to {out_dir}")
    print(format_table(rows, width=table_width(args)))
    if args.plot:
        print_compare_plot(out_dir, rows)
    return EXIT_OK


def skip_refused(names: list[str], kind: str) -> list[str]:
    """``names`` without the methods that cannot take a ``kind`` arm, each skipped with a line
    on stderr that says why (they would only refuse the arm)."""
    kept = [name for name in names if get_method(name).takes(kind)]
    for name in names:
        if name not in kept:
            print(
                f"compare: skipped {name}: it cannot handle a {kind_label(kind)} arm "
                f"({robot_kinds(name)})",
                file=sys.stderr,
            )
    if not kept:
        raise RedresError(f"no method handles a {kind_label(kind)} arm")
    return kept


def row_outcome(row: CompareRow) -> str:
    """``success, 120/120 poses, 3.21 s`` or ``infeasible, 44/120 poses, 2.00 s: <reason>``."""
    seconds = "" if row.wall_time_s is None else f", {row.wall_time_s:.2f} s"
    text = f"{row.status}, {row.poses_met}/{row.poses} poses{seconds}"
    return text if row.success else f"{text}: {row.reason}"


def print_compare_plot(out_dir: Path, rows: list[CompareRow]) -> None:
    """Draw ``compare.png`` from the methods that wrote a trajectory and say which are not in
    it, and why (a refused method, a missing extra): the table above still has their rows."""
    from redres.plots import write_compare_plot

    drawn = [row.method for row in rows if (Path(row.out_dir) / "trajectory.csv").is_file()]
    left_out = [row.method for row in rows if row.method not in drawn]
    if drawn:
        print(f"pictures         {write_compare_plot(out_dir, drawn)}")
        from redres.viewer import write_viewer

        print(f"3-D replay       {write_viewer(out_dir)}")
    else:
        print("pictures         none: no method wrote a trajectory")
    if left_out:
        print(f"  not drawn: {', '.join(left_out)} (no trajectory: see failures above)")
