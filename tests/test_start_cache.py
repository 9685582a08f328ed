"""``initial_joints = "ik"``: the solved start remembered per scenario content (in the process
and in the user's cache folder), checked again before reuse, and written into the copy."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

import redres.scenario.start
from redres.core.cache import user_cache_dir
from redres.runner import run_scenario
from redres.scenario.file import builtin_text, load_scenario, parse_scenario
from redres.scenario.start import meets_pose_1
from redres.scenario.start_cache import forget_starts, start_key

IK_TEXT = (
    builtin_text("paper-circle")
    .replace("initial_joints = [0.72, 5.49, 5.55, 3.93]", 'initial_joints = "ik"')
    .replace("steps = 120", "steps = 6")
)


@pytest.fixture
def counted(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> list[int]:
    """Count the IK searches; a fresh cache folder and an empty memory."""
    monkeypatch.setenv("REDRES_CACHE_DIR", str(tmp_path / "cache"))
    forget_starts()
    calls: list[int] = []
    search = redres.scenario.start.start_solutions

    def counting(*args: object, **kwargs: object) -> object:
        calls.append(1)
        return search(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(redres.scenario.start, "start_solutions", counting)
    yield calls
    forget_starts()


def test_a_second_load_reuses_the_start_from_memory_then_from_disk(
    counted: list[int], tmp_path: Path
) -> None:
    path = tmp_path / "ik.toml"
    path.write_text(IK_TEXT)
    first = load_scenario(path)
    assert len(counted) == 1 and meets_pose_1(first, first.robot.initial_joints)
    assert load_scenario(path).robot.initial_joints == first.robot.initial_joints
    assert len(counted) == 1  # from memory
    forget_starts()  # as a new process would start
    assert load_scenario(path).robot.initial_joints == first.robot.initial_joints
    assert len(counted) == 1  # from the disk copy
    (stored,) = (tmp_path / "cache" / "ik-starts").iterdir()
    assert tuple(json.loads(stored.read_text())["initial_joints"]) == first.robot.initial_joints
    assert not (set(tmp_path.iterdir()) - {path, tmp_path / "cache"})  # nothing beside the file


def test_a_changed_scenario_is_solved_again(counted: list[int], tmp_path: Path) -> None:
    a = parse_scenario(IK_TEXT, source="a.toml")
    changed = IK_TEXT.replace("radius = 0.03", "radius = 0.031")
    b = parse_scenario(changed, source="b.toml")
    assert len(counted) == 2 and a.robot.initial_joints != b.robot.initial_joints
    same = parse_scenario(IK_TEXT, source="c.toml")  # the same content under another name
    assert len(counted) == 2 and same.robot.initial_joints == a.robot.initial_joints
    assert start_key(a) != start_key(b)


def test_a_remembered_start_that_no_longer_meets_pose_1_is_not_used(
    counted: list[int], tmp_path: Path
) -> None:
    scenario = parse_scenario(IK_TEXT, source="a.toml")
    forget_starts()
    (entry,) = (tmp_path / "cache" / "ik-starts").iterdir()
    far = [v + 1.0 for v in scenario.robot.initial_joints]  # a tampered or stale entry
    entry.write_text(json.dumps({"initial_joints": far}))
    again = parse_scenario(IK_TEXT, source="a.toml")
    assert len(counted) == 2
    assert again.robot.initial_joints == scenario.robot.initial_joints
    entry.write_text("not json")  # an unreadable entry is only a miss
    forget_starts()
    assert parse_scenario(IK_TEXT, source="a.toml").robot.initial_joints == (
        scenario.robot.initial_joints
    )


def test_the_disk_copy_can_be_turned_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("REDRES_CACHE_DIR", "off")
    assert user_cache_dir() is None
    monkeypatch.delenv("REDRES_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", "/somewhere")
    assert user_cache_dir() == Path("/somewhere/redres")


def test_the_result_scenario_toml_holds_the_chosen_start(
    counted: list[int], tmp_path: Path
) -> None:
    # The plain spelling and dotted keys: both edited where the value is written.
    for variant in (IK_TEXT, inline_robot(IK_TEXT)):
        path = tmp_path / "ik.toml"
        path.write_text(variant)
        scenario = load_scenario(path)
        out = tmp_path / "out"
        run_scenario(scenario, "gradient_projection", out_dir=out)
        copy = (out / "scenario.toml").read_text()
        written = tomllib.loads(copy)["robot"]["initial_joints"]
        assert tuple(written) == scenario.robot.initial_joints, copy
        reloaded = parse_scenario(copy, source="copy.toml")
        np.testing.assert_array_equal(reloaded.robot.initial_joints, written)


def inline_robot(text: str) -> str:
    """``text`` with its [robot] table written as dotted keys at the top."""
    data = tomllib.loads(text)
    start = text.index("[robot]")
    end = text.index("\n[", start + 1)
    dotted = "".join(f"robot.{key} = {json.dumps(value)}\n" for key, value in data["robot"].items())
    return dotted + text[:start] + text[end + 1 :]
