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
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

SIGNATURES = {
    "wrist_cosine": "void(f8[:,::1], f8[:,::1], f8[::1], f8[::1], i8, f8, f8, f8[::1], f8, f8, "
    "f8, f8[:,::1], f8[::1], b1[::1])",
    "assemble": "void(f8[:,::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], i8, f8[::1], "
    "f8[:,::1], b1, f8[:,::1], f8[:,::1])",
    "score": "void(f8[:,::1], f8[:,::1], f8[:,::1], b1[::1], f8[::1], i8[::1], f8[:,::1], "
    "i8[::1], f8[::1], b1[::1], f8[::1])",
    "keep_best": "void(f8[:,::1], f8[:,::1], f8[:,:,::1], f8[::1], f8[::1], f8[:,::1])",
}
"""The exported kernels and their signatures (``keep_best`` is :mod:`.zoom`'s)."""
_SOURCES = ("kernel.py", "zoom.py", "aot.py")


def cache_dir() -> Path:
    """Where compiled modules are kept (module docstring)."""
    root = os.environ.get("REDRES_CACHE_DIR")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "redres"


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
    here = Path(__file__).resolve().parent
    for name in _SOURCES:
        digest.update((here / name).read_bytes())
    import numpy

    for part in (sys.version, platform.machine(), numpy.__version__, _installed("numba")):
        digest.update(part.encode())
    return f"redres_self_motion_{digest.hexdigest()[:16]}"


def load() -> ModuleType | None:
    """The compiled module, if one was built for this source and these versions; else None."""
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return None  # "run interpreted" also means: not compiled ahead of time
    name = module_name()
    folder = cache_dir()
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
