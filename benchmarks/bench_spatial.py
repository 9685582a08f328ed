"""Spatial benchmark: per-pose time of each spatial method on ``panda-circle``, and FK speed.

Plain Python (no pytest); prints medians and the machine. Per-pose time is the wall time of
a whole run divided by its poses (the sampled DP solves all poses together), median over
``--repeats`` runs.

    python benchmarks/bench_spatial.py [--repeats 5] [--skip-pattern-search]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

import redres
from redres.spatial.problem import build_spatial_problem


def machine() -> str:
    return (
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"numpy {np.__version__}, {platform.platform()}"
    )


def per_pose_ms(problem: redres.Problem, method: str, repeats: int) -> tuple[float, bool]:
    times, ok = [], True
    for _ in range(repeats):
        start = time.perf_counter()
        result = redres.resolve(problem, method)
        times.append((time.perf_counter() - start) / problem.n_poses * 1e3)
        ok &= result.success
    return statistics.median(times), ok


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--skip-pattern-search", action="store_true")
    args = parser.parse_args()
    print("machine:", machine())
    scenario = redres.load_scenario("panda-circle")
    problem = build_spatial_problem(scenario)
    chain = problem.spatial_chain
    rng = np.random.default_rng(0)
    for batch in (1, 14, 181, 1000):
        q = rng.uniform(chain.limits[:, 0], chain.limits[:, 1], (batch, chain.n_joints))
        runs = []
        for _ in range(20):
            start = time.perf_counter()
            chain.frames(q)
            runs.append((time.perf_counter() - start) * 1e6)
        print(f"FK (all frames), batch {batch:5d}: median {statistics.median(runs):9.1f} us")
    methods = ["sampled_dynamic_programming"]
    if not args.skip_pattern_search:
        methods.append("pattern_search")
    medians = {}
    for method in methods:
        repeats = args.repeats if method != "pattern_search" else 1
        medians[method], ok = per_pose_ms(problem, method, repeats)
        print(
            f"{method:28s} median per-pose time {medians[method]:9.2f} ms "
            f"({repeats} run(s), all poses met: {ok})"
        )
    fastest = min(medians, key=medians.__getitem__)
    print(f"fastest: {fastest}, {medians[fastest]:.2f} ms per pose (target <= 5 ms)")


if __name__ == "__main__":
    main()
