"""``self_motion``'s kernels compiled ahead of time: a plain extension module, no numba at run time.

With numba's JIT, every process that runs ``self_motion`` first imports numba (about 0.25 s on
a quiet 2-core Xeon) and loads the four kernels from numba's disk cache (about 0.15 s more),
for a solve of about 50 ms. ``python -m redres.solvers.self_motion.aot_build``
compiles the same four functions of :mod:`.kernel` and :mod:`.zoom` once, with numba's AOT
compiler (``numba.pycc``), into an extension module in redres' cache folder; later processes
import it like any other module (a few milliseconds) and never import numba.

The module is keyed by the kernels' source, and by the Python, NumPy and numba versions, so
a changed kernel or an upgrade is never served by a stale build: it is simply not found, and
the JIT path runs as before. The exported signatures are those the JIT compiles for these
calls (C-contiguous float64/int64/bool arrays); a call with other types raises ``TypeError``
in the compiled function, and :func:`exported` then falls back to the JIT function. The code
is the same LLVM output as the JIT's without fast-math, so results are the same bits (tested).

Cache folder: ``$REDRES_CACHE_DIR``, else ``$XDG_CACHE_HOME/redres``, else ``~/.cache/redres``.

A run builds the module itself the first time (:func:`ensure_built`, called before the solve by
:mod:`redres.methods.kernel_load`): where numba is installed and no module is found, it says so
on stderr and compiles it in a child process (``aot_build``), into a temporary folder beside the
cache that is then renamed into place, so that a process never loads a half-written file. A
lock file makes concurrent first runs build once: the others wait for it (a lock whose process
has died is taken over). A failed build leaves a marker, so later runs take the JIT path at
once instead of failing again (delete ``*.failed`` in the cache folder, or run ``aot_build``,
to try again). ``REDRES_AOT_BUILD=0`` turns the automatic build off.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from redres.core.cache import user_cache_dir

SIGNATURES = {
    "sample": "void(f8[:,::1], f8[::1], f8[:,::1], i8, f8[:,::1], b1, f8[::1], i8[::1], f8[::1], "
    "f8[:,::1], i8[::1], f8[:,::1], f8[::1], b1[::1], b1[::1], f8[::1])",
    "continuous": "void(f8[:,::1], f8[::1], f8[:,::1], b1)",
    "score": "void(f8[:,::1], b1[::1], f8[::1], i8[::1], f8[::1], f8[:,::1], i8[::1], f8[::1], "
    "b1[::1], f8[::1])",
    "keep_best": "void(f8[:,::1], f8[:,::1], f8[:,:,::1], f8[::1], f8[::1], f8[:,::1])",
    "zoom": "void(f8[::1], f8[::1], f8[:,::1], f8[::1], f8, f8, f8[::1], f8[:,::1], f8[:,::1], "
    "b1, f8[::1], i8[::1], f8[::1], f8[:,::1], i8[::1], i8[::1])",
    "scan_and_zoom": "void(f8[::1], f8, f8, b1, i8, f8, f8, f8[::1], f8[:,::1], f8[:,::1], b1, "
    "f8[::1], i8[::1], f8[::1], f8[:,::1], i8[::1], f8[::1], i8[::1], f8[::1])",
}
"""The exported kernels of :mod:`.kernel` and their signatures."""
_SOURCES = (
    "solvers/self_motion/kernel.py",
    "solvers/self_motion/zoom.py",
    "solvers/self_motion/aot.py",
    "planar/geometry_kernel.py",
)
"""The files whose code the module holds, from the package's folder."""


def _installed(package: str) -> str:
    """Where ``package`` is installed and when that file last changed ("absent" without it),
    found without importing it or scanning the installed distributions (which takes tens of
    milliseconds): an upgrade rewrites the file."""
    spec = importlib.util.find_spec(package)
    if spec is None or spec.origin is None:
        return "absent"
    stat = os.stat(spec.origin)
    return f"{spec.origin}:{stat.st_size}:{stat.st_mtime_ns}"


def module_name() -> str:
    """The module's name: a digest of the kernels' source and the versions that compile it."""
    digest = hashlib.sha256()
    package = Path(__file__).resolve().parents[2]
    for name in _SOURCES:
        digest.update((package / name).read_bytes())
    import numpy

    for part in (sys.version, platform.machine(), numpy.__version__, _installed("numba")):
        digest.update(part.encode())
    return f"redres_self_motion_{digest.hexdigest()[:16]}"


