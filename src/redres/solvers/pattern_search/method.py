"""Registers ``pattern_search``: the paper's GPS per pose, through the sequential strategy."""

from __future__ import annotations

from redres.extras import FAST
from redres.methods.registry import Method, register, sequential_method
from redres.solvers.pattern_search import PatternSearchOptions, PatternSearchStepSolver

register(
    Method(
        "pattern_search",
        PatternSearchOptions,
        sequential_method(
            "pattern_search", lambda problem, options, rng: PatternSearchStepSolver(options, rng)
        ),
        "generalized pattern search per pose with an augmented Lagrangian (the paper's method)",
        kinds=frozenset({"planar", "urdf"}),
        extras=(FAST,),
    )
)
