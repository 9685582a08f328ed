"""``redres run``: solve one scenario with one method and write the result folder."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from redres.cli.common import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_UNMET,
    add_scenario_argument,
    default_out_dir,
    load_with_method,
    note_dropped_options,
    note_no_step_box,
    output_folder,
    uses_numba,
)
from redres.cli.progress import progress_bar
from redres.cli.progress_log import progress_log
from redres.cli.signals import stop_on_signals
from redres.core.result import Result, Status
from redres.errors import RedresError
from redres.methods.registry import check_method_kind, method_names, require_extras
from redres.runner import Run, plan_scenario_run, run_scenario
from redres.scenario.model import Scenario


def register(sub: Any) -> None:
    run = sub.add_parser("run", help="solve a scenario; write trajectory.csv and summary.json")
    add_scenario_argument(run)
    run.add_argument("--method", help=f"one of: {', '.join(method_names())}")
    run.add_argument(
        "--out",
        type=Path,
        help="result folder (default results/<scenario>-<method>; <scenario>: the file's stem or "
        "the built-in's name)",
    )
    run.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a method option over the file's (a TOML scalar); repeat for more; "
        "'redres methods NAME' lists them",
    )
    run.add_argument(
        "--keep-going",
        action="store_true",
        help="carry on past poses that cannot be met, marking them in the outputs (also past "
        "poses the reachability check finds unreachable: summary.json names them)",
    )
    run.add_argument(
        "--no-check-reachability",
        dest="check_reachability",
        action="store_false",
        default=None,
        help="skip the check, before the solve, that every pose is reachable ignoring "
        "obstacles (the file's [solver] check_reachability, default true)",
    )
    run.add_argument(
        "--plot",
        action="store_true",
        help="also draw arm.png, joints.png, clearance.png and motion.gif (extra 'plots')",
    )
    run.add_argument(
        "--no-gif",
        action="store_true",
        help="with --plot: skip motion.gif (most of --plot's time)",
    )
    run.set_defaults(handler=cmd_run)


def print_run(run: Run, out_dir: Path) -> None:
    """The short summary printed after a run."""
    s = run.summary
    verdict = "yes" if s["verified"] else "NO: " + "; ".join(s["verification_failures"][:3])
    met = sum(record.met for record in run.result.steps)
    if not run.result.success and s["verified"]:
        verdict += f", for the {len(run.result.trajectory) - 1} poses in trajectory.csv"
    met_line = f"{met} / {s['poses']}"
    if met != s["solved_poses"]:
        met_line += f" ({s['solved_poses']} in a row from pose 1)"
    lines = [
        f"scenario {s['scenario']}, method {s['method']}: {s['status']} - {s['message']}",
        f"  poses met        {met_line}",
        f"  joint motion     sum|dq| = {s['total_displacement_l1']:.4f} rad, "
        f"sum||dq|| = {s['total_displacement_l2']:.4f} rad",
        bound_line(s),
        f"  max pose error   {s['max_position_error_m'] * 1e3:.4f} mm, "
        f"{s['max_orientation_error_deg']:.4f} deg",
        *clearance_lines(s),
        f"  evaluations      {s['function_evaluations']}   wall time {s['wall_time_s']:.2f} s"
        f" (load {s.get('load_time_s', 0.0):.2f} s, solve {s.get('solve_time_s', 0.0):.3f} s)",
        *reachability_lines(s),
        "  verified         " + verdict,
        f"  written to       {out_dir}",
    ]
    if "max_travel_angle_deg" in s:  # a welder's angles: the verifier's largest ones
        twist = s.get("max_twist_angle_deg")
        lines.insert(
            5,
            f"  torch angles     travel {s['max_travel_angle_deg']:.4f} deg, work "
            f"{s['max_work_angle_deg']:.4f} deg"
            + ("" if twist is None else f", twist {twist:.4f} deg"),
        )
    if "duration_s" in s:  # a [timing] table: the timed trajectory, or why there is none
        timed = s["duration_s"]
        lines.insert(
            -1,
            "  timed            "
            + (
                f"{timed:.4f} s (trajectory_timed.csv, trajectory.json)"
                if timed is not None
                else s["timing"]["error"]
            ),
        )
    print("\n".join(lines))


def reachability_lines(s: dict[str, Any]) -> list[str]:
    """The poses the check before the solve found unreachable (none: no line)."""
    block = s.get("reachability") or {}
    poses = block.get("unreachable_poses") or []
    if not poses:
        return []
    shown = ", ".join(str(p) for p in poses[:10]) + (", ..." if len(poses) > 10 else "")
    return [
        f"  unreachable      {len(poses)} pose{'' if len(poses) == 1 else 's'} ignoring "
        f"obstacles ({shown}); first " + block["unreachable"][0]["message"]
    ]


def bound_line(s: dict[str, Any]) -> str:
    """The proven bound of the least Σ|Δq| and the gap to it, or why there is none."""
    bound, gap = s.get("lower_bound_l1"), s.get("gap")
    block = s.get("lower_bound") or {}
    if bound is None or gap is None:
        return f"  lower bound      none: {block.get('reason', 'not computed')}"
    note = f"; {block['note']}" if block.get("note") else ""
    return (
        f"  lower bound      {bound:.4f} rad proven, gap {100.0 * gap:.2f} % "
        f"({block.get('method', '')}{note})"
    )


def clearance_lines(s: dict[str, Any]) -> list[str]:
    """``min clearance`` with what was constrained and where it binds, and for a planar arm
    the whole links' minimum beside it (constrained or not: link 4 may pass closer than the
    control points that keep d0)."""
    clearance = s["min_clearance_m"]
    if clearance is None:
        return ["  min clearance    n/a"]
    line = f"  min clearance    {clearance * 1e3:.3f} mm"
    at = s.get("min_clearance_at")
    if "clearance_constrained" in s:
        where = f": pose {at['pose']}, {at['part']}, {at['obstacle']}" if at else ""
        line += f" ({s['clearance_constrained']}{where})"
    elif at is not None and at.get("pair") is None and "beyond_m" in at:
        line += f" (every pair more than {at['beyond_m'] * 1e3:.0f} mm above its d0)"
    elif at is not None and "pair" in at:  # a spatial arm: the pair nearest its own d0
        line += (
            f" (binds at pose {at['pose']}: {at['pair']}, {at['clearance_m'] * 1e3:.3f} mm "
            f"against its d0 {at['d0_m'] * 1e3:g} mm)"
        )
    lines = [line]
    whole, whole_at = s.get("min_link_clearance_m"), s.get("min_link_clearance_at")
    if whole is not None and whole_at is not None:
        constrained = "constrained" if whole_at.get("constrained") else "not constrained"
        lines.append(
            f"  whole links      {whole * 1e3:.3f} mm ({constrained}: pose {whole_at['pose']}, "
            f"{whole_at['part']}, {whole_at['obstacle']})"
        )
    return lines


def cmd_run(args: argparse.Namespace) -> int:
    scenario, method = load_with_method(args.scenario, args.method)
    if args.plot:
        from redres.plots.backend import require_matplotlib

        require_matplotlib()  # a missing extra fails before the solve, not after it
    require_extras(method)
    options = option_overrides(scenario, method, args.assignments)
    plan = plan_scenario_run(scenario, method, options, keep_going=args.keep_going)
    check_method_kind(method, scenario.kind)
    note_dropped_options(scenario, plan)  # --set goes over the file's options only for its method
    note_no_step_box(scenario, plan)
    bar = progress_bar(scenario.n_poses, f"{scenario.name} {method}")
    out = args.out or default_out_dir(scenario, method)
    bar.compiles = uses_numba(method)  # say so while the method's kernels compile
    # Not on a terminal (a log, a pipe, CI): a line every 10 s instead of the bar.
    log = progress_log(scenario.n_poses, f"{scenario.name} {method}")

    def on_result(result: Result) -> None:
        bar.on_result(result)
        log.on_result(result)

    with log:
        with output_folder(out) as out_dir, stop_on_signals(), bar:
            run = run_scenario(
                scenario,
                out_dir=out_dir,
                on_progress=on_result,
                plan=plan,
                on_stage=log.stage,
                check_reachability=args.check_reachability,
            )
        print_run(run, out_dir)
        if args.plot and run.result.status is not Status.INTERRUPTED:
            from redres.cli.plot import write_run_plots

            log.stage("drawing pictures")
            write_run_plots(out_dir, gif=not args.no_gif)
    from redres.cli.hints import next_steps

    for line in next_steps(run.summary, args.scenario, args.keep_going):
        print(line)
    return exit_code(run)


def option_overrides(
    scenario: Scenario, method: str, assignments: list[str]
) -> dict[str, Any] | None:
    """The options ``--set`` asks for over the file's (``None`` without ``--set``), checked."""
    if not assignments:
        return None
    from redres.methods.registry import make_options
    from redres.sweep import parse_assignment, scenario_options

    options = scenario_options(scenario, method)
    for text in assignments:
        name, values = parse_assignment(text)
        if len(values) != 1:
            raise RedresError(f"--set {text}: one value (redres sweep tries several)")
        options[name] = values[0]
    try:
        make_options(method, options)
    except RedresError as error:
        raise RedresError(f"--set {' '.join(assignments)}: {error}") from None
    return options


def exit_code(run: Run) -> int:
    """0 all poses met, 130 interrupted (as shells report SIGINT), 1 otherwise."""
    if run.result.success:
        return EXIT_OK
    return EXIT_INTERRUPTED if run.result.status is Status.INTERRUPTED else EXIT_UNMET
