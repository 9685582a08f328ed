"""Small scenario texts for tests."""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
import pytest

from redres.scenario.file import builtin_text


@functools.cache
def numpy_trig_is_libm() -> bool:
    """Whether NumPy's cos, sin, arccos and arctan2 give libm's bits here, on seeded random
    arguments (they do unless NumPy dispatches them to AVX-512 code): only then do the compiled
    kernels, which call libm, give the NumPy paths' bits."""
    rng = np.random.default_rng(0)
    x, c, y = rng.uniform(-20, 20, 4000), rng.uniform(-1, 1, 4000), rng.uniform(-3, 3, 4000)
    return (
        np.cos(x).tolist() == [math.cos(v) for v in x]
        and np.sin(x).tolist() == [math.sin(v) for v in x]
        and np.arccos(c).tolist() == [math.acos(v) for v in c]
        and np.arctan2(y, c).tolist() == [math.atan2(a, b) for a, b in zip(y, c, strict=True)]
    )


needs_libm_trig = pytest.mark.skipif(
    not numpy_trig_is_libm(), reason="NumPy's SIMD trig differs from libm's in the last bit here"
)
"""For tests that hold a compiled kernel to the NumPy path's bits."""


def paper_text(steps: int = 120, options: str = "", extra: str = "") -> str:
    """The paper-circle scenario with fewer poses and optional solver options."""
    text = builtin_text("paper-circle").replace("steps = 120", f"steps = {steps}")
    if options:
        text += "\n[solver.options]\n" + options + "\n"
    return text + extra


def brute_force_path(start, layers, feasible, cost, allowed=None) -> float:  # type: ignore[no-untyped-def]
    """The least total over every sequence of one feasible state per layer: the oracle of the
    shortest path (layers ``(S_i, n)`` of any sizes, ``cost(q_to, q_from)``, and
    ``allowed(i, u, t)``: whether state t of layer i may follow state u of layer i - 1)."""
    best = float("inf")
    choices = [[t for t in range(len(f)) if f[t]] for f in feasible]
    for seq in itertools.product(*choices):
        total, previous = 0.0, start
        for i, t in enumerate(seq):
            if allowed is not None and i > 0 and not allowed(i, seq[i - 1], t):
                total = float("inf")
                break
            total += float(cost(layers[i][t], previous))
            previous = layers[i][t]
        best = min(best, total)
    return best
