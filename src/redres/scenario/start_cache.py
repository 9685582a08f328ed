"""The start solved for ``initial_joints = "ik"``, remembered per scenario content.

Solving pose 1's IK takes seconds (every analytic branch, 64 numeric starts, each scored
with the clearance model), and a scenario was solved again at every load. The solution is
kept

* in this process, and
* on disk in the user's cache folder (``$REDRES_CACHE_DIR``, else ``$XDG_CACHE_HOME/redres``,
  else ``~/.cache/redres``), in ``ik-starts/<key>.json``; ``REDRES_CACHE_DIR=off`` turns the
  disk copy off. Nothing is ever written next to the scenario or into the user's folders.

The key is the SHA-256 of everything the solution depends on: redres' version, whether the
analytic solver (EAIK) is installed, the scenario's text and the bytes of every file it reads
(the URDF, its SRDF and collision meshes, a poses CSV). A remembered solution is used only
after it is checked again on the loaded scenario (pose 1 within tolerance, clearance at
least d0, inside the joint limits); else it is solved anew. A cache that cannot be read or
written is ignored: it only saves time.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from redres.core.cache import user_cache_dir

_MEMORY: dict[str, tuple[float, ...]] = {}


def _files_read(scenario: Any) -> list[str]:
    """The files whose bytes the scenario's start depends on (sorted, existing)."""
    robot = scenario.robot
    names = [getattr(robot, "urdf_path", ""), getattr(robot, "srdf", "")]
    names += [source for _, source in getattr(scenario, "data_files", ())]
    names.append(scenario.poses_file or "")
    return sorted({name for name in names if name and os.path.isfile(name)})


def start_key(scenario: Any) -> str:
    """The hex SHA-256 naming ``scenario``'s solved start (module docstring)."""
    digest = hashlib.sha256()
    eaik = importlib.util.find_spec("eaik") is not None
    for part in (f"redres {_version()}", f"eaik {eaik}", scenario.text):
        digest.update(part.encode("utf-8") + b"\0")
    for name in _files_read(scenario):
        digest.update(Path(name).read_bytes() + b"\0")
    return digest.hexdigest()


def _version() -> str:
    """The installed redres' version (read here, not from the package: no import cycle)."""
    from importlib import metadata

    try:
        return metadata.version("redres")
    except metadata.PackageNotFoundError:  # a source tree never installed
        return "unknown"


def _read_disk(key: str, n: int) -> tuple[float, ...] | None:
    folder = user_cache_dir()
    if folder is None:
        return None
    try:
        data = json.loads((folder / "ik-starts" / f"{key}.json").read_text(encoding="utf-8"))
        q = tuple(float(v) for v in data["initial_joints"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return q if len(q) == n else None


def _write_disk(key: str, q: tuple[float, ...], source: str) -> None:
    folder = user_cache_dir()
    if folder is None:
        return
    text = json.dumps({"initial_joints": list(q), "scenario": source}) + "\n"
    target = folder / "ik-starts" / f"{key}.json"
    partial = target.with_name(f".{key}.{os.getpid()}.tmp")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        partial.write_text(text, encoding="utf-8")
        os.replace(partial, target)  # whole or absent: a reader never sees half a file
    except OSError:
        partial.unlink(missing_ok=True)  # a read-only home: the next load solves again


def cached_start(
    scenario: Any,
    solve: Callable[[], tuple[float, ...]],
    still_meets: Callable[[tuple[float, ...]], bool],
) -> tuple[tuple[float, ...], str]:
    """The remembered start of ``scenario`` if it ``still_meets`` pose 1, else ``solve()``'s
    (then remembered); and where it came from: ``"memory"``, ``"disk"`` or ``"solved"``."""
    key = start_key(scenario)
    n = scenario.robot.n_joints
    remembered = _MEMORY.get(key)
    if remembered is not None and still_meets(remembered):
        return remembered, "memory"
    stored = _read_disk(key, n)
    if stored is not None and still_meets(stored):
        _MEMORY[key] = stored
        return stored, "disk"
    q = solve()
    _MEMORY[key] = q
    _write_disk(key, q, scenario.source)
    return q, "solved"


def forget_starts() -> None:
    """Empty the in-process memory (the disk copy stays)."""
    _MEMORY.clear()
