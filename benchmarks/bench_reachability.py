"""The reachability check before the solve against the run it guards, one core, CPU time.

Plain Python (no pytest, no asserts): for each built-in scenario,
:func:`redres.scenario.reachability.check_reachability` ``--repeats`` times after a warm-up
(the median and range of its CPU time), then one run of the file's method without the check
(:func:`redres.runner.run_scenario`, ``check_reachability=False``, no folder), and the check's
share of it; last, the check of a 1,000,000-pose planar circle (paper-circle's arm, closed
form). Times are ``time.process_time``: on a shared machine CPU time moves less than wall.

    python benchmarks/bench_reachability.py [--repeats 3] [--names panda-circle ur5-seam]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

from redres.runner import run_scenario  # noqa: E402
from redres.scenario.file import builtin_text, load_scenario, parse_scenario  # noqa: E402
from redres.scenario.reachability import check_reachability  # noqa: E402


def measure(name: str, repeats: int) -> None:
    scenario = load_scenario(name)
    check_reachability(scenario)  # warm-up: imports, the chain's cache
    times = sorted(check_reachability(scenario).cpu_time_s for _ in range(repeats))
    start = time.process_time()
    run = run_scenario(scenario, check_reachability=False)
    solve = time.process_time() - start
    median = statistics.median(times)
    print(
        f"{name} ({scenario.n_poses} poses): check median {median * 1e3:.1f} ms "
        f"({times[0] * 1e3:.1f}-{times[-1] * 1e3:.1f}); {scenario.solver.method} run "
        f"{solve:.2f} s ({run.result.status.value}); check {100 * median / solve:.2f} % of it"
    )


def long_circle() -> None:
    text = builtin_text("paper-circle").replace("steps = 120", "steps = 1000000")
    scenario = parse_scenario(text.replace("step_deg = 3.0", "step_deg = 0.00036"))
    reach = check_reachability(scenario)
    print(f"paper-circle's arm, 1,000,000 poses: check {reach.cpu_time_s:.2f} s, ok {reach.ok}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--names",
        nargs="+",
        default=["panda-circle", "ur5-seam", "paper-circle", "planar7-circle", "ur5-cell"],
    )
    args = parser.parse_args()
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    for name in args.names:
        measure(name, args.repeats)
    long_circle()


if __name__ == "__main__":
    main()
