"""The one rule by which redres' scalar-loop kernels are compiled: numba where it is installed.

Every kernel is written once, as plain Python on floats and arrays, and decorated with
:func:`jit`:

* with the ``fast`` extra (numba), it is compiled by ``numba.njit(cache=True)``, on its first
  call: decorating imports nothing, so importing a kernel module never imports numba (about
  0.25 s), and a process whose kernels were compiled ahead of time
  (:mod:`redres.solvers.self_motion.aot`) never imports it at all. The first call of any kernel
  of a module compiles, or loads from numba's disk cache, every kernel of that module, after
  those of the kernel modules it imports kernels from: a kernel calling a kernel then finds a
  numba dispatcher, not the Python function;
* without numba, or under ``NUMBA_DISABLE_JIT=1``, the function is returned unchanged and runs
  interpreted: the same operations in the same order, so the same numbers to the last bit.

Where interpreted scalar loops would be slower than the NumPy code they replace, the callers
choose the NumPy code unless :data:`COMPILED`.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal

COMPILED = os.environ.get("NUMBA_DISABLE_JIT", "0") in ("", "0") and (
    importlib.util.find_spec("numba") is not None
)
"""Whether :func:`jit` compiles (numba installed, ``NUMBA_DISABLE_JIT`` unset or 0)."""

_PENDING: dict[str, list[Callable[..., Any]]] = {}
"""The kernels not compiled yet, by module name."""
_INLINE: set[Callable[..., Any]] = set()
"""The kernels marked ``@jit(inline=True)``."""


def jit(function: Callable[..., Any] | None = None, *, inline: bool = False) -> Any:
    """``function`` compiled by numba on its first call (module docstring), or unchanged.

    ``@jit(inline=True)`` marks a small helper that kernels call once per sample or row:
    numba then inlines its code into every kernel that calls it (``inline="always"``)
    instead of calling it, which saves the call and the reference counting of every array
    passed (on ``self_motion``'s samples, a third of the kernel's time); the operations,
    and so the numbers, are the same.
    """
    if function is None:
        return lambda f: jit(f, inline=inline)
    if not COMPILED:
        return function
    module_name = function.__module__
    _PENDING.setdefault(module_name, []).append(function)
    if inline:
        _INLINE.add(function)
    name = function.__name__
    target: list[Callable[..., Any]] = []

    def call(*args: Any) -> Any:
        if not target:
            compile_module(module_name)
            target.append(getattr(sys.modules[module_name], name))
        return target[0](*args)

    call.__name__ = name
    call.__qualname__ = function.__qualname__
    call.__doc__ = function.__doc__
    call.__module__ = module_name
    call.py_func = function  # type: ignore[attr-defined]
    call.deferred_module = module_name  # type: ignore[attr-defined]
    return call


def compile_module(module_name: str) -> None:
    """Compile every pending kernel of ``module_name`` (and first of the kernel modules whose
    kernels it imported by name), replacing each module attribute by its numba dispatcher."""
    functions = _PENDING.pop(module_name, None)
    if functions is None:
        return
    import numba

    module = sys.modules[module_name]
    for key, value in list(vars(module).items()):
        source = getattr(value, "deferred_module", None)
        if source is not None and source != module_name:
            compile_module(source)
            setattr(module, key, getattr(sys.modules[source], value.__name__))
    for function in functions:
        inline: Literal["always", "never"] = "always" if function in _INLINE else "never"
        setattr(module, function.__name__, numba.njit(cache=True, inline=inline)(function))


def compile_all() -> None:
    """Compile every pending kernel (before numba's ahead-of-time compiler reads them)."""
    for module_name in list(_PENDING):
        compile_module(module_name)


def compile_now(function: Callable[..., Any]) -> Callable[..., Any]:
    """``numba.njit(cache=True)(function)`` at once (call only where :data:`COMPILED`)."""
    import numba

    return numba.njit(cache=True)(function)


def compile_in_namespace(
    namespace: dict[str, Any], helpers: Sequence[str], kernels: Mapping[str, str]
) -> dict[str, Any]:
    """For modules whose kernels are chosen at run time against a NumPy path: the ``helpers``
    of ``namespace`` (a kernel module's ``vars``) replaced in place by their
    :func:`compile_now` dispatchers, since a kernel calls whatever these names hold when it
    compiles, then the kernels ``{key: function name}`` compiled; call only where
    :data:`COMPILED`."""
    for name in helpers:
        namespace[name] = compile_now(namespace[name])
    return {key: compile_now(namespace[name]) for key, name in kernels.items()}


def interpreted(kernel: Callable[..., Any]) -> Callable[..., Any]:
    """The plain Python function of a :func:`jit` kernel, which never compiles (for callers
    on Python floats, where a compiled call would cost more than the loop, or import numba
    where nothing else needs it). Only for kernels that call no other kernel."""
    return getattr(kernel, "py_func", kernel)
