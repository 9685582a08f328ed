"""A set of redres's own files installed into a folder, and nothing else in it ever touched.

A run's files (trajectory, records, summary, scenario copy) must agree with each other, also
when the run is killed, the disk fills up or a second signal arrives while they are written,
and the user's own entries in the folder (notes, data, other folders) must never be moved,
whatever instant a signal or a ``kill -9`` lands. So the folder itself is never renamed or
swapped (its mode, owner and inode stay), and only redres's own names are renamed:

1. The new set is written into a hidden staging folder *inside* the folder,
   ``.redres-staging-PID`` (every file flushed to disk). Nothing else is touched yet, so a
   failure or a signal here leaves the folder as it was; the staging folder holds nothing but
   redres's new files and is removed.
2. A journal ``.redres-commit`` is written (atomically): the staging folder's name, the names
   to install and the names of redres's earlier files to retire.
3. Each staged name is renamed over its place, one ``rename`` each (a file replaces a file
   atomically; an earlier entry of another type is first renamed into the staging folder's
   ``.redres-old``); retired names go to ``.redres-old`` too. SIGINT and SIGTERM are held back
   meanwhile. Only names in the journal move, and those are redres's.
4. The journal is removed, then the staging folder.

A process killed during step 3 (``kill -9``, the signal watchdog) leaves the journal: the next
holder of the folder's lock, or the next reader, finishes the installation from it
(:func:`recover`): a name still in the staging folder is not installed yet, so every step can be
repeated. Readers see the new files once the journal is gone.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import threading
from collections.abc import Collection, Iterator, Mapping, Sequence
from pathlib import Path

from redres.errors import OutputWriteError
from redres.results.folder_lock import process_alive

STAGING_MARK = ".redres-staging-"
"""Start of a staging folder's name inside the folder: ``.redres-staging-PID``."""
OLD = ".redres-old"
"""Inside a staging folder: redres's earlier entries retired by an installation."""
JOURNAL = ".redres-commit"
"""The journal of an installation under way, inside the folder."""


def staging_path(folder: Path) -> Path:
    """The staging folder of this process inside ``folder``."""
    return folder / f"{STAGING_MARK}{os.getpid()}"


def write_file(path: Path, data: bytes) -> None:
    """Write ``data`` to a new file ``path`` and flush it to disk."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())


def _fsync_folder(folder: Path) -> None:
    with contextlib.suppress(OSError):  # some file systems cannot sync a folder
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM held back while the block runs (main thread), then delivered.

    The handlers are swapped for one that only records the signal (a signal mask would hold it
    back from the main thread alone, and another thread may receive it); the first signal
    recorded is raised again once the previous handlers are back.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {
        sig: signal.signal(sig, lambda signum, frame: caught.append(signum)) for sig in held
    }
    try:
        yield
    finally:
        for sig, handler in previous.items():  # None: a handler not set from Python
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        if caught:
            signal.raise_signal(caught[0])


def install(
    folder: Path, files: Mapping[str, bytes], order: Sequence[str], retire: Collection[str]
) -> None:
    """Install ``files`` (names relative to ``folder``) as one set and retire ``retire``.

    Must be called while holding the folder's lock. Only the top-level names of ``files`` and
    the names in ``retire`` are renamed; every other entry of ``folder``, and ``folder`` itself,
    stays as it is.

    Args:
        folder: an existing folder.
        files: the new set, ``{relative name: bytes}``.
        order: the top-level names of ``files`` in the order they are renamed in (the file
            readers look at first goes last).
        retire: top-level names of redres's earlier files to take out (old pictures, ...).

    Raises:
        OutputWriteError: a file could not be written; ``folder`` is unchanged.
    """
    staging = staging_path(folder)
    try:
        if staging.exists():
            shutil.rmtree(staging)
        staging.mkdir()
        for name, data in files.items():
            write_file(staging / name, data)
        _fsync_folder(staging)
    except BaseException as error:  # a second Ctrl-C mid-write too: the folder keeps its set
        shutil.rmtree(staging, ignore_errors=True)
        if not isinstance(error, OSError):
            raise
        reason = error.strerror or str(error)
        raise OutputWriteError(
            f"{folder}: cannot write the result files ({reason}); the folder keeps its "
            "previous files"
        ) from None
    journal = {"pid": os.getpid(), "staging": staging.name, "install": list(order)}
    journal["retire"] = sorted(set(retire) - set(order))
    with _signals_held():
        try:
            write_file(folder / f"{JOURNAL}.{os.getpid()}", json.dumps(journal).encode())
            os.replace(folder / f"{JOURNAL}.{os.getpid()}", folder / JOURNAL)
        except OSError as error:
            shutil.rmtree(staging, ignore_errors=True)
            with contextlib.suppress(OSError):
                os.unlink(folder / f"{JOURNAL}.{os.getpid()}")
            raise OutputWriteError(
                f"{folder}: cannot write the result files ({error.strerror}); the folder keeps "
                "its previous files"
            ) from None
        _fsync_folder(folder)
        try:
            _apply(folder, journal)
        except OSError as error:
            raise OutputWriteError(
                f"{folder}: cannot finish installing the result files ({error.strerror}); "
                f"{folder / JOURNAL} says what is left: the next run or reader completes it"
            ) from None


def _apply(folder: Path, journal: Mapping[str, object]) -> None:
    """Steps 3 and 4 of the module's procedure; may be repeated after an interruption."""
    staging = folder / str(journal["staging"])
    old = staging / OLD
    for name in _names(journal.get("install")):
        source, target = staging / name, folder / name
        if not os.path.lexists(source):
            continue  # installed before the interruption
        if os.path.lexists(target) and not (_is_file(source) and _is_file(target)):
            old.mkdir(exist_ok=True)
            os.rename(target, old / name)
        os.replace(source, target)
    for name in _names(journal.get("retire")):
        if os.path.lexists(folder / name):
            old.mkdir(exist_ok=True)
            os.rename(folder / name, old / name)
    _fsync_folder(folder)
    os.unlink(folder / JOURNAL)
    _fsync_folder(folder)
    shutil.rmtree(staging, ignore_errors=True)


