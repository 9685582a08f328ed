"""Time of ``self_motion`` and ``dynamic_programming`` on ``paper-circle``, one core.

Plain Python (no pytest, no asserts): prints the machine and its load, then for each method
the median and range of the wall time of warm whole runs through ``redres.resolve`` (problem
built once, one run before the timed ones), the median CPU time (``time.process_time``: what
a shared machine's load inflates least), the total joint motion and the success flag.
``dynamic_programming`` is timed without its lower bound's branch-and-bound
(``bound_work_per_pose = 0``: the tool-displacement bound only, milliseconds), with and without
its half-resolution convergence check, then as shipped (with the bound) ``--bound-repeats``
times: the difference of the medians is the bound's own time.

    python benchmarks/bench_self_motion.py [--repeats 7] [--bound-repeats 1]

Targets: self_motion <= 20 ms CPU warm, dynamic_programming without the bound <= 1 s.
"""

from __future__ import annotations

import os

# One core: keep BLAS from spreading the few linear solves over threads (set before numpy).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402

import redres  # noqa: E402


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            cpu = next(line.split(":", 1)[1].strip() for line in info if "model name" in line)
    except (OSError, StopIteration):
        pass
    return (
        f"{cpu}, {os.cpu_count()} logical cores, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}"
    )


def bench(
    problem: redres.Problem, method: str, options: dict[str, Any], repeats: int
) -> tuple[str, float]:
    """The line of one method and options, and its median CPU time [s]."""
    times, cpu, totals, ok = [], [], set(), True
    redres.resolve(problem, method, options)  # warm-up: imports, caches
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = redres.resolve(problem, method, options)
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
        totals.add(round(result.total_displacement_l1, 9))
        ok &= result.success
    label = method + (f" {options}" if options else "")
    return (
        f"{label:75s} median {statistics.median(times) * 1e3:8.1f} ms "
        f"(min {min(times) * 1e3:7.1f}, max {max(times) * 1e3:7.1f}, {repeats} runs), "
        f"CPU median {statistics.median(cpu) * 1e3:8.1f} ms  "
        f"total {', '.join(f'{t:.6f}' for t in sorted(totals))} rad  success {ok}"
    ), statistics.median(cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--bound-repeats", type=int, default=1)
    args = parser.parse_args()
    print("machine:", machine())
    print("load average:", ", ".join(f"{v:.2f}" for v in os.getloadavg()))
    problem = redres.build_problem(redres.load_scenario("paper-circle"))
    print(bench(problem, "self_motion", {}, args.repeats)[0])
    no_bound = {"bound_work_per_pose": 0.0}
    line, method_cpu = bench(problem, "dynamic_programming", no_bound, args.repeats)
    print(line)
    print(
        bench(problem, "dynamic_programming", {**no_bound, "check_halved": False}, args.repeats)[0]
    )
    line, shipped_cpu = bench(problem, "dynamic_programming", {}, args.bound_repeats)
    print(line)
    print(f"the lower bound's branch-and-bound: {shipped_cpu - method_cpu:.2f} s CPU (difference)")


if __name__ == "__main__":
    main()