def load() -> ModuleType | None:
    """The compiled module, if one was built for this source and these versions; else None."""
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return None  # "run interpreted" also means: not compiled ahead of time
    name = module_name()
    folder = user_cache_dir()
    if folder is None:  # caches turned off: the JIT path runs
        return None
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = folder / f"{name}{suffix}"
        if path.is_file():
            spec = importlib.util.spec_from_file_location(name, path)
            if spec is None or spec.loader is None:
                return None
            module = importlib.util.module_from_spec(spec)
            try:
                spec.loader.exec_module(module)
            except ImportError:  # built for another platform: the JIT path runs
                return None
            return module
    return None


_MODULE: ModuleType | None | bool = False


def loaded() -> ModuleType | None:
    """:func:`load`, once per process."""
    global _MODULE
    if _MODULE is False:
        _MODULE = load()
    return _MODULE  # type: ignore[return-value]


def exported(name: str, jit_function: Callable[..., Any]) -> Callable[..., Any]:
    """The compiled ``name`` where the module is built, calling ``jit_function`` for argument
    types it was not compiled for; ``jit_function`` itself where it is not."""
    module = loaded()
    if module is None:
        return jit_function
    compiled = getattr(module, name)

    def call(*args: Any) -> Any:
        try:
            return compiled(*args)
        except TypeError:  # another layout or dtype than the exported signature
            return jit_function(*args)

    call.__doc__ = jit_function.__doc__
    call.__name__ = name
    return call


BUILD_NOTICE = "compiling self_motion's kernels ahead of time (first run only, about 30 s)"
"""What a run prints on stderr before it builds the module."""
LOCK_WAIT_S = 900.0
"""How long a run waits for another process's build before it takes the JIT path [s]."""


def _notice(message: str) -> None:
    print(f"redres: {message}", file=sys.stderr, flush=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: alive
        return True
    return True


def _take_lock(lock: Path) -> bool:
    """Create ``lock`` holding this pid; False if another living process holds it."""
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                holder = int(lock.read_text().strip() or "0")
            except (OSError, ValueError):
                holder = 0
            if holder and _alive(holder):
                return False
            lock.unlink(missing_ok=True)  # its builder died: take it over
            continue
        with os.fdopen(fd, "w") as handle:
            handle.write(str(os.getpid()))
        return True
    return False


def ensure_built(notice: Any = _notice) -> ModuleType | None:
    """The compiled module, built first if numba is installed and none is found (module
    docstring); ``None`` where it cannot be (then the JIT path runs)."""
    global _MODULE
    module = loaded()
    if module is not None or os.environ.get("REDRES_AOT_BUILD", "1") in ("0", ""):
        return module
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0") or _installed("numba") == "absent":
        return None
    folder = user_cache_dir()
    if folder is None:  # caches turned off: nothing is written, the JIT path runs
        return None
    name = module_name()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    failed = folder / f"{name}.failed"
    if failed.exists():
        return None
    lock = folder / f"{name}.lock"
    deadline = time.monotonic() + LOCK_WAIT_S
    while not _take_lock(lock):  # another run is building it: wait, then load its module
        if time.monotonic() > deadline:
            return None
        time.sleep(0.2)
        if not lock.exists():
            _MODULE = False
            return loaded()
    try:
        _MODULE = False
        if loaded() is not None:  # built while this run waited for the lock
            return loaded()
        notice(f"{BUILD_NOTICE}, into {folder}")
        scratch = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=folder))
        try:
            env = {**os.environ, "REDRES_CACHE_DIR": str(scratch), "REDRES_AOT_BUILD": "0"}
            done = subprocess.run(
                [sys.executable, "-m", "redres.solvers.self_motion.aot_build"],
                capture_output=True,
                text=True,
                env=env,
            )
            built = [p for p in scratch.iterdir() if p.name.startswith(name + ".")]
            if done.returncode != 0 or not built:
                failed.write_text(done.stderr[-4000:])
                notice(f"compiling ahead of time failed (details in {failed}); using the JIT")
                return None
            for path in built:
                os.replace(path, folder / path.name)  # atomic: never a half-written module
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
        _MODULE = False
        return loaded()
    finally:
        lock.unlink(missing_ok=True)
