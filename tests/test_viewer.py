"""viewer.html: the 3-D replay is one offline file, deterministic, and shows the robot moving.

The scene's frames are checked against the pictures' forward kinematics; the page is opened in
headless chromium (WebGL on SwiftShader) through the DevTools protocol, with the network off,
to see every request it makes and to take screenshots at two poses.
"""

from __future__ import annotations

import io
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from redres.planar.clearance_report import link_clearances, whole_link_clearance
from redres.plots.data import load_geometry
from redres.runner import run_scenario
from redres.scenario.file import builtin_text, parse_scenario
from redres.viewer import viewer_html, write_viewer

from .cdp import CHROMIUM, Browser
from .short_run import make_short_run

SPATIAL_POSES = 6


@pytest.fixture(scope="module")
def planar_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_short_run(tmp_path_factory.mktemp("viewer") / "planar", steps=10)


@pytest.fixture(scope="module")
def spatial_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    text = builtin_text("panda-circle").replace("steps = 72 ", f"steps = {SPATIAL_POSES} ")
    scenario = parse_scenario(text, source="<short panda>")
    folder = tmp_path_factory.mktemp("viewer") / "spatial"
    run = run_scenario(scenario, "gradient_projection", out_dir=folder)
    assert run.result.success, run.result.message
    return folder


def scene_of(page: str) -> dict:
    found = re.search(r"window\.REDRES_SCENE = (\{.*?\});</script>", page)
    assert found
    return json.loads(found.group(1))


def homogeneous(rows: list[float]) -> np.ndarray:
    return np.vstack([np.array(rows).reshape(3, 4), [0.0, 0.0, 0.0, 1.0]])


def test_planar_frames_put_each_link_between_its_joints(planar_run: Path) -> None:
    geo = load_geometry(planar_run)
    scene = scene_of(viewer_html(planar_run))
    (run,) = scene["runs"]
    lengths = geo.scenario.robot.link_lengths
    assert len(run["frames"]) == geo.n_solved + 1
    for i, frames in enumerate(run["frames"]):
        for link, length in enumerate(lengths, start=1):
            frame = homogeneous(frames[link])
            start = frame @ [0.0, 0.0, 0.0, 1.0]
            end = frame @ [length, 0.0, 0.0, 1.0]  # the bar runs along the link's x-axis
            np.testing.assert_allclose(start[:2], geo.joints[i, link - 1], atol=2e-5)
            np.testing.assert_allclose(end[:2], geo.joints[i, link], atol=2e-5)
    np.testing.assert_allclose(np.array(run["tool"])[:, :2], geo.joints[:, -1], atol=1e-5)
    groups = {part["group"] for part in scene["parts"]}
    assert groups == {"robot", "collision", "obstacle", "shell"}
    (shell,) = [p for p in scene["parts"] if p["group"] == "shell"]
    assert shell["radius"] == pytest.approx(0.03 + 0.015)  # obstacle radius + d0
    assert scene["clearance_kind"] == "control points"
    # Only control points are kept: the whole links' clearance is in the scene too.
    np.testing.assert_allclose(run["link_clearance"], geo.link_clearance, atol=1e-6)


def test_spatial_frames_are_the_chain_frames(spatial_run: Path) -> None:
    geo = load_geometry(spatial_run)
    scene = scene_of(viewer_html(spatial_run))
    (run,) = scene["runs"]
    origins = np.array(run["frames"])[:, :, [3, 7, 11]]
    np.testing.assert_allclose(origins, geo.joints, atol=1e-5)
    capsules = [p for p in scene["parts"] if p["shape"] == "capsule" and p["group"] == "collision"]
    assert [p["radius"] for p in capsules] == list(geo.scenario.clearance.link_radii)
    (sphere,) = [p for p in scene["parts"] if p["group"] == "obstacle"]
    (shell,) = [p for p in scene["parts"] if p["group"] == "shell"]
    assert shell["radius"] == pytest.approx(sphere["radius"] + geo.d0)
    assert "link_clearance" not in run


def test_the_page_is_one_offline_file_and_deterministic(
    planar_run: Path, spatial_run: Path
) -> None:
    page = write_viewer(planar_run).read_text(encoding="utf-8")
    assert page == viewer_html(planar_run)  # same trajectory, same bytes
    assert viewer_html(spatial_run) == viewer_html(spatial_run)
    assert not re.search(r"https?:|//cdn|\bimport\b|fetch\(|XMLHttpRequest", page)
    assert not re.search(r"\b(?:src|href)=", page)
    assert len(page.encode()) < 300_000


