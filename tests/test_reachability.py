"""Reachability before the solve: an unreachable pose is named with how near the nearest
configuration comes and what stops it; the run stops there (exit 2, nothing written) unless
``--keep-going``; no built-in pose is refused."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from redres.cli import main
from redres.core.kinds import build_problem
from redres.errors import UnreachablePoseError
from redres.runner import run_scenario
from redres.scenario.file import builtin_names, load_scenario, parse_scenario
from redres.scenario.reachability import check_reachability

FAR_PLANAR = """
name = "far"
[robot]
kind = "planar"
link_lengths = [0.12, 0.12, 0.10, 0.05]
initial_joints = [0.72, 5.49, 5.55, 3.93]
[path]
kind = "poses"
poses = [[0.23, 0.0, 1.5708], [0.5, 0.0, 1.5708], [0.23, 0.01, 1.5708]]
[tolerance]
position = 0.001
orientation_deg = 0.1
[solver]
method = "self_motion"
"""


@pytest.mark.parametrize("name", builtin_names())
def test_no_pose_of_a_built_in_is_refused(name: str) -> None:
    if name.startswith(("panda", "ur5")):
        pytest.importorskip("yourdfpy")
    scenario = load_scenario(name)
    reach = check_reachability(scenario)
    assert reach.ok, reach.message()
    assert reach.n_poses == scenario.n_poses
    problem = build_problem(scenario)
    numeric = np.all(np.isfinite(reach.q), axis=1)
    # the configurations it found meet their poses within tolerance, inside the limits ...
    errors = problem.task_errors(reach.q[numeric], scenario.targets[numeric])
    assert np.all(errors <= np.array(problem.task_tolerances))
    limits = problem.robot.joint_limits
    if limits is not None:
        assert np.all((reach.q[numeric] >= limits[:, 0]) & (reach.q[numeric] <= limits[:, 1]))
    # ... and the others are inside the planar arm's annulus (closed form)
    for target in scenario.targets[~numeric]:
        assert problem.reach_shortfall(target) == 0.0


def test_a_planar_pose_out_of_reach_is_named_with_its_shortfall() -> None:
    reach = check_reachability(parse_scenario(FAR_PLANAR))
    assert [p.pose for p in reach.refused] == [2]
    far = reach.refused[0]
    # wrist p - l4 (cos phi, sin phi), about (0.5, -0.05); links 1..3 reach 0.34 m
    wrist = np.array([0.5, 0.0]) - 0.05 * np.array([np.cos(1.5708), np.sin(1.5708)])
    assert far.shortfall_m == pytest.approx(np.linalg.norm(wrist) - 0.34, abs=1e-12)
    assert far.position_error_m > 0.1
    assert "pose 2: nearest" in reach.message() and "beyond the arm's reach" in reach.message()


def test_a_spatial_pose_beyond_a_joint_limit_names_the_joint() -> None:
    pytest.importorskip("yourdfpy")
    from redres.spatial.rotations import matrix_to_quaternion

    scenario = load_scenario("panda-circle")
    chain = build_problem(scenario).spatial_chain
    # leaning forward to reach below the base needs joint 2 at 1.9 rad, beyond its limit
    # 1.7628 rad (and the flipped arm would need joints 1 and 2 beyond theirs)
    q = np.array([0.0, 1.9, 0.0, -0.5, 0.0, 1.5, 0.0])
    rot, pos = chain.tip_transform(q)
    targets = scenario.targets[:3].copy()
    targets[1] = np.concatenate([pos, matrix_to_quaternion(rot)])
    reach = check_reachability(dataclasses.replace(scenario, targets=targets))
    assert [p.pose for p in reach.refused] == [2]
    assert "panda_joint2" in reach.refused[0].at_limits
    assert reach.refused[0].position_error_m > scenario.tolerance.position
    assert "panda_joint2 at its limit" in reach.message()


def test_the_run_stops_before_the_solve_with_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "far.toml"
    path.write_text(FAR_PLANAR)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: ") and "pose 2: nearest" in err[-1]
    assert "ignoring obstacles" in err[-1] and "--keep-going" in err[-1]
    assert not out.exists()  # nothing written, not even the folder
    with pytest.raises(UnreachablePoseError) as caught:
        run_scenario(parse_scenario(FAR_PLANAR))
    assert caught.value.poses == (2,)


def test_keep_going_solves_the_rest_and_names_the_unreachable_poses(tmp_path: Path) -> None:
    path = tmp_path / "far.toml"
    path.write_text(FAR_PLANAR)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--keep-going"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reachability"]["unreachable_poses"] == [2]
    assert summary["reachability"]["ignores_obstacles"] is True
    met = [row for row in (out / "steps.csv").read_text().splitlines()[1:]]
    assert len(met) == 3  # poses 1 and 3 solved, pose 2 recorded as not met


def test_the_check_can_be_turned_off_in_the_file_and_on_the_command_line(
    tmp_path: Path,
) -> None:
    text = FAR_PLANAR.replace(
        'method = "self_motion"', 'method = "self_motion"\ncheck_reachability = false'
    )
    run = run_scenario(parse_scenario(text))  # the method itself reports the pose
    assert run.result.failed_pose == 2 and "reachability" not in run.summary
    path = tmp_path / "far.toml"
    path.write_text(FAR_PLANAR)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-check-reachability"]) == 1
    assert "reachability" not in json.loads((out / "summary.json").read_text())


def test_a_bad_check_reachability_value_is_refused_at_load_time() -> None:
    from redres.errors import ScenarioError

    text = FAR_PLANAR.replace(
        'method = "self_motion"', 'method = "self_motion"\ncheck_reachability = 1'
    )
    with pytest.raises(ScenarioError, match="solver.check_reachability: must be true or false"):
        parse_scenario(text)


def test_compare_refuses_an_unreachable_pose_once_before_any_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "far.toml"
    path.write_text(FAR_PLANAR)
    out = tmp_path / "cmp"
    assert main(["compare", str(path), "--out", str(out)]) == 2
    assert "pose 2: nearest" in capsys.readouterr().err
    assert not out.exists()
