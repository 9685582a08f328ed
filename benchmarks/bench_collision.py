"""Clearance of the UR5 on its own collision geometry (issue 15): one configuration, a batch.

Plain Python (no pytest): prints the machine, then medians over repeated calls of

* ``clearances(q)`` of one configuration (a fresh q each call, so no memo helps) and
  ``clearance_jacobian(q)``;
* ``clearances(Q)`` of a batch of 1,000 configurations;

for the ``ur5-cell`` geometry cut to 3 obstacles (table, fixture mesh, wall) with its
self-collision pairs, meshes as convex hulls (``mesh_as = "convex_hull"``, the default) and as
exact triangles (``mesh_as = "mesh"``), with the broad phase as shipped and without it
(``broad_phase_margin = 100`` m: every pair exact). Also pinocchio's ``computeDistances`` on
all pairs (C++ loop, no Python per pair) as the floor of what the geometry costs.

    python benchmarks/bench_collision.py [--repeats 2000] [--batch 1000]

Targets (issue 15): one configuration (hulls) <= 20 us median, a batch of 1,000 <= 15 ms.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from importlib import resources  # noqa: E402

import numpy as np  # noqa: E402

from redres.scenario_file import parse_scenario  # noqa: E402
from redres.spatial.problem import SpatialProblem, build_spatial_problem  # noqa: E402

FLOOR = """[[obstacles]]
kind = "halfspace"
name = "floor"
normal = [0.0, 0.0, 1.0]
offset = -0.005                            # points below z = -5 mm are inside

"""


def machine() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            cpu = next(line.split(":", 1)[1].strip() for line in info if "model name" in line)
    except (OSError, StopIteration):
        cpu = "unknown CPU"
    return f"{cpu}, {os.cpu_count()} cores (shared), one thread"


def problem(mesh_as: str, margin: float | None) -> SpatialProblem:
    text = (resources.files("redres") / "scenarios" / "ur5-cell.toml").read_text()
    assert FLOOR in text
    text = text.replace(FLOOR, "").replace('ignore_pairs = [["base_link", "floor"]]', "")
    text = text.replace('mesh_as = "convex_hull"', f'mesh_as = "{mesh_as}"')
    if margin is not None:
        text = text.replace("[clearance]\n", f"[clearance]\nbroad_phase_margin = {margin}\n")
    return build_spatial_problem(parse_scenario(text, source="<bench ur5 3 obstacles>"))


def median_us(call, inputs) -> float:
    times = []
    for x in inputs:
        start = time.perf_counter()
        call(x)
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000)
    parser.add_argument("--batch", type=int, default=1000)
    args = parser.parse_args()
    print(machine())
    rng = np.random.default_rng(0)
    for mesh_as in ("convex_hull", "mesh"):
        for margin, label in ((None, "broad phase"), (100.0, "every pair exact")):
            p = problem(mesh_as, margin)
            q0 = np.asarray(p.initial_joints)
            qs = q0 + rng.uniform(-0.5, 0.5, (args.repeats, q0.size))
            batch = q0 + rng.uniform(-0.5, 0.5, (args.batch, q0.size))
            collision = p.collision
            assert collision is not None
            pairs = collision.n_pairs
            repeats = args.repeats if mesh_as == "convex_hull" else max(args.repeats // 10, 20)
            one = median_us(p.clearances, qs[:repeats])
            jac = median_us(p.clearance_jacobian, qs[repeats // 2 : repeats])
            batches = [batch + 1e-9 * k for k in range(5 if mesh_as == "convex_hull" else 1)]
            many = median_us(p.clearances, batches) / 1e3
            print(
                f"{mesh_as:11s} {label:17s} {pairs} pairs: one configuration {one:7.1f} us, "
                f"with Jacobian {jac:7.1f} us, batch of {args.batch} {many:8.2f} ms"
            )
        floor = median_us(collision.all_distances, qs[:repeats])
        print(f"{mesh_as:11s} pinocchio computeDistances, all {pairs} pairs: {floor:7.1f} us")


if __name__ == "__main__":
    main()
