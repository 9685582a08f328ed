"""The verifier's own batched forward kinematics against yourdfpy's scene graph (a second
implementation): every link's pose, at seeded random configurations, on the robots of
example-robot-data and of the built-in scenarios, and on a small URDF written here with a
continuous, a prismatic, a fixed and a mimic joint and a branch off the chain."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from redres.errors import UnsupportedRobotError
from redres.spatial.verify_kinematics import VerifierKinematics

yourdfpy = pytest.importorskip("yourdfpy")

ROOT = Path(__file__).resolve().parents[1]
BUILT_IN = [
    ROOT / "src/redres/scenarios/robots/panda.urdf",
    ROOT / "src/redres/scenarios/robots/ur5/ur5_robot.urdf",
    ROOT / "benchmarks/data/ur5_torch.urdf",
    ROOT / "tests/data/ur10_robot.urdf",
]
ERD = (
    "ur_description/urdf/ur5_robot.urdf",
    "ur_description/urdf/ur10_robot.urdf",
    "panda_description/urdf/panda.urdf",
)

SMALL = """<?xml version="1.0"?>
<robot name="small">
  <link name="world"/><link name="base"/><link name="a"/><link name="b"/><link name="c"/>
  <link name="tip"/><link name="finger"/><link name="twin"/><link name="side"/>
  <joint name="mount" type="fixed">
    <parent link="world"/><child link="base"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.3 -0.2 1.1"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.4"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="a"/><child link="b"/>
    <origin xyz="0.05 0 0.1" rpy="0.2 0 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-0.2" upper="0.4" effort="1" velocity="1"/>
  </joint>
  <joint name="bend" type="revolute">
    <parent link="b"/><child link="c"/>
    <axis xyz="1 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="c"/><child link="tip"/><origin xyz="0 0 0.15"/>
  </joint>
  <joint name="grip" type="prismatic">
    <parent link="tip"/><child link="finger"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/>
  </joint>
  <joint name="grip_twin" type="prismatic">
    <parent link="tip"/><child link="twin"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/>
    <mimic joint="grip" multiplier="-1.5" offset="0.01"/>
  </joint>
  <joint name="side_spin" type="revolute">
    <parent link="a"/><child link="side"/><origin xyz="0 0.1 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="bend" multiplier="0.5" offset="-0.2"/>
  </joint>
</robot>
"""


def _erd_files() -> list[Path]:
    try:
        files = metadata.files("example-robot-data") or []
    except metadata.PackageNotFoundError:
        return []
    return [Path(str(f.locate())) for f in files if str(f).endswith(ERD)]


def _load(path: Path) -> object:
    return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)


def _worst_difference(model: object, base: str, chain: list[str], rows: np.ndarray) -> float:
    """Largest entry of |ours - yourdfpy's| over every link's pose and every row [m or 1]."""
    poses = VerifierKinematics(model, base, chain).link_poses(rows)
    links = [link.name for link in model.robot.links]  # type: ignore[attr-defined]
    assert set(links) <= set(poses)
    worst = 0.0
    for i, q in enumerate(rows):
        model.update_cfg(dict(zip(chain, (float(v) for v in q), strict=True)))  # type: ignore[attr-defined]
        for link in links:
            reference = model.get_transform(link, base)  # type: ignore[attr-defined]
            worst = max(worst, float(np.max(np.abs(poses[link][i] - reference))))
    return worst


def _random_rows(model: object, chain: list[str], rng: np.random.Generator) -> np.ndarray:
    joints = {j.name: j for j in model.robot.joints}  # type: ignore[attr-defined]
    columns = []
    for name in chain:
        limit = joints[name].limit
        if limit is None or limit.lower is None or joints[name].type == "continuous":
            columns.append(rng.uniform(-2 * np.pi, 2 * np.pi, 25))
        else:
            columns.append(rng.uniform(limit.lower, limit.upper, 25))
    return np.stack(columns, axis=1)


@pytest.mark.parametrize("path", BUILT_IN + _erd_files(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_link_poses_equal_yourdfpy_on_the_robots(path: Path) -> None:
    model = _load(path)
    chain = [j.name for j in model.actuated_joints]
    rng = np.random.default_rng(11)
    links = [link.name for link in model.robot.links]
    for base in (model.base_link, links[len(links) // 2]):  # the root, and a link inside the tree
        assert _worst_difference(model, base, chain, _random_rows(model, chain, rng)) < 1e-12


def test_example_robot_data_robots_are_covered() -> None:
    if not _erd_files():
        pytest.skip("example-robot-data is not installed")
    assert len(_erd_files()) == 3


def test_continuous_prismatic_fixed_and_mimic_joints(tmp_path: Path) -> None:
    path = tmp_path / "small.urdf"
    path.write_text(SMALL)
    model = _load(path)
    chain = ["spin", "slide", "bend", "grip"]
    rows = _random_rows(model, chain, np.random.default_rng(5))
    for base in ("world", "base", "c", "twin"):
        assert _worst_difference(model, base, chain, rows) < 1e-12


def test_joints_off_the_chain_stay_at_zero(tmp_path: Path) -> None:
    """A chain without ``grip``: the finger stays put, the twin sits at the mimic's offset."""
    path = tmp_path / "small.urdf"
    path.write_text(SMALL)
    model = _load(path)
    chain = ["spin", "slide", "bend"]
    rows = _random_rows(model, chain, np.random.default_rng(6))
    poses = VerifierKinematics(model, "tip", chain).link_poses(rows)
    assert np.allclose(poses["finger"], np.eye(4), rtol=0.0, atol=1e-15)
    assert np.allclose(poses["twin"][:, :3, 3], [0.0, -0.01, 0.0], rtol=0.0, atol=1e-15)
    assert _worst_difference(model, "world", chain, rows) < 1e-12


def test_one_row_and_no_rows(tmp_path: Path) -> None:
    path = tmp_path / "small.urdf"
    path.write_text(SMALL)
    kinematics = VerifierKinematics(_load(path), "world", ["spin", "slide", "bend", "grip"])
    assert kinematics.link_poses(np.zeros(4))["tip"].shape == (1, 4, 4)
    assert kinematics.link_poses(np.zeros((0, 4)))["tip"].shape == (0, 4, 4)


def test_a_mimic_or_floating_joint_in_the_chain_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "small.urdf"
    path.write_text(SMALL)
    model = _load(path)
    with pytest.raises(UnsupportedRobotError, match="mimic joint 'grip_twin'"):
        VerifierKinematics(model, "world", ["spin", "slide", "bend", "grip_twin"])
    path.write_text(SMALL.replace('name="spin" type="continuous"', 'name="spin" type="floating"'))
    with pytest.raises(UnsupportedRobotError, match="'spin' of type 'floating'"):
        VerifierKinematics(_load(path), "world", ["spin", "slide", "bend"])


def test_the_links_asked_for_come_with_their_ancestors_only(tmp_path: Path) -> None:
    path = tmp_path / "small.urdf"
    path.write_text(SMALL)
    chain = ["spin", "slide", "bend", "grip"]
    kinematics = VerifierKinematics(_load(path), "c", chain)
    rows = np.random.default_rng(7).uniform(-1.0, 1.0, (9, 4))
    every = kinematics.link_poses(rows)
    some = kinematics.link_poses(rows, ["tip"])
    assert set(some) == {"world", "base", "a", "b", "c", "tip"}
    for link, poses in some.items():
        assert np.array_equal(poses, every[link])
