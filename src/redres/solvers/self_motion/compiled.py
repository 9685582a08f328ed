"""The optional numba compiler of the self-motion kernels (:mod:`.kernel`, :mod:`.viterbi`).

With the ``fast`` extra the kernels are compiled by numba and cached on disk; without it
``jit`` returns them unchanged (plain Python, the same results to the last bit, as the tests
check). Their callers use them only where :data:`HAVE_NUMBA`: interpreted scalar loops are
about ten times slower than the NumPy code they replace, so without numba, and under
``NUMBA_DISABLE_JIT=1`` (numba imports but compiles nothing), the NumPy code runs.

Where ``self_motion``'s kernels were compiled ahead of time (:mod:`.aot`), numba is not even
imported: ``jit`` then defers it to the first call of a kernel that module does not hold
(``continuous``, the Viterbi relaxation), which compiles every deferred kernel of its module
at once, so that kernels calling kernels see numba dispatchers.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from collections.abc import Callable
from typing import Any

from redres.solvers.self_motion import aot

_DISABLED = os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")
AHEAD_OF_TIME = not _DISABLED and aot.loaded() is not None
"""``self_motion``'s kernels come from the ahead-of-time module: numba is imported lazily."""

if AHEAD_OF_TIME:
    numba: Any = None
    HAVE_NUMBA = importlib.util.find_spec("numba") is not None
else:
    try:  # the ``fast`` extra
        import numba

        HAVE_NUMBA = not numba.config.DISABLE_JIT
    except ImportError:  # pragma: no cover - exercised where numba is absent
        numba = None
        HAVE_NUMBA = False

_DEFERRED: dict[str, list[Callable[..., Any]]] = {}
"""Kernels whose compilation waits for their first call, by module."""


def _identity(function: Callable[..., Any]) -> Callable[..., Any]:
    return function


def _compile_module(module_name: str) -> None:
    import numba as jit_compiler

    module = sys.modules[module_name]
    for function in _DEFERRED.pop(module_name, []):
        setattr(module, function.__name__, jit_compiler.njit(cache=True)(function))


def _deferred(function: Callable[..., Any]) -> Callable[..., Any]:
    module_name = function.__module__
    _DEFERRED.setdefault(module_name, []).append(function)

    def call(*args: Any) -> Any:
        if module_name in _DEFERRED:
            _compile_module(module_name)
        return getattr(sys.modules[module_name], function.__name__)(*args)

    call.__name__ = function.__name__
    call.__doc__ = function.__doc__
    call.py_func = function  # type: ignore[attr-defined]
    return call


jit: Callable[[Callable[..., Any]], Callable[..., Any]]
if AHEAD_OF_TIME and HAVE_NUMBA:
    jit = _deferred
elif HAVE_NUMBA:
    jit = numba.njit(cache=True)
else:
    jit = _identity
"""Compile (numba, cached; deferred beside an ahead-of-time build) or keep as plain Python."""
