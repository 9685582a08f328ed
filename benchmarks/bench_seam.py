"""A real seam at the length of real seams: ``dynamic_programming`` and ``slsqp`` on a UR10.

Plain Python (no pytest, no asserts). ``benchmarks/data/ur10-hood-seam.toml`` (a UR10 of
example-robot-data with its collision meshes as hulls, self-collision, a tilted torch, a 0.5 m
straight seam under a fume hood of four boxes) is run at each pose count through
:func:`redres.runner.run_scenario` with a result folder (checkpoints, verification and files
included), each run in its own process so that its peak resident memory is its own. Printed
per run: wall and CPU time of ``run_scenario`` [s], the process's peak RSS [MB], the total
joint motion Σ‖Δq‖₁ [rad], and whether the verifier accepted a complete path.

    python benchmarks/bench_seam.py [--poses 51,301,3001] [--methods dynamic_programming,slsqp]
        [--repeats 1] [--set key=value ...]

Targets (2-core AMD EPYC): dynamic_programming ≤ 10 s wall at 301 poses, ≤ 60 s at 3,001,
verified; peak RSS < 1 GB at 10,000 poses.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import re  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import sysconfig  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

SCENARIO = Path(__file__).parent / "data" / "ur10-hood-seam.toml"
PREFIX = "/work/venv/lib/python3.11/site-packages/cmeel.prefix/share"
"""The example-robot-data folder the scenario file names (the machine it was written on)."""


def installed_share() -> str:
    """The folder holding ``example-robot-data/`` of the installed ``example-robot-data``."""
    share = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share"
    if not (share / "example-robot-data").is_dir():
        sys.exit(f"example-robot-data not found in {share}: pip install example-robot-data")
    return str(share)


def scenario_text(poses: int) -> str:
    """The scenario file with ``steps`` for ``poses`` poses (``include_start``: steps + 1) and
    this machine's example-robot-data folder."""
    text = SCENARIO.read_text(encoding="utf-8").replace(PREFIX, installed_share())
    text, count = re.subn(r"(?m)^steps = \d+", f"steps = {poses - 1}", text)
    assert count == 1, "the scenario's [path] steps line moved"
    return text


def one_run(method: str, poses: int, folder: str, overrides: list[str]) -> dict[str, object]:
    """Run once here; the figures :func:`main` prints."""
    from redres.runner import run_scenario
    from redres.scenario.file import parse_scenario

    scenario = parse_scenario(scenario_text(poses), source=str(SCENARIO), base_dir=SCENARIO.parent)
    options: dict[str, object] = {}
    for item in overrides:
        key, value = item.split("=", 1)
        options[key] = json.loads(value)
    wall, cpu = time.perf_counter(), time.process_time()
    run = run_scenario(scenario, method, options or None, out_dir=folder)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    result = run.result
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "total_rad": result.total_displacement_l1,
        "solved": f"{result.solved_poses}/{result.n_poses}",
        "verified": bool(result.success and run.verification.ok),
        "message": result.message,
        "times_s": result.info.get("times_s", {}),
    }


def measured(method: str, poses: int, folder: Path, overrides: list[str]) -> dict[str, object]:
    """:func:`one_run` in a child process, with its peak RSS [MB]."""
    command = [sys.executable, __file__, "--child", method, str(poses), str(folder)]
    command += [f"--set={item}" for item in overrides]
    child = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None
    out = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        return {"failed": f"exit {child.returncode}"}
    figures: dict[str, object] = json.loads(out.strip().splitlines()[-1])
    figures["peak_rss_mb"] = usage.ru_maxrss / 1024  # kB on Linux
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--poses", default="51,301,3001")
    parser.add_argument("--methods", default="dynamic_programming,slsqp")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--set", action="append", default=[], help="an option, key=json")
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        method, poses, folder = args.child
        print(json.dumps(one_run(method, int(poses), folder, args.set)))
        return
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start")
    with tempfile.TemporaryDirectory() as tmp:
        for method in args.methods.split(","):
            for poses in (int(p) for p in args.poses.split(",")):
                runs = [
                    measured(method, poses, Path(tmp) / f"{method}-{poses}-{k}", args.set)
                    for k in range(args.repeats)
                ]
                good = [r for r in runs if "failed" not in r]
                if not good:
                    print(f"{method:20s} {poses:6d} poses: {runs[0]['failed']}")
                    continue
                wall = statistics.median(float(r["wall_s"]) for r in good)  # type: ignore[arg-type]
                cpu = statistics.median(float(r["cpu_s"]) for r in good)  # type: ignore[arg-type]
                rss = max(float(r["peak_rss_mb"]) for r in good)  # type: ignore[arg-type]
                last = good[-1]
                verdict = "verified" if last["verified"] else f"NOT verified: {last['message']}"
                print(
                    f"{method:20s} {poses:6d} poses: wall {wall:8.2f} s, CPU {cpu:8.2f} s, "
                    f"peak RSS {rss:7.1f} MB, total {float(last['total_rad']):.4f} rad "  # type: ignore[arg-type]
                    f"({last['solved']} poses, {verdict}; median of {len(good)}); "
                    f"load {os.getloadavg()[0]:.2f}"
                )
                if last["times_s"]:
                    phases = ", ".join(f"{k} {v:.2f}" for k, v in last["times_s"].items())  # type: ignore[union-attr]
                    print(f"{'':20s} phases [s wall]: {phases}")


if __name__ == "__main__":
    main()
