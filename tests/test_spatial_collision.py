"""Collision geometry: shape distances against coal and dense sampling, the collision model
against coal on exact meshes, clearance Jacobians against finite differences, the broad phase,
pairs (adjacent, SRDF, ignored), binding pairs, and the ur5-cell scenario end to end."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio")
coal = pytest.importorskip("coal")
pytest.importorskip("trimesh")

from redres.scenario.file import load_scenario, parse_scenario  # noqa: E402
from redres.spatial.collision_verify import ExactClearance  # noqa: E402
from redres.spatial.meshes import load_mesh, signed_distance  # noqa: E402
from redres.spatial.problem import build_spatial_problem  # noqa: E402
from redres.spatial.shapes import (  # noqa: E402
    CylinderObstacle,
    HalfspaceObstacle,
    MeshObstacle,
)
from redres.spatial.shapes.base import z_to  # noqa: E402

SCENARIOS = Path(__file__).resolve().parents[1] / "src" / "redres" / "scenarios"
FIXTURE = SCENARIOS / "meshes" / "fixture.stl"


def _capsule_pose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = z_to(b - a)
    pose[:3, 3] = 0.5 * (a + b)
    return pose


def _coal_capsule_distance(a, b, r, geometry, pose) -> float:
    capsule = coal.Capsule(float(r), float(np.linalg.norm(b - a)))
    return signed_distance(capsule, _capsule_pose(a, b), geometry, pose)[0]


def _random_capsules(rng: np.random.Generator, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = rng.uniform(-0.4, 0.4, (k, 3))
    b = a + rng.normal(0.0, 0.15, (k, 3))
    r = rng.uniform(0.0, 0.05, k)
    return a, b, r


def _random_quaternion(rng: np.random.Generator) -> tuple[float, float, float, float]:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def test_cylinder_capsule_distance_matches_coal_and_dense_sampling() -> None:
    rng = np.random.default_rng(1)
    cylinder = CylinderObstacle((0.05, -0.02, 0.1), 0.12, 0.3, _random_quaternion(rng))
    geometry, pose = cylinder.coal_geometry(True)
    a, b, r = _random_capsules(rng, 60)
    ours = cylinder.capsule_distance(a, b, r)
    outside = 0
    for k in range(a.shape[0]):
        reference = _coal_capsule_distance(a[k], b[k], r[k], geometry, pose)
        if reference > 1e-3:  # coal's penetration depth (EPA) is approximate
            outside += 1
            assert ours[k] == pytest.approx(reference, abs=1e-6)
        # Dense sampling of the axis: the minimum of the exact sdf over 20,001 points.
        t = np.linspace(0.0, 1.0, 20001)[:, None]
        sampled = np.min(cylinder.sdf(a[k] + t * (b[k] - a[k]))) - r[k]
        assert ours[k] <= sampled + 1e-12
        assert ours[k] == pytest.approx(sampled, abs=1e-6)
    assert outside >= 20  # the comparison with coal ran on enough separated pairs


def test_halfspace_capsule_distance_matches_coal_and_sampling() -> None:
    rng = np.random.default_rng(2)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    halfspace = HalfspaceObstacle((float(n[0]), float(n[1]), float(n[2])), -0.1)
    geometry, pose = halfspace.coal_geometry(True)
    a, b, r = _random_capsules(rng, 40)
    ours = halfspace.capsule_distance(a, b, r)
    for k in range(a.shape[0]):
        assert ours[k] == pytest.approx(
            _coal_capsule_distance(a[k], b[k], r[k], geometry, pose), abs=1e-6
        )
        t = np.linspace(0.0, 1.0, 1001)[:, None]
        sampled = np.min((a[k] + t * (b[k] - a[k])) @ n) + 0.1 - r[k]
        assert ours[k] == pytest.approx(sampled, abs=1e-9)


def test_mesh_obstacle_uses_its_hull_which_is_conservative() -> None:
    rng = np.random.default_rng(3)
    vertices, faces = load_mesh(FIXTURE)
    mesh = MeshObstacle(
        str(FIXTURE), (0.0, 0.0, 0.0), _random_quaternion(rng), (1, 1, 1), vertices, faces
    )
    exact, pose = mesh.coal_geometry(True)
    hull, _ = mesh.coal_geometry(False)
    a, b, r = _random_capsules(rng, 30)
    a, b = a * 2.0, b * 2.0
    ours = mesh.capsule_distance(a, b, r)
    for k in range(a.shape[0]):
        on_hull = _coal_capsule_distance(a[k], b[k], r[k], hull, pose)
        assert ours[k] == pytest.approx(on_hull, abs=1e-9)
        on_mesh = _coal_capsule_distance(a[k], b[k], r[k], exact, pose)
        assert ours[k] <= on_mesh + 1e-9


def _cell_problem(mesh_as: str = "convex_hull", margin: float | None = None):
    text = (SCENARIOS / "ur5-cell.toml").read_text()
    text = text.replace('mesh_as = "convex_hull"', f'mesh_as = "{mesh_as}"')
    if margin is not None:
        text = text.replace("[clearance]\n", f"[clearance]\nbroad_phase_margin = {margin}\n")
    scenario = parse_scenario(text, source="<ur5-cell test>")
    return scenario, build_spatial_problem(scenario)


def _random_configurations(problem, rng: np.random.Generator, count: int) -> np.ndarray:
    q0 = np.asarray(problem.initial_joints)
    return q0 + rng.uniform(-0.6, 0.6, (count, q0.size))


def _exact_reference(scenario, problem, q: np.ndarray) -> np.ndarray:
    """coal on exact meshes, placed with an independent FK (yourdfpy), no broad phase."""
    import yourdfpy

    model = yourdfpy.URDF.load(scenario.robot.urdf_path, load_meshes=False)
    names = problem.spatial_chain.joint_names
    model.update_cfg(dict(zip(names, q, strict=True)))
    exact = ExactClearance(scenario.clearance.collision, scenario.obstacles)
    base = scenario.robot.base_link
    return np.array([v for v, _, _ in exact.pairs(lambda link: model.get_transform(link, base))])


def test_exact_mesh_clearances_match_coal_on_random_configurations() -> None:
    """mesh_as = "mesh" with no broad phase cut-off: pinocchio's placements and the chain's
    frames against yourdfpy's FK and coal called directly, to 1e-6 m."""
    scenario, problem = _cell_problem("mesh", margin=100.0)
    rng = np.random.default_rng(4)
    for q in _random_configurations(problem, rng, 8):
        ours = problem.clearances(q)
        reference = _exact_reference(scenario, problem, q)
        separated = reference > 1e-6  # meshes overlapping: coal reports 0 on BVH pairs
        assert separated.sum() > 30
        np.testing.assert_allclose(ours[separated], reference[separated], atol=1e-6)


