"""What the independent verifier costs on a long trajectory, against the solve it checks.

Plain Python (no pytest, no asserts). ``benchmarks/data/ur5-torch-cell.toml`` with its pose
count raised (``steps``) is solved once with ``slsqp``; then the final verification
(:func:`redres.verify_result`) is timed ``--repeats`` times, and the verifier's forward
kinematics (:class:`redres.spatial.verify_kinematics.VerifierKinematics`, every link over all
poses at once) against yourdfpy's scene graph (``update_cfg`` and ``get_transform`` of the
same links, pose by pose). Printed: CPU time [s] of the solve, the verification's median and
its share of the solve, and both forward kinematics' CPU time per pose [µs] with their
largest difference.

    python benchmarks/bench_verify.py [--steps 3000] [--repeats 3]

Target (2-core AMD EPYC): the verification at most 10 % of the solve's CPU time.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import re  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

import redres  # noqa: E402
from redres.scenario.file import parse_scenario  # noqa: E402

SCENARIO = Path(__file__).parent / "data" / "ur5-torch-cell.toml"


def _cpu(call: Callable[[], Any]) -> tuple[float, Any]:
    """CPU time [s] of a call, and its value."""
    start = time.process_time()
    value = call()
    return time.process_time() - start, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    text = re.sub(r"(?m)^steps = \d+", f"steps = {args.steps}", SCENARIO.read_text())
    scenario = parse_scenario(text, source=str(SCENARIO), base_dir=SCENARIO.parent)
    problem = redres.build_problem(scenario)
    solve_s, result = _cpu(lambda: redres.resolve(problem, method="slsqp"))
    import yourdfpy  # the verifier's first call imports it: left out of the repeats below

    times, verdict = [], None
    for _ in range(args.repeats):
        seconds, verdict = _cpu(lambda: redres.verify_result(scenario, result))
        times.append(seconds)
    verify_s = statistics.median(times)
    print(
        f"{problem.n_poses} poses: slsqp solve {solve_s:.2f} s CPU, success {result.success}; "
        f"verification {verify_s:.3f} s CPU (median of {args.repeats}), "
        f"verified {verdict.ok}, share {verify_s / solve_s:.1%}"
    )

    from redres.spatial.verify import _chain
    from redres.spatial.verify_kinematics import VerifierKinematics

    spec = scenario.robot
    model = yourdfpy.URDF.load(spec.urdf_path, build_scene_graph=True, load_meshes=False)
    moving = [j for j in _chain(model, spec.base_link, spec.tip_link) if j.type != "fixed"]
    rows = result.trajectory[1:]
    links = [spec.tip_link] + [joint.child for joint in moving]
    kinematics = VerifierKinematics(model, spec.base_link, [joint.name for joint in moving])
    ours_s, poses = _cpu(lambda: kinematics.link_poses(rows))
    references = []
    start = time.process_time()
    for q in rows:
        model.update_cfg({joint.name: float(v) for joint, v in zip(moving, q, strict=True)})
        references.append([model.get_transform(link, spec.base_link) for link in links])
    scene_s = time.process_time() - start
    ours = np.stack([poses[link] for link in links], axis=1)
    worst = float(np.max(np.abs(ours - np.asarray(references))))
    print(
        f"forward kinematics of {len(links)} links: verifier {1e6 * ours_s / len(rows):.1f} µs "
        f"per pose, yourdfpy scene graph {1e6 * scene_s / len(rows):.0f} µs per pose; largest "
        f"difference {worst:.1e} (the scene graph keeps a joint's transform when it moved by "
        "less than trimesh's 1e-8 tolerance since the previous pose)"
    )


if __name__ == "__main__":
    main()