def test_a_compare_folder_has_one_run_per_method(planar_run: Path, tmp_path: Path) -> None:
    compare = tmp_path / "cmp"
    shutil.copytree(planar_run, compare / "pattern_search")
    make_short_run(compare / "shorter", steps=6)
    (compare / "compare.json").write_text("[]")
    scene = scene_of(viewer_html(compare))
    assert [run["label"] for run in scene["runs"]] == ["pattern_search", "shorter"]
    assert [run["poses"] for run in scene["runs"]] == [10, 6]


def test_whole_link_clearance_against_dense_sampling() -> None:
    from redres.planar.obstacles import CircleObstacle

    rng = np.random.default_rng(3)
    joints = rng.uniform(-0.3, 0.3, size=(20, 5, 2))
    obstacles = (CircleObstacle((0.05, -0.02), 0.04), CircleObstacle((-0.1, 0.1), 0.02))
    t = np.linspace(0.0, 1.0, 4001)
    a, b = joints[:, :-1], joints[:, 1:]
    points = a[..., None, :] + t[:, None] * (b - a)[..., None, :]  # (20, 4, 4001, 2)
    sampled = np.full(a.shape[:2], np.inf)
    for obstacle in obstacles:
        gap = np.linalg.norm(points - np.array(obstacle.center), axis=-1) - obstacle.radius
        sampled = np.minimum(sampled, gap.min(axis=-1))
    exact = link_clearances(joints, obstacles)
    assert np.all(exact <= sampled + 1e-12)
    np.testing.assert_allclose(exact, sampled, atol=2e-4)  # 0.6 m links / 4000 samples
    np.testing.assert_array_equal(whole_link_clearance(joints, obstacles), exact.min(axis=1))


needs_chromium = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="no /usr/bin/chromium (apt-get install chromium) to open viewer.html headless",
)


def shot(browser: Browser) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(browser.screenshot())).convert("RGB"), dtype=int)


def robot_off(browser: Browser, off: bool) -> None:
    """Hide (or show) the robot and its collision shapes."""
    on = "false" if off else "true"
    browser.evaluate(f"redresViewer.toggle('robot', {on}); redresViewer.toggle('collision', {on})")


@needs_chromium
def test_viewer_opens_offline_and_the_slider_moves_the_robot(
    planar_run: Path, spatial_run: Path, toy_run
) -> None:
    from redres.viewer.page import viewer_page
    from redres.viewer.scene import build_scene

    root, toy = toy_run
    (root / "viewer.html").write_text(viewer_page(build_scene([("toy", toy)])), encoding="utf-8")
    # A planar arm, the Panda (capsules) and a URDF with visual meshes.
    pages = [write_viewer(planar_run), write_viewer(spatial_run), root / "viewer.html"]
    browser = Browser(width=800, height=600)
    try:
        for page in pages:
            browser.requests.clear()
            browser.open(page.as_uri())
            assert browser.evaluate("!!document.getElementById('view').getContext('webgl')")
            assert browser.evaluate("typeof window.redresViewer") == "object"  # script ran
            at_end = shot(browser)
            assert at_end.shape == (600, 800, 3)
            assert np.mean(np.any(at_end < 235, axis=-1)) > 0.02  # not blank
            # The robot's pixels: those that change when it is hidden (the tool path, drawn up
            # to the pose shown, is hidden in every shot so that it does not count).
            browser.evaluate("redresViewer.toggle('paths', false)")
            at_end = shot(browser)
            robot_off(browser, True)
            without = shot(browser)
            robot_off(browser, False)
            robot_at_end = np.any(np.abs(at_end - without) > 24, axis=-1)
            assert robot_at_end.sum() > 1500, robot_at_end.sum()  # drawn, and large
            # Move the slider as a user does: set its value and fire its input event.
            browser.evaluate(
                "(() => { const s = document.getElementById('pose'); s.value = '0';"
                " s.dispatchEvent(new Event('input')); })()"
            )
            assert browser.evaluate("redresViewer.state.pose") == 0
            status = browser.evaluate("document.getElementById('status').textContent")
            assert status.startswith("pose 0 /"), status
            robot_at_start = np.any(np.abs(shot(browser) - without) > 24, axis=-1)
            assert robot_at_start.sum() > 1500
            moved = np.mean(robot_at_start != robot_at_end)
            assert moved > 0.002, moved  # the robot is elsewhere at pose 0
            # Nothing but the page itself was asked for.
            assert browser.requests == [page.as_uri()], browser.requests
    finally:
        browser.close()


