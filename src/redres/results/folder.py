"""A result folder: the one place that knows its file names, writes them and reads them back.

A result folder holds one run: ``scenario.toml`` (the scenario copy, with its input files in
``inputs/``), ``trajectory.csv``, ``steps.csv`` and ``summary.json``, and, once drawn, the
pictures and ``report.html``. :class:`ResultFolder` writes the run's files as one set under the
folder's lock (:mod:`redres.results.folder_lock`), so a second run on the same folder is refused,
and only redres's own entries are ever renamed (:mod:`redres.results.staging`): the user's entries
and the folder itself are never moved. Which entries are redres's is written in the folder's
manifest ``.redres-files``; :meth:`ResultFolder.read` is the one reader (``redres plot``,
``report``, ``compare`` and ``sweep`` use it).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from redres.errors import FolderBusyError, OutputError, RedresError
from redres.results import folder_lock, staging
from redres.results.scenario_copy import INPUTS

SCENARIO = "scenario.toml"
TRAJECTORY = "trajectory.csv"
STEPS = "steps.csv"
SUMMARY = "summary.json"
RUN_FILES = (TRAJECTORY, STEPS, SUMMARY)
"""What a run writes besides its scenario copy."""
PICTURES = ("arm.png", "joints.png", "clearance.png", "motion.gif", "viewer.html")
"""The pictures ``redres plot`` draws into a result folder (and its 3-D replay)."""
REPORT = "report.html"
MARKERS = (TRAJECTORY, SUMMARY, SCENARIO)
"""Files any of which marks a folder as a result folder."""
OWNED = (
    SCENARIO,
    *RUN_FILES,
    *PICTURES,
    REPORT,
    INPUTS,
    "trajectory.json",
    "trajectory_timed.csv",
    "trajectory.script",
)
"""Top-level names a run's files use: in a result folder, those of them that redres wrote go
when a new run's set comes in (an old run's pictures never survive beside new files)."""
CORE = (SCENARIO, *RUN_FILES)
"""Names every run writes: a folder where the user holds one of them is refused."""
TIMED = ("trajectory_timed.csv", "trajectory.json")
"""The timed files of a run with ``[timing]``."""
MANIFEST = ".redres-files"
"""The folder's list of the top-level entries redres wrote (JSON), installed with each set."""
INTERNAL = (MANIFEST, folder_lock.LOCK_NAME, staging.JOURNAL)
"""redres's bookkeeping inside a folder: never a user's entry, never in a set."""


MAX_NAME_BYTES = 200
"""Longest result folder name: file systems allow 255 bytes (older versions put ~30 more beside
it: a staging sibling)."""


def check_folder_name(path: Path) -> None:
    """Refuse, in one line, a folder path with a part too long for the file system.

    Raises:
        OutputError: a part of ``path`` longer than :data:`MAX_NAME_BYTES`.
    """
    for part in path.parts:
        size = len(os.fsencode(part))
        if size > MAX_NAME_BYTES:  # room for the suffix an older staging sibling adds
            raise OutputError(
                f"{part[:40]}...: folder name too long ({size} bytes, at most {MAX_NAME_BYTES})"
            )


