"""``redres time DIR``: the timed trajectory of an existing result folder (its ``[timing]``)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from redres.cli.common import EXIT_OK


def register(sub: Any) -> None:
    time = sub.add_parser(
        "time",
        help="time a result folder's trajectory (TOPP-RA, [timing] of its scenario.toml): "
        "trajectory_timed.csv, trajectory.json",
    )
    time.add_argument("folder", type=Path, help="a result folder (as redres run writes)")
    time.set_defaults(handler=cmd_time)


def cmd_time(args: argparse.Namespace) -> int:
    from redres.results.folder import ResultFolder
    from redres.timing.folder import time_result_folder
    from redres.timing.parametrize import import_toppra

    folder: Path = args.folder
    ResultFolder(folder).check_files()
    import_toppra()
    timed, summary = time_result_folder(folder)
    if "tool_speed" in timed.details:
        how = (
            f"tool speed {timed.details['tool_speed']} m/s held to "
            f"{timed.details['tool_speed_error']:.3%} for {timed.details['seam_s']:.4f} s"
        )
    else:
        how = f"TOPP-RA {timed.toppra_duration_s:.4f} s, stretch {timed.stretch:.4f}"
    print(
        f"{folder}: duration {timed.duration_s:.4f} s ({how}), {len(timed.time)} samples, "
        f"{timed.interpolation} interpolation; wrote trajectory_timed.csv, trajectory.json"
    )
    return EXIT_OK
