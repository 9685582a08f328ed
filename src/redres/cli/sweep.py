"""``redres sweep``: one method over a grid of option values; a table, sweep.csv, sweep.json.

Exit codes as ``redres compare``: 0 when the sweep ran and its files were written, even if some
points failed (their rows say why); 2 for invalid input (a bad scenario, method, option name or
value, ``--workers``), before anything runs; 130 when interrupted (the finished points are
written).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from redres.cli.common import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    add_scenario_argument,
    add_wide_flag,
    default_out_dir,
    load_with_method,
    note_dropped_options,
    note_no_step_box,
    output_folder,
    table_width,
    uses_numba,
)
from redres.cli.progress import progress_bar
from redres.cli.signals import stop_on_signals
from redres.compare import CompareRow
from redres.errors import RedresError
from redres.methods.registry import require_extras
from redres.runner import plan_scenario_run, reachable_or_stop
from redres.sweep import (
    SweepInterrupted,
    SweepPoint,
    format_sweep,
    run_sweep,
    scenario_options,
    sweep_grid,
    write_sweep,
)


def register(sub: Any) -> None:
    sweep = sub.add_parser(
        "sweep",
        help="run one method over a grid of option values and tabulate the results",
        description=(
            "Run METHOD on SCENARIO at every combination of the --set values; each run is "
            "re-verified from its trajectory.csv. Example: redres sweep paper-circle "
            "--method gradient_projection --set gain=0.01,0.02,0.05"
        ),
    )
    add_scenario_argument(sweep)
    sweep.add_argument("--method", help="the method to sweep (default: the scenario's)")
    sweep.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        metavar="NAME=V1,V2,...",
        help="an option and the values to try (TOML scalars); repeat for a grid",
    )
    sweep.add_argument(
        "--out",
        type=Path,
        help="sweep folder (default results/<scenario>-sweep-<method>; <scenario>: the file's "
        "stem or the built-in's name)",
    )
    sweep.add_argument(
        "--workers",
        type=int,
        default=1,
        help="run the points on this many local processes (no extra needed; at most one per "
        "point; default 1)",
    )
    sweep.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the points on a running dask cluster (tcp://host:8786; needs redres[dist])",
    )
    sweep.add_argument(
        "--dask-logs",
        action="store_true",
        help="with --scheduler: show dask's own log lines (heartbeats, reconnections) on stderr",
    )
    sweep.add_argument(
        "--keep-going", action="store_true", help="carry every run past poses it cannot meet"
    )
    sweep.add_argument(
        "--plot",
        action="store_true",
        help="also write sweep.png (results against the last --set option; extra 'plots')",
    )
    add_wide_flag(sweep)
    sweep.set_defaults(handler=cmd_sweep)


def bounded_workers(workers: int, points: int) -> int:
    """``--workers`` capped at the number of points and at the CPUs this process may use
    (more processes than CPUs only share them: the sweep takes longer, and each holds its
    own memory), with a one-line note on stderr when capped."""
    from redres.core.process_pool import usable_cpus

    if workers < 1:
        raise RedresError(f"--workers {workers}: must be >= 1")
    cpus = usable_cpus()
    capped = min(workers, points, cpus)
    if capped < workers:
        why = (
            f"{points} point{'s' if points != 1 else ''} to run"
            if capped == points
            else f"{cpus} CPU{'s' if cpus != 1 else ''} here"
        )
        print(
            f"note: --workers {workers}: {why}, so {capped} process{'es' if capped != 1 else ''}",
            file=sys.stderr,
        )
    return capped


def cmd_sweep(args: argparse.Namespace) -> int:
    scenario, method = load_with_method(args.scenario, args.method)
    if args.workers > 1 and args.scheduler:
        raise RedresError("--workers and --scheduler: give one (a cluster has its own workers)")
    base = scenario_options(scenario, method)
    try:
        points = sweep_grid(method, args.assignments, base)
    except RedresError as error:
        if args.method is None:  # say which method the options were checked against
            raise RedresError(
                f"{error} (checked against {method}, the scenario's method; another: --method)"
            ) from None
        raise
    if args.scheduler:  # fail before solving on an address or a missing dask
        from redres.core.parallel import check_scheduler_address, require_distributed

        check_scheduler_address(args.scheduler)
        require_distributed()
    workers = args.workers if args.scheduler else bounded_workers(args.workers, len(points))
    require_extras(method)
    if args.plot:  # fail before solving when the picture cannot be drawn
        from redres.plots.backend import require_matplotlib

        require_matplotlib()
    base_plan = plan_scenario_run(scenario, method)
    reachable_or_stop(scenario, args.keep_going)  # once, before any folder: not once a point
    note_dropped_options(scenario, base_plan)
    note_no_step_box(scenario, base_plan)
    out = args.out or default_out_dir(scenario, f"sweep-{method}")
    compiles = workers == 1 and uses_numba(method)  # compiles in this process only
    bar = progress_bar(len(points), "sweep", unit="run", compiles=compiles)
    with output_folder(out) as out_dir, bar:

        def progress(point: SweepPoint, row: CompareRow) -> None:
            bar.describe(point.label)
            bar.update(1)

        try:
            with stop_on_signals():
                rows = run_sweep(
                    scenario,
                    method,
                    points,
                    out_dir,
                    keep_going=args.keep_going,
                    workers=workers,
                    scheduler=args.scheduler,
                    on_done=progress,
                    dask_logs=args.dask_logs,
                )
        except SweepInterrupted as stop:
            names = [name for name, _ in points[0].settings]
            write_sweep(out_dir, scenario, method, stop.points, stop.rows, names)
            print(f"interrupted: {len(stop.rows)} of {len(points)} runs written to {out_dir}")
            print(format_sweep(stop.points, stop.rows, table_width(args)))
            return EXIT_INTERRUPTED
    write_sweep(out_dir, scenario, method, points, rows)
    plural = "" if len(rows) == 1 else "s"
    print(f"scenario {scenario.name}, {method}: {len(rows)} run{plural}, written to {out_dir}")
    print(format_sweep(points, rows, table_width(args)))
    if args.plot:
        from redres.plots import write_sweep_plot

        print(f"pictures         {write_sweep_plot(out_dir)}")
    return EXIT_OK
