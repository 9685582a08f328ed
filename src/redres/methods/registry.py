"""The front door: :func:`resolve` runs a named method on a problem.

Like ``scipy.optimize.minimize(method=...)``: each method has a name, an options dataclass and
a runner. An unknown method or option is an error listing the valid names.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from redres.core.kinds import kind_label
from redres.core.plan import OptionsSource, RunPlan
from redres.core.problem import Problem
from redres.core.result import Result
from redres.errors import MissingExtraError, UnknownNameError, UnsupportedRobotError
from redres.extras import Extra
from redres.methods.options import build_options
from redres.methods.sequential import StepSolver, solve_sequential


@dataclass(frozen=True)
class RunSettings:
    """Settings every method shares.

    Attributes:
        seed: seed of the ``numpy.random.Generator`` handed to the method.
        keep_going: carry on past a pose that cannot be met.
        on_step: called with the partial result after each pose (sequential methods).
        use_box: impose the per-step box: the run plan's ``imposes_step_box``, which the
            method's :data:`StepBoxRule` decided from its options.
    """

    seed: int = 0
    keep_going: bool = False
    on_step: Callable[[Result], None] | None = None
    use_box: bool = True


Runner = Callable[[Any, Any, RunSettings], Result]
"""A method's entry point ``(problem, options, settings)``."""


StepBoxRule = Callable[[Any], bool]
"""Whether a method imposes the per-step box, given its options."""


def always(options: Any) -> bool:
    """The method always imposes the per-step box (the search box of every step)."""
    return True


def never(options: Any) -> bool:
    """The method never imposes the per-step box."""
    return False


def when_asked(options: Any) -> bool:
    """The method imposes the per-step box when its ``use_step_box`` option is set."""
    return bool(options.use_step_box)


@dataclass(frozen=True)
class Method:
    """A registered method: its options type, how to run it, and what it takes.

    Attributes:
        name: the method's name (``resolve(..., method=name)``).
        options_type: the options dataclass.
        run: the solver entry point ``(problem, options, settings)``; it is only handed
            problems of the kinds it declares, so it may type them as that kind's problem.
        summary: one line for ``redres methods``.
        kinds: the robot kinds it solves (:mod:`redres.core.kinds`); others are refused up front.
        extras: the optional dependencies it uses (required or only faster with them).
        step_box: whether it imposes the per-step box for given options (:func:`always`,
            :func:`never`, :func:`when_asked`); the verifier checks the box exactly then.
        kind_runs: an entry point per kind where a kind needs its own (the same method name,
            the same meaning, other mathematics: ``self_motion`` on a URDF arm).
        ahead_of_time: builds (once, cached) what the method compiles ahead of time, called
            before a run's solve (:mod:`redres.methods.kernel_load`); ``None``: nothing to build.
    """

    name: str
    options_type: type
    run: Runner
    summary: str
    kinds: frozenset[str] = frozenset({"planar"})
    extras: tuple[Extra, ...] = ()
    step_box: StepBoxRule = always
    kind_runs: Mapping[str, Runner] = field(default_factory=dict)
    ahead_of_time: Callable[[], object] | None = None

    def runner_for(self, kind: str) -> Runner:
        """The entry point for problems of ``kind``: its own where the method registered one
        (``kind_runs``), else ``run``."""
        return self.kind_runs.get(kind, self.run)

    def imposes_step_box(self, options: Any) -> bool:
        """Whether a run with ``options`` (the options dataclass) imposes the per-step box."""
        return bool(self.step_box(options))

    @property
    def default_imposes_step_box(self) -> bool:
        """Whether a run with the default options imposes the per-step box."""
        return self.imposes_step_box(self.options_type())

    def takes(self, kind: str) -> bool:
        """Whether the method solves robots of ``kind``."""
        return kind in self.kinds


def sequential_method(
    name: str, make_solver: Callable[[Any, Any, np.random.Generator], StepSolver]
) -> Runner:
    """The runner of a per-pose method: the step solver ``make_solver(problem, options, rng)``
    pose after pose (:func:`~redres.methods.sequential.solve_sequential`), with the run's seed
    (``rng = numpy.random.default_rng(seed)``), keep-going, callback and step box."""

    def run(problem: Any, options: Any, settings: RunSettings) -> Result:
        solver = make_solver(problem, options, np.random.default_rng(settings.seed))
        return solve_sequential(
            problem,
            solver,
            name,
            keep_going=settings.keep_going,
            use_box=settings.use_box,
            on_step=settings.on_step,
        )

    return run


METHODS: dict[str, Method] = {}


def register(method: Method) -> None:
    """Add a method to the registry (used by the solver modules)."""
    METHODS[method.name] = method


def method_names() -> list[str]:
    return sorted(METHODS)


def method_extras(name: str) -> tuple[Extra, ...]:
    """The optional dependencies of method ``name`` (empty: the core ones suffice)."""
    return get_method(name).extras