@dataclass(frozen=True)
class ResultFolder:
    """A result folder at ``path`` (which need not exist yet)."""

    path: Path

    def __init__(self, path: str | os.PathLike[str]) -> None:
        object.__setattr__(self, "path", Path(path))

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    @property
    def scenario_file(self) -> Path:
        return self.path / SCENARIO

    @property
    def trajectory_file(self) -> Path:
        return self.path / TRAJECTORY

    @property
    def summary_file(self) -> Path:
        return self.path / SUMMARY

    @contextmanager
    def locked(self, new_run: bool = True) -> Iterator[ResultFolder]:
        """Hold the folder's lock (creating the folder) while the block runs.

        An installation a killed run left unfinished is completed first
        (:func:`redres.results.staging.recover`). For a ``new_run`` the current folder (or one
        holding it) is refused: a run there would write its files among the user's own.

        Raises:
            FolderBusyError: another live run writes this folder.
        """
        check_folder_name(self.path)
        here = Path.cwd().resolve()
        target = self.path.resolve()
        if new_run and (target == here or target in here.parents):
            raise OutputError(
                f"{self.path}: the current folder (or one holding it) cannot be a result "
                "folder: a run would write its files among yours; name a folder for the results"
            )
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise OutputError(f"{self.path}: cannot create the folder ({error.strerror})") from None
        with folder_lock.locked(self.path):
            staging.recover(self.path)
            staging.rescue_legacy_staging(self.path, (*OWNED, *INTERNAL))
            yield self

    def settle(self, wait_s: float = 2.0) -> None:
        """Before reading: let an installation under way end, or finish one a killed run left.

        Waits up to ``wait_s`` [s] for a live writer; a folder that cannot be locked
        (read-only) is read as it is.
        """
        deadline = time.monotonic() + wait_s
        while staging.pending(self.path):
            if folder_lock.holds(self.path):
                staging.recover(self.path)
                return
            try:
                with folder_lock.locked(self.path):
                    staging.recover(self.path)
                return
            except FolderBusyError:
                if time.monotonic() > deadline:
                    return
                time.sleep(0.02)
            except OutputError:
                return

    def _manifest(self) -> dict[str, list[str]] | None:
        """The folder's manifest: ``entries`` (redres's names) and ``users`` (names of
        :data:`OWNED` the user held when redres first wrote here), or ``None``."""
        try:
            data = json.loads((self.path / MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if not isinstance(data, dict):
            return None
        lists = {key: data.get(key, []) for key in ("entries", "users")}
        for names in lists.values():
            if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
                return None
        return lists

    def _is_legacy_result_folder(self) -> bool:
        """A result folder an older redres wrote (no manifest): its three files, and a summary
        with a run's keys (a user's own ``summary.json`` is not taken for one)."""
        if not all((self.path / name).is_file() for name in MARKERS):
            return False
        try:
            data = json.loads(self.summary_file.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return False
        return isinstance(data, dict) and {"method", "status", "solved_poses"} <= set(data)

    def entries(self) -> tuple[set[str], set[str]]:
        """The folder's top-level names as ``(redres's, the user's)`` (bookkeeping left out).

        redres's are those its manifest lists and, in a result folder, the files of
        :data:`OWNED` the user did not hold before redres first wrote there (pictures drawn
        by ``redres plot``). A folder that was never a result folder has none.
        """
        try:
            present = {entry.name for entry in os.scandir(self.path)}
        except OSError:
            return set(), set()
        present = {n for n in present if n not in INTERNAL and not _is_staging(n)}
        manifest = self._manifest()
        if manifest is not None:
            users = set(manifest["users"])
            ours = set(manifest["entries"]) | {
                n for n in OWNED if n not in users and self._plain_file(n)
            }
        elif self._is_legacy_result_folder():
            ours = {n for n in OWNED if self._plain_file(n)}
        else:
            ours = set()
        ours &= present
        return ours, present - ours

    def _plain_file(self, name: str) -> bool:
        path = self.path / name
        return path.is_file() and not path.is_symlink()

    def check_writable(self, names: Iterable[str]) -> None:
        """Refuse, in one line, a folder where the user holds one of ``names`` (top-level).

        Raises:
            OutputError: ``names`` include an entry redres did not write.
        """
        _ours, users = self.entries()
        for name in names:
            if name in users:
                raise OutputError(
                    f"{self.path / name}: not written by redres, and redres would write that "
                    "name; move it or name another folder for the results"
                )

    def check_inputs(self, inputs: Iterable[str | os.PathLike[str] | None]) -> None:
        """Refuse a folder where the run would replace one of its own input files.

        ``redres run scenario.toml --out .`` would otherwise overwrite the scenario with its
        copy. Re-running a result folder's own ``scenario.toml`` into it is allowed: the copy
        is the same file.

        Raises:
            OutputError: an input file is one the run's files would replace.
        """
        if self.trajectory_file.is_file():
            return
        owned = {(self.path / name).resolve() for name in OWNED}
        for item in inputs:
            if item is None or str(item).startswith("<"):
                continue
            source = Path(item).resolve()
            if source in owned or any(parent in owned for parent in source.parents):
                raise OutputError(
                    f"{self.path}: holds the input file {item}, which the run's files would "
                    "replace; name another folder for the results"
                )

    def replace(self, files: Mapping[str, bytes]) -> None:
        """Make redres's entries of the folder exactly ``files`` (relative names).

        Must be called while holding :meth:`locked`. redres's earlier entries that are not in
        the new set go (old pictures); the user's entries stay where they are.

        Raises:
            OutputError: a name of ``files`` is the user's (see :meth:`check_writable`).
            OutputWriteError: the files could not be written; the folder keeps its old set.
        """
        self._install(files, keep_others=False)

    def update(self, files: Mapping[str, bytes]) -> None:
        """Replace some of redres's files (``redres time``), the others kept, as one set.

        Raises:
            OutputError, OutputWriteError: as :meth:`replace`.
        """
        self._install(files, keep_others=True)

    def _install(self, files: Mapping[str, bytes], keep_others: bool) -> None:
        ours, users = self.entries()
        top = list(dict.fromkeys(Path(name).parts[0] for name in files))
        self.check_writable(top)
        manifest = self._manifest()
        held = {n for n in OWNED if n in users}
        if manifest is not None:
            held |= set(manifest["users"]) & users
        entries = sorted(set(top) | (ours if keep_others else set()))
        record = {"entries": entries, "users": sorted(held)}
        last = (STEPS, TRAJECTORY, *TIMED, SCENARIO, SUMMARY)  # summary.json: the readers' key
        order = [n for n in top if n not in last] + [n for n in last if n in top] + [MANIFEST]
        staged = {**files, MANIFEST: (json.dumps(record, indent=1) + "\n").encode()}
        staging.install(self.path, staged, order, set() if keep_others else ours - set(top))

    def read_summary(self) -> dict[str, Any]:
        """``summary.json`` as a dict (``{}`` when absent), or a one-line error."""
        self.settle()
        if not self.summary_file.is_file():
            return {}
        try:
            data = json.loads(self.summary_file.read_text(encoding="utf-8"))
        except (ValueError, OSError) as error:
            raise RedresError(f"{self.summary_file}: invalid JSON: {error}") from None
        if not isinstance(data, dict):
            raise RedresError(f"{self.summary_file}: not a summary (not a JSON object)")
        return data

    def read_trajectory(self) -> np.ndarray:
        """``trajectory.csv`` as a ``(k + 1, n)`` array [rad]."""
        from redres.results.trajectory import read_trajectory

        return read_trajectory(self.trajectory_file)

    def check_files(self, need_summary: bool = True) -> None:
        """Raise a one-line :class:`RedresError` naming the first of ``scenario.toml``,
        ``trajectory.csv`` (and ``summary.json`` when ``need_summary``) the folder lacks."""
        for name in (SCENARIO, TRAJECTORY) + ((SUMMARY,) if need_summary else ()):
            if not (self.path / name).is_file():
                raise RedresError(f"{self.path}: not a result folder (no {name})")

    def read(self, need_summary: bool = False) -> tuple[Any, np.ndarray, dict[str, Any]]:
        """The folder's scenario, trajectory ``(k + 1, n)`` and summary (``{}`` if absent).

        Raises:
            RedresError: a file is missing (``summary.json`` only when ``need_summary``) or
                invalid; the message names it.
        """
        from redres.scenario.file import load_scenario

        self.settle()
        self.check_files(need_summary)
        summary = self.read_summary()
        return load_scenario(self.scenario_file), self.read_trajectory(), summary


def _is_staging(name: str) -> bool:
    return name.startswith(staging.STAGING_MARK) or name.startswith(f"{staging.JOURNAL}.")
