"""How one run is set up: the method registry and front door (:func:`resolve`), options,
the run plan, the sequential per-pose driver and its step records, kernel loading and
memory estimates.

The registry's public names are re-exported here (``redres.methods.resolve`` and
``redres.methods.method_extras`` as before).
"""

from redres.methods.registry import (
    METHOD_MODULES,
    METHODS,
    Method,
    RunSettings,
    always,
    check_method_kind,
    get_method,
    make_options,
    method_extras,
    method_names,
    methods_for,
    never,
    plan_run,
    register,
    require_extras,
    resolve,
    sequential_method,
    when_asked,
)

__all__ = [
    "METHODS",
    "METHOD_MODULES",
    "Method",
    "RunSettings",
    "always",
    "check_method_kind",
    "get_method",
    "make_options",
    "method_extras",
    "method_names",
    "methods_for",
    "never",
    "plan_run",
    "register",
    "require_extras",
    "resolve",
    "sequential_method",
    "when_asked",
]
