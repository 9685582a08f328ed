"""CPU time and gap of the proven lower bound (``redres.bounds``) on the built-in scenarios.

Plain Python (no pytest, no asserts). For ``paper-circle`` it runs ``dynamic_programming``
once without the bound (its totals are the gaps' references, and its CPU time the ratio's),
then the bound's two branch-and-bounds with the default work budget: the bound, the gap, the
rounds and the CPU time (``time.process_time``, which a machine shared with other jobs
inflates less than wall time). For every built-in scenario it prints the displacement bound
(single steps and windows), with its gap to the global method's URDF totals.

    python benchmarks/bench_lower_bound.py [--work-per-pose 5e6] [--steps 120 240 480 1200]

``--steps`` runs paper-circle with that many poses (3° each: 240 is two turns, 480 four),
which shows how the bound's time and gap grow with the path's length.

Targets: paper-circle's tolerance bound within 3 % of the global method's total, in at most
10 × its time, at every length.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import redres
from redres.bounds import lower_bound_info
from redres.bounds.displacement import displacement_bound, planar_track, spatial_track
from redres.core.kinds import kind_of
from redres.scenario.file import builtin_text, load_scenario, parse_scenario
from redres.scenario.model import Scenario
from redres.solvers.self_motion.options import BOUND_WORK_PER_POSE

PUBLISHED = {"panda-circle": 2.0920, "ur5-seam": 3.1288}
"""The global method's totals [rad] on the URDF scenarios (docs/lower-bound.md)."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work-per-pose", type=float, default=BOUND_WORK_PER_POSE)
    parser.add_argument("--steps", type=int, nargs="+", default=[120])
    args = parser.parse_args()
    for steps in args.steps:
        text = builtin_text("paper-circle").replace("steps = 120", f"steps = {steps}")
        _paper_circle(parse_scenario(text), args.work_per_pose)
    _displacement()


def _paper_circle(scenario: Scenario, work_per_pose: float) -> None:
    """The bound's CPU time and gaps on paper-circle with the poses of ``scenario``."""
    problem = kind_of(scenario).build_problem(scenario)
    clock = time.process_time()
    result = redres.resolve(problem, "dynamic_programming", {"bound_work_per_pose": 0.0})
    solve = time.process_time() - clock
    total = float(np.sum(np.abs(np.diff(result.trajectory, axis=0))))
    exact = result.info.get("exact_tracking_total")
    print(
        f"paper-circle, {problem.n_poses} poses, dynamic_programming: {total:.4f} rad,"
        f" {solve:.1f} s CPU (no bound)"
    )
    clock = time.process_time()
    work = work_per_pose * problem.n_poses
    info = lower_bound_info(problem, total, 0.01, float("inf"), exact, work=work)
    spent = time.process_time() - clock
    for key in ("exact_tracking", "branch_and_bound"):
        block = info[key]
        print(
            f"  {key:17s} bound {block['lower_bound_l1']:.4f} of {block['upper_bound_l1']:.4f}"
            f" rad, gap {100 * block['gap']:.2f} %, {block['layers']} layers,"
            f" {block['rounds']} rounds, {block['stopped']}"
        )
    print(
        f"  reported {info['lower_bound_l1']:.4f} rad, gap {100 * info['gap']:.2f} %"
        f" (displacement bound {info['displacement_bound_l1']:.4f});"
        f" bound CPU {spent:.1f} s = {spent / solve:.1f} x the method's"
    )


def _displacement() -> None:
    """The displacement bound of every built-in scenario, single steps and windows."""
    for name in ("paper-circle", "planar7-circle", "panda-circle", "ur5-seam", "ur5-cell"):
        scenario = load_scenario(name)
        problem = kind_of(scenario).build_problem(scenario)
        track = planar_track(problem) if problem.kind == "planar" else spatial_track(problem)
        steps = float(np.sum(track.pairs(1)))
        windows = displacement_bound(problem)
        line = f"{name:15s} displacement: steps {steps:.4f}, windows {windows:.4f} rad"
        if name in PUBLISHED:
            line += f" (gap {100 * (1 - windows / PUBLISHED[name]):.1f} % of {PUBLISHED[name]})"
        print(line)


if __name__ == "__main__":
    main()