TOY_URDF = """<?xml version="1.0"?>
<robot name="toy">
  <link name="base"/>
  <link name="upper"><visual><origin xyz="0 0 0.15"/>
    <geometry><box size="0.05 0.05 0.3"/></geometry></visual></link>
  <link name="fore"><visual>
    <geometry><mesh filename="package://toy/meshes/forearm.stl"/></geometry></visual></link>
  <link name="wrist"><visual><geometry><sphere radius="0.03"/></geometry></visual></link>
  <link name="tool">
    <visual><geometry><mesh filename="missing.stl"/></geometry></visual>
    <visual><origin xyz="0 0 0.01"/><geometry><box size="0.02 0.02 0.02"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="fore"/><child link="wrist"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="wrist"/><child link="tool"/>
    <origin xyz="0 0 0.05"/></joint>
</robot>
"""

TOY_SCENARIO = """name = "toy"
[robot]
kind = "urdf"
file = "toy.urdf"
base_link = "base"
tip_link = "tool"
initial_joints = [0.0, 0.5, 0.5]
[path]
kind = "circle"
center = [0.3, 0.0, 0.5]
normal = [1.0, 0.0, 0.0]
radius = 0.05
start_direction = [0.0, 0.0, 1.0]
steps = 4
tool_direction = [1.0, 0.0, 0.0]
[tolerance]
position = 0.001
orientation_deg = 0.5
[[obstacles]]
kind = "sphere"
center = [0.25, 0.18, 0.56]
radius = 0.05
[clearance]
min_distance = 0.02
link_radii = [0.04, 0.04, 0.03]
"""


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory: pytest.TempPathFactory):
    """A 3-joint URDF arm with box, sphere and STL visuals (one mesh file missing), 3 poses."""
    import trimesh

    from redres.plots.data import geometry
    from redres.scenario.file import load_scenario

    root = tmp_path_factory.mktemp("toy")
    (root / "meshes").mkdir()
    cylinder = trimesh.creation.cylinder(radius=0.03, height=0.3, sections=12)
    cylinder.apply_translation([0.0, 0.0, 0.15])
    cylinder.export(root / "meshes" / "forearm.stl")
    (root / "toy.urdf").write_text(TOY_URDF)
    (root / "toy.toml").write_text(TOY_SCENARIO)
    scenario = load_scenario(root / "toy.toml")
    trajectory = np.array([[0.0, 0.5, 0.5], [0.3, 0.6, 0.4], [0.6, 0.7, 0.3]])
    return root, geometry(scenario, trajectory)


def test_urdf_visuals_are_drawn_in_the_frames_they_move_with(toy_run) -> None:
    """Boxes, spheres and STL meshes of <visual>, package:// resolved; a missing file counted."""
    import base64

    import trimesh

    from redres.viewer.scene import COLLISION, build_scene

    root, geo = toy_run
    trajectory = geo.trajectory
    scene = build_scene([("toy", geo)])
    assert scene["visuals_missed"] == 1  # missing.stl
    visuals = [p for p in scene["parts"] if p["group"] == "robot" and p["shape"] != "capsule"]
    by_shape = {(p["shape"], p["frame"]): p for p in visuals if p["shape"] != "sphere"}
    upper, mesh, tool = by_shape[("box", 1)], by_shape[("mesh", 2)], by_shape[("box", 3)]
    vertices = np.frombuffer(base64.b64decode(mesh["vertices"]), dtype="<f4").reshape(-1, 3)
    faces = np.frombuffer(base64.b64decode(mesh["faces"]), dtype="<u4").reshape(-1, 3)
    stored = trimesh.load(root / "meshes" / "forearm.stl", force="mesh")
    assert faces.shape[0] == mesh["n_faces"] == 4 * 12  # sides, and the two end caps
    np.testing.assert_allclose(vertices, stored.vertices, atol=1e-5)
    np.testing.assert_array_equal(faces, stored.faces)
    frames = np.array(scene["runs"][0]["frames"])
    for i in range(trajectory.shape[0]):
        # The upper arm's box sits half-way between joints 1 and 2 at every pose.
        centre = (homogeneous(frames[i, 1]) @ np.array(upper["local"]).reshape(4, 4))[:3, 3]
        np.testing.assert_allclose(centre, (geo.joints[i, 1] + geo.joints[i, 2]) / 2, atol=1e-4)
        # The tool's box: the fixed joint's 5 cm plus its own 1 cm beyond joint 3.
        placed = homogeneous(frames[i, 3]) @ np.array(tool["local"]).reshape(4, 4)
        rotation = homogeneous(frames[i, 3])[:3, :3]
        expected = geo.joints[i, 3] + rotation @ np.array([0.0, 0.0, 0.06])
        np.testing.assert_allclose(placed[:3, 3], expected, atol=1e-4)
    capsules = [p for p in scene["parts"] if p["group"] == "collision" and p["shape"] == "capsule"]
    assert capsules and all(tuple(p["color"]) == COLLISION for p in capsules)  # an overlay now