def methods_for(kind: str) -> list[str]:
    """The names of the methods that solve robots of ``kind``, sorted."""
    return [name for name in method_names() if METHODS[name].takes(kind)]


def check_method_kind(name: str, kind: str) -> None:
    """Refuse, before any work, a method that cannot solve robots of ``kind``."""
    if not get_method(name).takes(kind):
        raise UnsupportedRobotError(
            f"method {name!r} cannot handle a {kind_label(kind)} arm; use one of: "
            + ", ".join(methods_for(kind))
        )


def require_extras(name: str) -> None:
    """Fail, before any work, when method ``name`` needs an extra that is not installed."""
    for extra in method_extras(name):
        if extra.required and not extra.installed:
            raise MissingExtraError(extra.package, extra.name, f"the {name} method")


def get_method(name: str) -> Method:
    if name not in METHODS:
        raise UnknownNameError("method", name, METHODS)
    return METHODS[name]


def make_options(method: str, options: Mapping[str, Any] | None = None) -> Any:
    """The options dataclass of ``method`` built from ``options`` (validated)."""
    spec = get_method(method)
    return build_options(spec.options_type, options or {}, method)


def plan_run(
    method: str,
    options: Mapping[str, Any] | Any | None = None,
    *,
    file_method: str | None = None,
    file_options: Mapping[str, Any] | None = None,
    seed: int = 0,
    keep_going: bool = False,
) -> RunPlan:
    """Decide a run's settings once (:class:`~redres.core.plan.RunPlan`).

    Args:
        method: one of :func:`method_names`.
        options: the caller's options (by name, or the options dataclass); they replace the
            file's. ``None``: the file's ``[solver.options]`` when ``method`` is the file's
            own method, else the method's defaults.
        file_method, file_options: the scenario file's ``[solver]`` method and options.
        seed: seed for the method's random generator.
        keep_going: carry on past poses that cannot be met.
    """
    spec = get_method(method)
    if options is not None and not isinstance(options, Mapping | spec.options_type):
        raise TypeError(
            f"options must map option names to values (or be {spec.options_type.__name__}), "
            f"not {options!r}"
        )
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise TypeError(f"seed must be a non-negative integer, not {seed!r}")
    source: OptionsSource
    chosen: Any
    if options is not None:
        source, chosen = "given", options
    elif method == file_method and file_options:
        source, chosen = "file", file_options
    else:
        source, chosen = "defaults", {}
    opts: Any = build_options(spec.options_type, chosen, method)
    return RunPlan(
        method=method,
        options=opts,
        options_source=source,
        seed=seed,
        imposes_step_box=spec.imposes_step_box(opts),
        keep_going=keep_going,
    )


def resolve(
    problem: Problem,
    method: str = "pattern_search",
    options: Mapping[str, Any] | None = None,
    *,
    seed: int = 0,
    keep_going: bool = False,
    on_step: Callable[[Result], None] | None = None,
    plan: RunPlan | None = None,
) -> Result:
    """Resolve the redundancy of ``problem`` with ``method``.

    Args:
        problem: the whole-path problem (see :func:`redres.build_problem`).
        method: one of :func:`method_names`.
        options: method options by name (see each method's options dataclass).
        seed: seed for the method's random generator.
        keep_going: carry on past poses that cannot be met.
        on_step: callback with the partial result after each pose.
        plan: the run's settings decided beforehand (:func:`plan_run`); it replaces
            ``method``, ``options``, ``seed`` and ``keep_going``.

    Returns:
        The result, carrying its :class:`~redres.core.plan.RunPlan` (``result.plan``).
    """
    if plan is None:
        plan = plan_run(method, options, seed=seed, keep_going=keep_going)
    spec = get_method(plan.method)
    if not isinstance(problem, Problem):
        raise TypeError(
            f"resolve takes a Problem (redres.build_problem(scenario)), not "
            f"{type(problem).__name__}; redres.run_scenario(scenario) runs a scenario as a whole"
        )
    check_method_kind(plan.method, problem.kind)
    settings = RunSettings(plan.seed, plan.keep_going, on_step, plan.imposes_step_box)
    result = spec.runner_for(problem.kind)(problem, plan.options, settings)
    return dataclasses.replace(result, plan=plan)


# Each module registers its methods when imported; they import this module, so they are loaded
# last, once Method and register exist.
METHOD_MODULES = [
    "redres.solvers.pattern_search.method",
    "redres.solvers.pattern_search.reduced",
    "redres.solvers.baselines.gradient_projection",
    "redres.solvers.baselines.extended_jacobian",
    "redres.solvers.baselines.slsqp",
    "redres.solvers.baselines.genetic",
    "redres.solvers.global_path.sampled",
    "redres.solvers.self_motion.method",
]

for _module in METHOD_MODULES:
    importlib.import_module(_module)
