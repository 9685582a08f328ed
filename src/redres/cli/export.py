"""``redres export DIR --format urscript``: a result folder's timed trajectory as a controller
program (:mod:`redres.timing.urscript`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from redres.cli.common import EXIT_OK
from redres.errors import RedresError

FORMATS = ("urscript",)


def register(sub: Any) -> None:
    export = sub.add_parser(
        "export",
        help="write a result folder's timed trajectory as a controller program "
        "(urscript: trajectory.script, movej to the start then servoj)",
    )
    export.add_argument("folder", type=Path, help="a result folder with trajectory_timed.csv")
    export.add_argument("--format", choices=FORMATS, required=True, help="the program's format")
    export.set_defaults(handler=cmd_export)


def cmd_export(args: argparse.Namespace) -> int:
    from redres.results.folder import ResultFolder
    from redres.timing.files import read_timed_csv
    from redres.timing.run import urscript_text
    from redres.timing.urscript import FILE_NAME

    folder: Path = args.folder
    result = ResultFolder(folder)
    result.check_files()
    timed_csv = folder / "trajectory_timed.csv"
    if not timed_csv.is_file():
        raise RedresError(
            f"{folder}: no trajectory_timed.csv (add [timing] to scenario.toml, then redres time)"
        )
    with result.locked(new_run=False):  # written as the folder's own entry, as a run writes it
        scenario, _, _ = result.read(need_summary=True)
        if scenario.timing is None:
            raise RedresError(f"{folder / 'scenario.toml'}: timing: no [timing] table")
        names, table = read_timed_csv(timed_csv)
        n = len(names)
        time, q, dq = table[:, 0], table[:, 1 : 1 + n], table[:, 1 + n : 1 + 2 * n]
        text = urscript_text(scenario, time, q, dq, names)
        result.update({FILE_NAME: text.encode("utf-8")})
    print(f"{folder}: wrote {FILE_NAME} ({text.count('servoj(')} servoj targets)")
    return EXIT_OK