def test_hull_clearances_are_conservative_and_capped_the_same_way_everywhere() -> None:
    """Values are min(d, d0 + margin): exact below the cap whatever the broad phase (capsules
    for a batch, coal's margin test for one configuration, none with a huge margin)."""
    scenario, problem = _cell_problem()
    _, wide = _cell_problem(margin=100.0)
    rng = np.random.default_rng(5)
    qs = _random_configurations(problem, rng, 16)
    batched = problem.clearances(qs)
    single = np.array([problem.clearances(q) for q in qs])
    everything = wide.clearances(qs)
    caps = problem.collision.caps
    np.testing.assert_allclose(single, batched, atol=1e-9)
    np.testing.assert_allclose(batched, np.minimum(everything, caps), atol=1e-9)
    near = everything < caps
    assert 0 < near.sum() < near.size  # both kinds of pair occur
    # The other broad phase (bounding capsules, batched numpy) gives the same values.
    from redres.spatial.collision_model import CollisionModel

    capsules = CollisionModel(
        scenario.robot.urdf_path,
        problem.spatial_chain,
        scenario.clearance.collision,
        scenario.obstacles,
        margin=problem.collision.margin,
        broad_phase="capsules",
    )
    np.testing.assert_allclose(capsules.clearances(qs), batched, atol=1e-9)
    np.testing.assert_allclose(capsules.clearances(qs[0]), batched[0], atol=1e-9)
    values, jac = capsules.clearance_jacobian(qs[1])
    np.testing.assert_allclose(jac, problem.clearance_jacobian(qs[1])[1], atol=1e-9)
    for q, row in zip(qs[:4], everything[:4], strict=True):
        reference = _exact_reference(scenario, problem, q)
        assert np.all(row <= reference + 1e-7)  # hulls hold their meshes


