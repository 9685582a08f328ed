"""Where ``dynamic_programming``'s grid is too coarse for the step limit at a pose, finer
samples bridge it: the run meets every pose within the limit, the verifier agrees, and the
same input gives the same bytes.

The case: 16 poses of TORM's ``s`` path for the Fetch arm (jrl's URDF, no obstacles), from a
configuration of the grid's own path. Joint 1 is the locked coordinate (92 values, 2 deg
apart); no node of pose 9 is within the 6.99 deg step limit of a node the grid reaches at
pose 8 (the joint-1 values reached narrow to one, where joint 7 needs 7.5 deg).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import redres
from redres.scenario.package_data import PackageDataError, package_file
from redres.solvers.global_path import bridge
from redres.spatial.scenario import SpatialScenario
from redres.spatial.verify import verify_spatial_trajectory

pytest.importorskip("eaik")
pytest.importorskip("yourdfpy")

FETCH = "jrl:urdfs/fetch/fetch_formatted.urdf"
START = [0.876900, 0.590336, 4.315356, 1.229183, 3.283658, 0.220976, -1.012030]
"""The grid path's configuration at pose 70 of ``s`` [rad]."""
LIMIT_DEG = 6.99
OPTIONS = {"sequential_seed": False}  # the grid's own path, not a per-pose method's


def _problem(tmp_path: Path, far: bool = False) -> tuple[SpatialScenario, redres.Problem]:
    try:
        package_file(FETCH)
    except PackageDataError:
        pytest.skip("jrl's Fetch URDF is not installed")
    rows = [f"  [1.0, {0.25 - 0.005 * k:.3f}, 0.25, 1, 0, 0, 0]" for k in range(16)]
    poses = ",\n".join(rows + (["  [1.0, 0.0, 5.0, 1, 0, 0, 0]"] if far else []))
    text = f"""name = "fetch-bridge"
[robot]
kind = "urdf"
package = "{FETCH}"
base_link = "torso_lift_link"
tip_link = "gripper_link"
initial_joints = {START}
[path]
kind = "poses"
poses = [
{poses}
]
[tolerance]
position = 0.0001
orientation_deg = 0.1
[solver]
method = "dynamic_programming"
max_step_deg = {LIMIT_DEG}
"""
    path = tmp_path / "fetch.toml"
    path.write_text(text)
    scenario = redres.load_scenario(path)
    assert isinstance(scenario, SpatialScenario)
    return scenario, redres.build_problem(scenario)


def test_the_grid_alone_stops_where_the_bridge_passes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scenario, problem = _problem(tmp_path)
    bridged = redres.resolve(problem, "dynamic_programming", OPTIONS)
    assert bridged.success, bridged.message
    assert bridged.message == "all 16 poses met"
    assert 9 in bridged.info["bridge"]["bridged_poses"]
    assert bridged.info["bridge"]["nodes_added"] > 0
    check = verify_spatial_trajectory(scenario, bridged.trajectory)
    assert check.ok, check.failures
    steps = np.abs(np.diff(bridged.trajectory, axis=0))
    assert np.max(steps) <= math.radians(LIMIT_DEG) + 1e-12

    again = redres.resolve(problem, "dynamic_programming", OPTIONS)
    assert again.trajectory.tobytes() == bridged.trajectory.tobytes()

    monkeypatch.setattr(bridge, "SCHEDULE", ())  # the grid's nodes only
    grid_only = redres.resolve(problem, "dynamic_programming", OPTIONS)
    assert not grid_only.success
    assert grid_only.failed_pose == 9
    assert "no sampled branch reaches it from pose 8" in grid_only.message
    assert grid_only.info["bridge"]["unreachable_pose"] == 9
    assert "finer samples there: none" in grid_only.message


def test_a_pose_beyond_reach_is_refused_without_finer_samples(tmp_path: Path) -> None:
    _, problem = _problem(tmp_path, far=True)  # pose 17 lies 5 m up
    result = redres.resolve(problem, "dynamic_programming", OPTIONS)
    assert not result.success and result.failed_pose == 17
    assert "no sampled branch reaches it from pose 16" in result.message
    assert "beyond the arm's reach" in result.message
    assert result.info["bridge"]["unreachable_pose"] == 17
    assert 9 in result.info["bridge"]["bridged_poses"]  # the bridges before it still hold
    assert result.trajectory.shape[0] == 17  # the start and poses 1-16
