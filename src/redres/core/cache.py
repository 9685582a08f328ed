"""The user's cache folder: what redres keeps between runs to save time (never results).

``$REDRES_CACHE_DIR``, else ``$XDG_CACHE_HOME/redres``, else ``~/.cache/redres``;
``REDRES_CACHE_DIR=off`` (or ``0``, ``none``, empty) turns every disk cache off. What is kept
there (solved starts, compiled kernels) is only ever a shortcut: a run without it computes the
same thing.
"""

from __future__ import annotations

import os
from pathlib import Path

CACHE_ENV = "REDRES_CACHE_DIR"
_OFF = ("", "off", "0", "none")


def user_cache_dir() -> Path | None:
    """The cache folder of the module docstring, ``None`` when turned off."""
    value = os.environ.get(CACHE_ENV)
    if value is not None:
        return None if value.strip().lower() in _OFF else Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "redres"