@pytest.mark.parametrize("mesh_as", ["convex_hull", "mesh"])
def test_the_verdict_of_a_batch_is_that_of_its_clearances(mesh_as: str) -> None:
    """clear_of (bounds below the floor only, a configuration's queries stopped at its first
    pair below) decides as every clearance against the floor, for a scalar floor and the
    pairs' own, on batches where both verdicts occur."""
    _, problem = _cell_problem(mesh_as)
    rng = np.random.default_rng(21)
    qs = _random_configurations(problem, rng, 96)
    values = problem.clearances(qs)
    floors = problem.clearance_floors
    for floor in (0.0, problem.min_distance, 0.5 * problem.min_distance, floors):
        expected = np.all(values >= floor, axis=-1)
        assert 0 < expected.sum() < expected.size
        np.testing.assert_array_equal(problem.clear_of(qs, floor), expected)
        np.testing.assert_array_equal(problem.clear_of(qs[:4], floor), expected[:4])
        grid = qs[:48].reshape(6, 8, -1)  # any leading shape
        np.testing.assert_array_equal(problem.clear_of(grid, floor), expected[:48].reshape(6, 8))


def test_a_layers_verdicts_are_those_of_every_pairs_clearance() -> None:
    """ur5-cell: the branches of a grid of tool angles at each of a few poses are feasible
    alike whether d0 is checked by the verdict alone (the sampled layers) or from every
    pair's value (the per-pose search)."""
    from redres.spatial.self_motion_param import SelfMotion, grid_points

    _, problem = _cell_problem()
    motion = SelfMotion(problem)
    q0 = np.asarray(problem.initial_joints)
    grid = grid_points(motion.grid_axes(180, motion.coordinates_of(q0, problem.targets[0])))
    feasible = 0
    for target in problem.targets[:: max(1, problem.n_poses // 5)]:
        found = motion.unchecked(target, grid, q0)
        every = np.ones(found.exists.shape, bool)
        verdict = motion.confirm(found, every, verdict_only=True)
        values = motion.confirm(found, every)
        np.testing.assert_array_equal(verdict.feasible, values.feasible)
        assert np.count_nonzero(values.feasible) < np.count_nonzero(values.exact)
        feasible += int(np.count_nonzero(values.feasible))
    assert feasible > 0


def test_a_layers_branches_keep_each_pair_at_its_own_d0() -> None:
    """ur5-cell with its links kept 50 mm apart and 20 mm from the obstacles: a sampled branch
    is feasible exactly when every pair keeps its own d0, as the verifier checks it, not when
    the smallest clearance of all keeps the obstacles' d0."""
    from redres.spatial.self_motion_param import SelfMotion, grid_points

    text = (SCENARIOS / "ur5-cell.toml").read_text()
    text = text.replace("self_min_distance = 0.01 ", "self_min_distance = 0.05 ")
    problem = build_spatial_problem(parse_scenario(text, source="<ur5-cell test>"))
    floors = np.asarray(problem.clearance_floors)
    assert floors.max() == 0.05 > problem.min_distance  # the case: a pair's own d0 differs
    motion = SelfMotion(problem)
    q0 = np.asarray(problem.initial_joints)
    grid = grid_points(motion.grid_axes(180, motion.coordinates_of(q0, problem.targets[0])))
    single_d0_passes = feasible = 0
    for target in problem.targets[:: max(1, problem.n_poses // 5)]:
        found = motion.unchecked(target, grid, q0)
        every = np.ones(found.exists.shape, bool)
        for verdict_only in (True, False):
            states = motion.confirm(found, every, verdict_only=verdict_only)
            values = problem.clearances(states.q[states.exact])
            expected = np.all(values >= floors, axis=-1)
            np.testing.assert_array_equal(states.feasible[states.exact], expected)
        lowest = values.min(axis=-1)
        single_d0_passes += int(np.count_nonzero(~expected & (lowest >= problem.min_distance)))
        feasible += int(np.count_nonzero(expected))
    assert single_d0_passes > 0  # branches one d0 for every pair would have let through
    assert feasible > 0


def test_clearance_jacobian_matches_finite_differences() -> None:
    """Every pair the narrow phase computes (obstacle and link pairs, separated or not)."""
    _, problem = _cell_problem()
    rng = np.random.default_rng(6)
    checked = 0
    for q in _random_configurations(problem, rng, 6):
        values, jac = problem.clearance_jacobian(q)
        np.testing.assert_allclose(values, problem.clearances(q), atol=1e-12)
        h = 1e-6
        fd = np.zeros_like(jac)
        for j in range(q.size):
            step = np.zeros(q.size)
            step[j] = h
            fd[:, j] = (problem.clearances(q + step) - problem.clearances(q - step)) / (2 * h)
        # Capped pairs have zero rows (inactive by the margin); near the cap the finite
        # difference straddles the kink of min(d, cap), so those are left out.
        caps = problem.collision.caps
        active = values < caps - 1e-4
        assert np.all(jac[values >= caps] == 0.0)
        np.testing.assert_allclose(jac[active], fd[active], atol=1e-5)
        checked += int(active.sum())
    assert checked >= 30


def test_capsule_mode_jacobians_for_new_shapes(tmp_path: Path) -> None:
    text = (SCENARIOS / "panda-circle.toml").read_text()
    text = text.replace(
        "[clearance]",
        '[[obstacles]]\nkind = "cylinder"\nname = "post"\ncenter = [0.3, -0.25, 0.4]\n'
        "radius = 0.04\nlength = 0.5\norientation = [0.96, 0.2, 0.0, 0.2]\n\n"
        '[[obstacles]]\nkind = "halfspace"\nname = "floor"\nnormal = [0, 0, 1]\noffset = 0.02\n\n'
        f'[[obstacles]]\nkind = "mesh"\nname = "ring"\nfile = "{FIXTURE}"\n'
        "position = [0.5, -0.3, 0.8]\n\n"
        "[clearance]",
    )
    scenario = parse_scenario(text, source="<panda cylinder>")
    problem = build_spatial_problem(scenario)
    q = np.asarray(problem.initial_joints)
    values, jac = problem.clearance_jacobian(q)
    h = 1e-6
    for j in range(q.size):
        step = np.zeros(q.size)
        step[j] = h
        fd = (problem.clearances(q + step) - problem.clearances(q - step)) / (2 * h)
        np.testing.assert_allclose(jac[:, j], fd, atol=1e-5)
    labels = problem.clearance_pair_names()
    assert len(labels) == values.size and "'post'" in labels[1]
    # Solved on the capsule path, verified on coal's (the verifier's route for these shapes).
    import dataclasses

    from redres import resolve
    from redres.spatial.verify import verify_spatial_trajectory

    short = dataclasses.replace(problem, targets=scenario.targets[:12])
    result = resolve(short, method="gradient_projection")
    assert result.status == "success", result.message
    check = verify_spatial_trajectory(scenario, result.trajectory, expect_complete=False)
    assert check.ok and check.poses_checked == 12, check.failures


def test_pairs_skip_adjacent_srdf_and_ignored() -> None:
    scenario = load_scenario("ur5-cell")
    pairs = scenario.clearance.collision.pairs
    labels = {p.label for p in pairs}
    assert "base_link and 'floor'" not in labels  # ignore_pairs
    assert "shoulder_link and 'floor'" in labels
    assert "base_link and shoulder_link" not in labels  # adjacent
    assert "forearm_link and wrist_2_link" not in labels  # SRDF
    assert "base_link and forearm_link" in labels
    assert all(p.min_distance == 0.01 for p in pairs if not p.with_obstacle)


@pytest.mark.parametrize(
    "method",
    [
        "slsqp",
        "gradient_projection",
        "extended_jacobian",
        "pattern_search",
        "sampled_dynamic_programming",
    ],
)
def test_ur5_cell_every_method_meets_every_pose_and_verifies(method: str) -> None:
    import dataclasses

    from redres import resolve
    from redres.spatial.verify import verify_spatial_trajectory

    scenario = load_scenario("ur5-cell")
    # The first 8 of the 36 poses (80 deg of the circle) keep the test short.
    problem = dataclasses.replace(build_spatial_problem(scenario), targets=scenario.targets[:8])
    options = {"redundant_joint": 6} if method == "sampled_dynamic_programming" else {}
    result = resolve(problem, method=method, options=options)
    assert result.status == "success", result.message
    check = verify_spatial_trajectory(scenario, result.trajectory, expect_complete=False)
    assert check.ok, check.failures
    assert check.poses_checked == 8
    assert all(step.clearance_pair for step in result.steps)


def test_verifier_names_the_pair_of_a_collision() -> None:
    from redres.spatial.verify import verify_spatial_trajectory

    scenario = load_scenario("ur5-cell")
    q0 = np.asarray(scenario.robot.initial_joints)
    down = q0.copy()
    down[1] += 0.9  # the upper arm swings down through the table
    check = verify_spatial_trajectory(scenario, np.array([q0, down]), expect_complete=False)
    assert not check.ok
    assert any("between" in f and "'table'" in f for f in check.failures), check.failures


def _cell_file(tmp_path: Path, *changes: tuple[str, str]) -> Path:
    text = (SCENARIOS / "ur5-cell.toml").read_text()
    for old, new in changes:
        assert old in text, f"test setup: {old!r} not in the scenario"
        text = text.replace(old, new, 1)
    path = tmp_path / "cell.toml"
    path.write_text(text)
    return path


def _one_line_exit_2(path: Path, tmp_path: Path, capsys) -> str:
    from redres.cli import main

    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith(f"error: {path}: ") and err.count("\n") == 1, err
    assert not out.exists()
    return err


FIXTURE_KEY = 'package = "redres:scenarios/meshes/fixture.stl"'


def test_missing_mesh_file_is_one_line_exit_2(tmp_path: Path, capsys) -> None:
    path = _cell_file(tmp_path, (FIXTURE_KEY, 'file = "parts/missing.stl"'))
    err = _one_line_exit_2(path, tmp_path, capsys)
    assert "obstacles[1].file" in err and "missing.stl: no such mesh file" in err


def test_a_file_that_is_not_a_mesh_is_one_line_exit_2(tmp_path: Path, capsys) -> None:
    (tmp_path / "notes.stl").write_text("these are my notes, not a mesh\n")
    path = _cell_file(tmp_path, (FIXTURE_KEY, 'file = "notes.stl"'))
    err = _one_line_exit_2(path, tmp_path, capsys)
    assert "notes.stl: not a" in err


def test_srdf_naming_an_unknown_link_is_one_line_exit_2(tmp_path: Path, capsys) -> None:
    srdf = tmp_path / "arm.srdf"
    srdf.write_text(
        '<robot name="ur5"><disable_collisions link1="base_link" link2="elbow_link"/></robot>'
    )
    path = _cell_file(
        tmp_path, ('srdf = "redres:scenarios/robots/ur5/ur5.srdf"', 'srdf = "arm.srdf"')
    )
    err = _one_line_exit_2(path, tmp_path, capsys)
    assert f"{srdf}: <disable_collisions> names unknown link 'elbow_link'" in err


def test_unresolvable_package_uri_is_one_line_exit_2(tmp_path: Path, capsys) -> None:
    urdf = tmp_path / "ur5_robot.urdf"
    urdf.write_bytes((SCENARIOS / "robots" / "ur5" / "ur5_robot.urdf").read_bytes())
    path = _cell_file(
        tmp_path,
        ('package = "redres:scenarios/robots/ur5/ur5_robot.urdf"', 'file = "ur5_robot.urdf"'),
    )
    err = _one_line_exit_2(path, tmp_path, capsys)
    assert f"{urdf}: link 'base_link' <collision>: cannot resolve 'package://" in err
    assert "to [robot] package_dirs" in err and "package 'example-robot-data'" in err
    # With package_dirs pointing at a folder holding the meshes, the same file loads.
    meshes = tmp_path / "pkg" / "meshes" / "ur5" / "collision"
    meshes.mkdir(parents=True)
    for stl in (SCENARIOS / "robots" / "ur5" / "meshes" / "ur5" / "collision").iterdir():
        (meshes / stl.name).write_bytes(stl.read_bytes())
    text = path.read_text().replace(
        'file = "ur5_robot.urdf"', 'file = "ur5_robot.urdf"\npackage_dirs = ["pkg"]'
    )
    path.write_text(text)
    scenario = load_scenario(path)
    assert len(scenario.clearance.collision.elements) == 8
    # A collision mesh that is not a mesh names the URDF and the mesh file.
    (meshes / "forearm.stl").write_text("solid nothing\nendsolid nothing\n")
    err = _one_line_exit_2(path, tmp_path, capsys)
    assert f"{urdf}: link 'forearm_link' <collision>: {meshes / 'forearm.stl'}: not a" in err


def test_a_pose_that_cannot_keep_clear_names_the_binding_pair() -> None:
    """The wall moved into the forearm's way: the redundancy (a spin about the tool axis) cannot
    help, so the method stops, naming the pair."""
    from redres import resolve

    text = (SCENARIOS / "ur5-cell.toml").read_text().replace("offset = -0.2 ", "offset = -0.16 ")
    scenario = parse_scenario(text, source="<ur5-cell wall>")
    result = resolve(build_spatial_problem(scenario), method="slsqp")
    assert result.status == "infeasible"
    assert "forearm_link and 'wall'" in result.message, result.message


def test_result_folder_carries_the_meshes_it_names(tmp_path: Path) -> None:
    """A scenario naming a mesh and an SRDF beside it: the result folder loads again."""
    from redres.runner import load_result_dir, run_scenario

    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "ring.stl").write_bytes(FIXTURE.read_bytes())
    (tmp_path / "ur5.srdf").write_bytes((SCENARIOS / "robots" / "ur5" / "ur5.srdf").read_bytes())
    path = _cell_file(
        tmp_path,
        (FIXTURE_KEY, 'file = "parts/ring.stl"'),
        ('srdf = "redres:scenarios/robots/ur5/ur5.srdf"', 'srdf = "ur5.srdf"'),
        ("steps = 36 ", "steps = 2 \nstep_deg = 5 "),
    )
    out = tmp_path / "out"
    run_scenario(load_scenario(path), out_dir=out, method="gradient_projection")
    assert (out / "parts" / "ring.stl").read_bytes() == FIXTURE.read_bytes()
    assert (out / "ur5.srdf").is_file()
    assert load_result_dir(out) is not None


def test_fitted_capsules_hold_the_meshes_and_run_on_the_capsule_path() -> None:
    """geometry = "fitted_capsules": one capsule per element, conservative against the exact
    meshes (checked on random configurations), solved and verified on the capsule path."""
    from redres import resolve
    from redres.spatial.verify import verify_spatial_trajectory

    text = (SCENARIOS / "ur5-cell.toml").read_text()
    for line in ("self_collision = true", "self_min_distance = 0.01", 'mesh_as = "convex_hull"'):
        text = text.replace(line, "")
    text = text.replace('ignore_pairs = [["base_link", "floor"]]', "")
    text = text.replace('geometry = "collision"', 'geometry = "fitted_capsules"')
    # Fatter than the meshes: the floor and the wall move away (the base's capsule is on it).
    text = text.replace("offset = -0.2 ", "offset = -0.3 ").replace(
        "offset = -0.005 ", "offset = -0.2 "
    )
    scenario = parse_scenario(text, source="<ur5 fitted>")
    assert scenario.clearance.collision is None and len(scenario.clearance.capsules) == 8
    problem = build_spatial_problem(scenario)
    exact_scenario, exact_problem = _cell_problem("mesh", margin=100.0)
    rng = np.random.default_rng(8)
    for q in _random_configurations(problem, rng, 4):
        capsules = problem.clearances(q).reshape(8, -1)  # capsule-major, 4 obstacles
        meshes = _exact_reference(exact_scenario, exact_problem, q)
        labels = exact_problem.clearance_pair_names()
        for p, label in enumerate(labels):
            pair = exact_scenario.clearance.collision.pairs[p]
            if pair.with_obstacle and exact_scenario.obstacles[pair.second].name in (
                "table",
                "fixture",
            ):
                assert capsules[pair.first, pair.second] <= meshes[p] + 1e-9, label
    result = resolve(problem, method="gradient_projection")
    assert result.status == "success", result.message
    assert verify_spatial_trajectory(scenario, result.trajectory).ok


def test_a_base_placed_off_the_urdf_root(tmp_path: Path) -> None:
    """world -> base_link moved and turned: the solver's pinocchio placements (world frame),
    both broad phases and the Jacobian still agree with the independent reference (base
    frame)."""
    from redres.spatial.collision_model import CollisionModel

    text = (SCENARIOS / "robots" / "ur5" / "ur5_robot.urdf").read_text()
    joint = text[text.index('<joint name="world_joint"') :]
    joint = joint[: joint.index("</joint>")]
    moved = joint.replace('<origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>', "")
    moved = moved.replace(
        '<child link="base_link"/>',
        '<child link="base_link"/>\n    <origin rpy="0.1 -0.2 0.7" xyz="0.3 -0.2 0.5"/>',
    )
    assert moved != joint
    (tmp_path / "ur5.urdf").write_text(text.replace(joint, moved))
    meshes = tmp_path / "meshes" / "ur5" / "collision"
    meshes.mkdir(parents=True)
    for stl in (SCENARIOS / "robots" / "ur5" / "meshes" / "ur5" / "collision").iterdir():
        (meshes / stl.name).write_bytes(stl.read_bytes())
    path = _cell_file(
        tmp_path,
        ('package = "redres:scenarios/robots/ur5/ur5_robot.urdf"', 'file = "ur5.urdf"'),
        ('mesh_as = "convex_hull"', 'mesh_as = "mesh"'),
    )
    scenario = load_scenario(path)
    problem = build_spatial_problem(scenario)
    rng = np.random.default_rng(9)
    qs = _random_configurations(problem, rng, 3)
    rot, pos = problem.spatial_chain.frames(qs)
    bounds = problem.collision.lower_bounds(rot, pos)
    for q, bound in zip(qs, bounds, strict=True):
        exact = _exact_reference(scenario, problem, q)
        assert np.all(bound <= exact + 1e-9)  # the capsules hold the elements, in base frame
        reference = np.minimum(exact, problem.collision.caps)
        separated = reference > 1e-6
        np.testing.assert_allclose(
            problem.clearances(q)[separated], reference[separated], atol=1e-6
        )
    other = CollisionModel(
        scenario.robot.urdf_path,
        problem.spatial_chain,
        scenario.clearance.collision,
        scenario.obstacles,
        exact_meshes=True,
        margin=problem.collision.margin,
        broad_phase="margin_test",
    )
    np.testing.assert_allclose(other.clearances(qs), problem.clearances(qs), atol=1e-9)


@pytest.mark.parametrize("module", ["pinocchio", "coal", "trimesh"])
def test_a_missing_backend_names_the_collision_extra(module: str, monkeypatch) -> None:
    from redres.errors import MissingExtraError

    monkeypatch.setitem(sys.modules, module, None)  # import now raises ImportError
    with pytest.raises(MissingExtraError, match="collision"):
        build_spatial_problem(load_scenario("ur5-cell"))