def test_an_obstacle_kind_the_page_cannot_draw_is_named(spatial_run: Path) -> None:
    import dataclasses
    from types import SimpleNamespace

    from redres.viewer.scene import spatial_frames, spatial_parts

    geo = load_geometry(spatial_run)
    _, problem = spatial_frames(geo)
    odd = SimpleNamespace(kind="torus", center=(0.0, 0.0, 0.5), radius=0.1)
    problem = dataclasses.replace(problem, obstacles=(*problem.obstacles, odd))
    parts, missed, not_drawn = spatial_parts(geo, problem)
    assert not_drawn == ["torus"] and missed == 0
    assert [p["shape"] for p in parts if p["group"] == "obstacle"] == ["sphere"]


class Square:
    """A stand-in for a polygon obstacle: what the pictures ask of shapes other than circles."""

    kind = "polygon"

    def __init__(self, center: tuple[float, float], half: float) -> None:
        self.c, self.h = np.array(center), half

    @property
    def vertices(self) -> np.ndarray:
        """The corners, counter-clockwise (the verifier's polygon distance reads them)."""
        return self.outline()[:4]

    def outline(self, offset: float = 0.0) -> np.ndarray:
        h = self.h + offset  # (the true grown square has rounded corners; enough here)
        return self.c + np.array([[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]])

    def segment_clearance(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        t = np.linspace(0.0, 1.0, 2001)
        points = start[..., None, :] + t[:, None] * (end - start)[..., None, :]
        outside = np.maximum(np.abs(points - self.c) - self.h, 0.0)
        return np.min(np.linalg.norm(outside, axis=-1), axis=-1)  # points outside only


def test_a_polygon_obstacle_is_an_extruded_outline_and_counts_for_the_links(
    planar_run: Path,
) -> None:
    import base64
    import dataclasses

    from redres.viewer.scene import planar_parts

    geo = load_geometry(planar_run)
    square = Square((0.2, 0.0), 0.03)
    scenario = dataclasses.replace(geo.scenario, obstacles=(square,))
    joints = geo.joints
    sampled = [square.segment_clearance(joints[:, k], joints[:, k + 1]) for k in range(4)]
    exact = link_clearances(joints, (square,))
    # The stand-in's sampling says 0 where a link enters the square; the verifier's distance
    # is signed there (minus the depth).
    assert np.any(exact < 0.0) and np.any(exact > 0.0)
    np.testing.assert_allclose(np.maximum(exact, 0.0), np.stack(sampled, 1), atol=1e-4)
    parts = planar_parts(dataclasses.replace(geo, scenario=scenario))
    (body,) = [p for p in parts if p["group"] == "obstacle"]
    (shell,) = [p for p in parts if p["group"] == "shell"]
    assert body["shape"] == shell["shape"] == "mesh"
    assert body["n_faces"] == 2 * 4 + 2 * 2  # four sides, two caps of two triangles
    corners = np.frombuffer(base64.b64decode(shell["vertices"]), dtype="<f4").reshape(-1, 3)
    np.testing.assert_allclose(np.max(corners[:, :2], axis=0), [0.245, 0.045], atol=1e-6)