def _is_file(path: Path) -> bool:
    return path.is_file() and not path.is_symlink()


def _names(value: object) -> list[str]:
    """Top-level names from a journal (anything else, such as ``../x``, is ignored)."""
    if not isinstance(value, list):
        return []
    return [
        v
        for v in value
        if isinstance(v, str) and v and "/" not in v and "\\" not in v and v not in (".", "..")
    ]


def pending(folder: Path) -> bool:
    """Whether an installation into ``folder`` was left unfinished (or is under way)."""
    return os.path.lexists(folder / JOURNAL)


def recover(folder: Path) -> None:
    """Finish an installation a killed process left, and remove dead processes' staging.

    Must be called while holding the folder's lock. A staging folder holds only redres's
    files (new ones, or earlier ones retired), so removing it never loses a user's entry.
    """
    if pending(folder):
        try:
            journal = json.loads((folder / JOURNAL).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            journal = None
        staging = isinstance(journal, dict) and (folder / str(journal.get("staging", ""))).is_dir()
        if isinstance(journal, dict) and staging and _is_staging_name(str(journal["staging"])):
            with _signals_held():
                _apply(folder, journal)
        else:  # the journal is written after its staging folder is complete: nothing to do
            with contextlib.suppress(OSError):
                os.unlink(folder / JOURNAL)
    with contextlib.suppress(OSError):
        for entry in folder.iterdir():
            pid = entry.name[len(STAGING_MARK) :]
            if _is_staging_name(entry.name) and int(pid) != os.getpid():
                if not process_alive(int(pid)):
                    shutil.rmtree(entry, ignore_errors=True)
            elif entry.name.startswith(f"{JOURNAL}.") and entry.is_file():
                with contextlib.suppress(ValueError, OSError):
                    if not process_alive(int(entry.name.rsplit(".", 1)[1])):
                        entry.unlink()


def _is_staging_name(name: str) -> bool:
    return name.startswith(STAGING_MARK) and name[len(STAGING_MARK) :].isdigit()


def rescue_legacy_staging(folder: Path, owned: Collection[str]) -> None:
    """Put back what an older version's staging sibling (``.NAME.redres-staging-PID`` beside
    the folder) of a dead process holds that the folder lacks; remove the sibling only when
    what is left in it is redres's own names.

    Older versions swapped the whole folder with that sibling and moved the user's entries
    back one by one, so a kill could strand them there.
    """
    prefix = f".{folder.name}{STAGING_MARK}"
    with contextlib.suppress(OSError):
        for sibling in folder.parent.iterdir():
            pid = sibling.name[len(prefix) :]
            if not sibling.name.startswith(prefix) or not pid.isdigit() or not sibling.is_dir():
                continue
            if process_alive(int(pid)):
                continue
            for entry in list(sibling.iterdir()):
                if not os.path.lexists(folder / entry.name):
                    with contextlib.suppress(OSError):
                        os.rename(entry, folder / entry.name)
            left = {entry.name for entry in sibling.iterdir()}
            if left <= set(owned):
                shutil.rmtree(sibling, ignore_errors=True)
