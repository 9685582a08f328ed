"""Clearance of a UR5: capsule distances to scene shapes, and its own collision geometry.

Plain Python (no pytest): prints the machine, then

* the capsule path: capsule against box, cylinder, capsule, sphere, half-space and mesh (the
  fixture of ``benchmarks/data/ur5-torch-fixture.toml``, coal on its hull) with the witness
  point and gradient (``capsule_contact``), per pair, as a solver asks for them (the
  6 capsules of one configuration of ``benchmarks/data/ur5-torch-cell.toml``) and for 100,000
  capsules at once; the compiled kernels and the NumPy path;
* hull against box through coal: one signed distance with witness points of a link hull and
  the table of ``ur5-cell`` (pinocchio's ``computeDistance`` on that pair, placed);

then medians over repeated calls of

* ``clearances(q)`` of one configuration (a fresh q each call, so no memo helps) and
  ``clearance_jacobian(q)``;
* ``clearances(Q)`` of a batch of 1,000 configurations;

for the ``ur5-cell`` geometry cut to 3 obstacles (table, fixture mesh, wall) with its
self-collision pairs, meshes as convex hulls (``mesh_as = "convex_hull"``, the default) and as
exact triangles (``mesh_as = "mesh"``), with the broad phase as shipped and without it
(``broad_phase_margin = 100`` m: every pair exact). Also pinocchio's ``computeDistances`` on
all pairs (C++ loop, no Python per pair) as the floor of what the geometry costs.

    python benchmarks/bench_collision.py [--repeats 2000] [--batch 1000] [--self-motion]

``--self-motion`` instead times ``self_motion`` on a Panda with its own collision meshes
(example-robot-data's ``panda.urdf`` and SRDF, hulls and exact meshes, self-collision; the
``panda-circle`` path cut to 45 poses): CPU time a pose, and the part of it in EAIK's C++.

Targets: capsule-box and hull-box with witness points <= 5 us a pair; one configuration
(hulls) <= 20 us median, a batch of 1,000 <= 15 ms. The machine this runs on is shared: the
batch is also given in CPU time (``time.process_time``), which preemption does not inflate.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from importlib import resources  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from redres import resolve  # noqa: E402
from redres.scenario.file import load_scenario, parse_scenario  # noqa: E402
from redres.spatial.problem import SpatialProblem, build_spatial_problem  # noqa: E402
from redres.spatial.shapes import (  # noqa: E402
    CapsuleObstacle,
    CylinderObstacle,
    MeshObstacle,
    SphereObstacle,
    contact,
)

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


def cpu_ms(call, inputs) -> float:
    """Median CPU time [ms] of ``call(x)`` over inputs (the process's, so a loaded machine's
    preemption is left out)."""
    times = []
    for x in inputs:
        start = time.process_time()
        call(x)
        times.append(time.process_time() - start)
    return statistics.median(times) * 1e3


def capsule_path(repeats: int) -> None:
    """Per-pair cost of ``capsule_contact`` for each shape, compiled and NumPy."""
    here = os.path.dirname(os.path.abspath(__file__))
    scenario = load_scenario(os.path.join(here, "data", "ur5-torch-cell.toml"))
    cell = build_spatial_problem(scenario)
    fixture = load_scenario(os.path.join(here, "data", "ur5-torch-fixture.toml")).obstacles
    shapes = list(cell.obstacles) + [
        CylinderObstacle((0.3, 0.2, 0.3), 0.05, 0.4, (0.96, 0.2, 0.0, 0.2), "post"),
        CapsuleObstacle((0.3, -0.2, 0.1), (0.3, 0.2, 0.5), 0.04, "bar"),
        next(shape for shape in fixture if shape.kind == "mesh"),  # coal on its hull
    ]
    rng = np.random.default_rng(1)
    qs = cell.initial_joints + rng.uniform(-0.3, 0.3, (repeats, cell.n_joints))
    segments = [cell.capsule_segments(q) for q in qs]
    radii = np.asarray(cell.capsule_radii)
    k = radii.size
    big_a = rng.uniform(-1.0, 1.0, (100_000, 3))
    big_b = big_a + rng.normal(0.0, 0.2, big_a.shape)
    big_r = np.full(100_000, 0.05)
    for compiled in (True, False):
        contact.USE_COMPILED = compiled
        label = "compiled" if compiled and contact.kernels() is not None else "numpy"
        for shape in shapes:
            if isinstance(shape, SphereObstacle | MeshObstacle) and not compiled:
                continue  # closed form in NumPy, or coal, either way
            shape.capsule_contact(*segments[0], radii)  # compile or load the kernel

            def one(ab, shape=shape):
                return shape.capsule_contact(ab[0], ab[1], radii)

            per_pose = median_us(one, segments) / k
            many = big_r.size if shape.kind != "mesh" else 10_000  # coal: one call a capsule
            start = time.perf_counter()
            shape.capsule_contact(big_a[:many], big_b[:many], big_r[:many])
            batch = (time.perf_counter() - start) / many * 1e6
            print(
                f"capsule-{shape.kind:9s} {label:8s} with witness: {per_pose:6.2f} us a pair "
                f"({k} capsules a call), {batch:6.3f} us a pair in a batch of {many:,}"
            )
    contact.USE_COMPILED = True


def hull_box(repeats: int) -> None:
    """coal's signed distance with witness points, link hull against the table box."""
    p = problem("convex_hull", None)
    collision = p.collision
    assert collision is not None
    import pinocchio as pin

    table = [k for k, label in enumerate(collision.labels) if "'table'" in label]
    rng = np.random.default_rng(2)
    q0 = np.asarray(p.initial_joints)
    times = []
    for _ in range(repeats // 10):
        pin.updateGeometryPlacements(
            collision._model,
            collision._data,
            collision._geom,
            collision._gdata,
            collision.pin_configuration(q0 + rng.uniform(-0.3, 0.3, q0.size)),
        )
        start = time.perf_counter()
        for pair in table:
            result = pin.computeDistance(collision._geom, collision._gdata, pair)
            result.getNearestPoint1(), result.getNearestPoint2()
        times.append((time.perf_counter() - start) / len(table))
    print(
        f"hull-box coal, with witness points: {statistics.median(times) * 1e6:6.2f} us a pair "
        f"(median over {len(times)} configurations of the {len(table)} link-table pairs)"
    )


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
    parser.add_argument("--self-motion", action="store_true", help="self_motion on a Panda")
    args = parser.parse_args()
    print(machine())
    if args.self_motion:
        panda_self_motion()
        return
    capsule_path(args.repeats)
    hull_box(args.repeats)
    rng = np.random.default_rng(0)
    # Configurations near the path (slsqp's trajectory, +-0.05 rad), as a solver asks for
    # them, and wide ones (+-0.5 rad around the start: many collide, which costs coal EPA).
    path = resolve(problem("convex_hull", None), method="slsqp").trajectory
    for spread, where in ((0.05, "near the path"), (0.5, "wide, +-0.5 rad")):
        print(f"-- configurations {where}")
        sets = _configurations(rng, path, spread, args.repeats, args.batch)
        for mesh_as in ("convex_hull", "mesh"):
            _rows(mesh_as, sets, args.repeats, args.batch)


def _configurations(
    rng: np.random.Generator, path: np.ndarray, spread: float, repeats: int, batch: int
) -> tuple[np.ndarray, np.ndarray]:
    def draw(count: int) -> np.ndarray:
        rows = path[rng.integers(0, path.shape[0], count)]
        return rows + rng.uniform(-spread, spread, rows.shape)

    return draw(repeats), draw(batch)


def _rows(mesh_as: str, sets: tuple[np.ndarray, np.ndarray], repeats: int, size: int) -> None:
    qs, batch = sets
    count = repeats if mesh_as == "convex_hull" else max(repeats // 10, 20)
    for margin, label in ((None, "broad phase"), (100.0, "every pair exact")):
        p = problem(mesh_as, margin)
        collision = p.collision
        assert collision is not None
        one = median_us(p.clearances, qs[:count])
        jac = median_us(p.clearance_jacobian, qs[count // 2 : count])
        batches = [batch + 1e-9 * k for k in range(5 if mesh_as == "convex_hull" else 1)]
        many = median_us(p.clearances, batches) / 1e3
        many_cpu = cpu_ms(p.clearances, batches)
        print(
            f"{mesh_as:11s} {label:17s} {collision.n_pairs} pairs: one configuration "
            f"{one:7.1f} us, with Jacobian {jac:7.1f} us, batch of {size} {many:8.2f} ms "
            f"(CPU {many_cpu:8.2f} ms)"
        )
    floor = median_us(collision.all_distances, qs[:count])
    print(f"{mesh_as:11s} pinocchio computeDistances, all pairs, no read-back: {floor:7.1f} us")


def panda_text(mesh_as: str) -> str | None:
    """``panda-circle`` on example-robot-data's Panda with its collision meshes, 45 poses."""
    from importlib import metadata

    try:
        files = metadata.files("example-robot-data") or []
    except metadata.PackageNotFoundError:
        return None
    urdf = next((f for f in files if str(f).endswith("panda_description/urdf/panda.urdf")), None)
    if urdf is None:
        return None
    description = Path(str(urdf.locate())).parents[1]
    text = (resources.files("redres") / "scenarios" / "panda-circle.toml").read_text()
    robot = (
        f'file = "{description / "urdf" / "panda.urdf"}"\n'
        f'package_dirs = ["{description.parents[2]}"]\n'
        f'srdf = "{description / "srdf" / "panda.srdf"}"'
    )
    clearance = (
        'geometry = "collision"\nmin_distance = 0.05\nself_collision = true\n'
        f'self_min_distance = 0.01\nmesh_as = "{mesh_as}"'
    )
    start = text.index("min_distance = 0.05")
    end = text.index("\n", text.index("link_radii"))
    text = text[:start] + clearance + text[end:]
    text = text.replace('package = "redres:scenarios/robots/panda.urdf"', robot)
    return text.replace("steps = 72", "steps = 45")


def panda_self_motion() -> None:
    """CPU time a pose of ``self_motion`` on the Panda with meshes, and EAIK's share."""
    import eaik.IK_Robot

    spent = [0.0]
    for kind in vars(eaik.IK_Robot).values():
        if isinstance(kind, type) and hasattr(kind, "IK_batched"):
            solve = kind.IK_batched

            def timed(self, poses, workers=4, solve=solve):  # type: ignore[no-untyped-def]
                start = time.process_time()
                found = solve(self, poses, workers)
                spent[0] += time.process_time() - start
                return found

            kind.IK_batched = timed
    for mesh_as in ("convex_hull", "mesh"):
        text = panda_text(mesh_as)
        if text is None:
            print("self_motion on a Panda with meshes: example-robot-data is not installed")
            return
        p = build_spatial_problem(parse_scenario(text, source="<bench panda meshes>"))
        assert p.collision is not None
        p.clearances(np.tile(np.asarray(p.initial_joints), (20, 1)))  # compile or load kernels
        spent[0] = 0.0
        start = time.process_time()
        result = resolve(p, method="self_motion")
        cpu = (time.process_time() - start) / p.n_poses * 1e3
        print(
            f"self_motion, Panda with meshes ({mesh_as}, {p.collision.n_pairs} pairs, "
            f"{p.n_poses} poses): {cpu:.1f} ms a pose CPU, of which EAIK's C++ "
            f"{spent[0] / p.n_poses * 1e3:.1f} ms; {result.message}"
        )


if __name__ == "__main__":
    main()
