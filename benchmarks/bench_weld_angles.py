"""A welder's two angles against a 3° cone: totals, verifier angles and CPU time per method.

Plain Python (no pytest). For each seam (``benchmarks/data/ur5-torch-seam.toml``, a line, and
the built-in ``ur5-seam``, a circle; both with a free torch axis) and each method, runs the
seam with ``travel_angle_deg = 10, work_angle_deg = 3`` and with ``orientation_deg = 3``
(``orientation_deg = 0.5`` replaced) through ``run_scenario`` and prints Σ|Δq| [rad], the
verifier's verdict and largest travel and work angles [deg], and the CPU time of the run
(``time.process_time``: the process's own, whatever else runs on the machine).

    python benchmarks/bench_weld_angles.py [--methods slsqp,dynamic_programming]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from run import machine  # benchmarks/ is the script's folder

LINE = Path(__file__).resolve().parent / "data" / "ur5-torch-seam.toml"
BOX = "travel_angle_deg = 10.0\nwork_angle_deg = 3.0"


def _seams() -> list[tuple[str, str, Path | None]]:
    from redres.scenario.file import builtin_text

    return [
        ("ur5-torch-seam (line)", LINE.read_text(), LINE.parent),
        ("ur5-seam (circle)", builtin_text("ur5-seam"), None),
    ]


def _degrees(value: float | None) -> str:
    return "-" if value is None else f"{math.degrees(value):.3f}"


def main() -> None:
    from redres.runner import run_scenario
    from redres.scenario.file import parse_scenario

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", default="slsqp,dynamic_programming")
    args = parser.parse_args()
    print(machine())
    print("seam | method | tolerance | total [rad] | verified | travel / work [deg] | CPU [s]")
    for name, text, folder in _seams():
        cone = "orientation_deg = 0.5"
        start = text.index(cone)
        end = text.index("\n", start)
        for method in args.methods.split(","):
            for label, tolerance in (("box 10x3", BOX), ("cone 3", "orientation_deg = 3.0")):
                edited = text[:start] + tolerance + text[end:]
                scenario = parse_scenario(edited, source=name, base_dir=folder)
                begin = time.process_time()
                run = run_scenario(scenario, method)
                cpu = time.process_time() - begin
                check = run.verification
                angles = f"{_degrees(check.max_travel_angle_rad)} / "
                angles += _degrees(check.max_work_angle_rad)
                total = run.result.total_displacement_l1
                print(
                    f"{name} | {method} | {label} | {total:.4f} | {check.ok} | {angles} | {cpu:.1f}"
                )


if __name__ == "__main__":
    main()
