"""``redres time DIR``: time an existing result folder's trajectory (the timed files, the
summary's entries), as a run with ``[timing]`` does at its end.

The folder is locked while it is read and written (a run writing it at the same time is
refused), and the timed files and the new summary go in as one set
(:meth:`redres.results.folder.ResultFolder.update`): never an old summary beside new timed files.
A summary that contradicts the folder's scenario or trajectory (a hand edit) is refused.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.errors import RedresError
from redres.results.folder import SUMMARY, ResultFolder
from redres.scenario.model import Scenario
from redres.timing.run import joint_names, time_trajectory, timing_summary, urscript_text
from redres.timing.urscript import FILE_NAME as URSCRIPT

if TYPE_CHECKING:
    from redres.timing.parametrize import TimedTrajectory


def summary_contradiction(
    scenario: Scenario, trajectory: np.ndarray, summary: dict[str, Any]
) -> tuple[str, Any, str] | None:
    """The first entry of ``summary`` the folder's scenario or trajectory contradicts, as
    ``(key, value, why)``, or ``None``.

    ``trajectory`` holds ``k + 1`` rows (the start and ``k`` poses); the summary's figures are
    those of that trajectory, so its pose counts and its verdict must agree with it.
    """
    rows = len(trajectory) - 1
    checks: list[tuple[str, bool, str]] = []
    if "scenario" in summary:
        checks.append(("scenario", summary["scenario"] == scenario.name, f"not {scenario.name!r}"))
    if "poses" in summary:
        checks.append(
            ("poses", summary["poses"] == scenario.n_poses, f"the scenario has {scenario.n_poses}")
        )
    if "solved_poses" in summary:
        solved = summary["solved_poses"]
        fits = isinstance(solved, int) and not isinstance(solved, bool) and 0 <= solved <= rows
        checks.append(("solved_poses", fits, f"trajectory.csv holds {rows} poses"))
    if "success" in summary:
        success = summary["success"]
        checks.append(("success", isinstance(success, bool), "not true or false"))
        if success is True:
            checks.append(
                (
                    "success",
                    rows == scenario.n_poses,
                    f"trajectory.csv holds {rows} of {scenario.n_poses} poses",
                )
            )
            if "status" in summary:
                checks.append(("status", summary["status"] == "success", "success is true"))
            if "unmet_poses" in summary:
                checks.append(("unmet_poses", summary["unmet_poses"] == [], "success is true"))
    if "joint_names" in summary:
        names = joint_names(scenario)
        checks.append(("joint_names", summary["joint_names"] == names, f"the arm's are {names}"))
    for key, holds, why in checks:
        if not holds:
            return key, summary[key], why
    return None


def time_result_folder(folder: Path) -> tuple[TimedTrajectory, dict[str, Any]]:
    """Time an existing result folder's ``trajectory.csv`` (re-verified first), write the
    timed files and update its ``summary.json``; returns the timing and the new summary.

    Raises:
        FolderBusyError: a run is writing the folder.
        RedresError: no ``[timing]``, a trajectory the verifier rejects, or a summary that
            contradicts the folder (one line naming the file, the key and the value).
    """
    from redres.results.json_text import json_text
    from redres.timing.files import timed_files
    from redres.verify import verify_trajectory

    result = ResultFolder(folder)
    with result.locked(new_run=False):
        scenario, trajectory, summary = result.read(need_summary=True)
        if scenario.timing is None:
            raise RedresError(
                f"{folder / 'scenario.toml'}: timing: no [timing] table (add one to time the "
                "result)"
            )
        wrong = summary_contradiction(scenario, trajectory, summary)
        if wrong is not None:
            key, value, why = wrong
            raise RedresError(
                f"{folder / SUMMARY}: {key}: contradicts the folder ({why}) (got {value!r}); "
                "run the scenario again to rewrite it"
            )
        check = verify_trajectory(scenario, trajectory, check_box=False)
        if not check.ok:
            raise RedresError(
                f"{folder / 'trajectory.csv'}: not timed, the verifier rejects it: "
                f"{check.failures[0]}"
            )
        timed = time_trajectory(scenario, trajectory)
        names = joint_names(scenario)
        summary = {**summary, "joint_names": names, **timing_summary(scenario.timing, timed)}
        files = timed_files(names, timed.time, timed.q, timed.dq, timed.ddq)
        if scenario.timing.urscript or (folder / URSCRIPT).is_file():
            # a program from an earlier timing must never stay beside new timed files
            files[URSCRIPT] = urscript_text(scenario, timed.time, timed.q, timed.dq).encode("utf-8")
        result.update({**files, SUMMARY: json_text(summary).encode("utf-8")})
    return timed, summary
