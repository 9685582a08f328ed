"""Suggestions for mistyped names, and obstacles that swallow the robot or its path."""

from __future__ import annotations

from pathlib import Path

import pytest

from redres.cli import main
from redres.errors import RedresError, ScenarioError, closest_name
from redres.scenario.file import builtin_text, parse_scenario
from tests.helpers import paper_text


@pytest.mark.parametrize(
    ("typed", "meant"),
    [
        ("paper", "paper-circle"),  # a prefix of one built-in
        ("PAPER-CIRCLE", "paper-circle"),  # another case
        ("planar7", "planar7-circle"),
        ("circle-paper", None),  # neither a prefix, a part nor close: nothing suggested
        ("pattern_serch", "pattern_search"),  # a typo
    ],
)
def test_closest_name(typed: str, meant: str | None) -> None:
    valid = ["panda-circle", "paper-circle", "planar7-circle", "pattern_search"]
    assert closest_name(typed, valid) == meant


def test_an_unknown_scenario_gets_a_suggestion(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "paper"]) == 2
    err = capsys.readouterr().err
    assert "unknown scenario 'paper'; did you mean 'paper-circle'?" in err
    assert main(["show", "paper"]) == 2
    assert "did you mean 'paper-circle'?" in capsys.readouterr().err


def test_an_unknown_option_prefix_gets_a_suggestion(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "--set", "max_iteration=3"]) == 2
    assert "did you mean 'max_iterations'?" in capsys.readouterr().err


def test_a_mistyped_urdf_link_gets_a_suggestion(tmp_path: Path) -> None:
    pytest.importorskip("yourdfpy")
    text = builtin_text("panda-circle").replace('"panda_hand_tcp"', '"panda_hand_tpc"')
    with pytest.raises(RedresError, match=r"did you mean 'panda_hand_tcp'\?"):
        parse_scenario(text, source="my.toml")


def paper_with_obstacle(center: str, radius: float) -> str:
    text = builtin_text("paper-circle")
    obstacle = '[[obstacles]]\nkind = "circle"\ncenter = [0.2, 0.0]\nradius = 0.03\n'
    assert obstacle in text
    new = f'[[obstacles]]\nkind = "circle"\ncenter = {center}\nradius = {radius}\n'
    return text.replace(obstacle, new)


def test_an_obstacle_containing_the_base_is_refused_at_load_time() -> None:
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(paper_with_obstacle("[0.2, 0.0]", 15), source="my.toml")
    message = str(caught.value)
    assert message.startswith("my.toml: obstacles[0].radius: the obstacle contains the robot's")
    assert message.endswith("(got 15.0)") and "\n" not in message


def test_an_obstacle_containing_the_whole_path_is_refused_at_load_time() -> None:
    # Around the path's circle (centre (0.2, 0), radius 0.03), clear of the base at the origin.
    with pytest.raises(ScenarioError, match=r"obstacles\[0\]\.radius: .*contains the whole path"):
        parse_scenario(paper_with_obstacle("[0.2, 0.0]", 0.1), source="my.toml")


def test_a_short_path_on_the_obstacle_circle_is_not_refused_by_rounding() -> None:
    # Three poses 5.115 deg apart on the paper's circle: every target is 0.03 m from the
    # obstacle's centre up to the last bits of cos and sin, some a hair inside its radius.
    text = paper_text(3).replace("step_deg = 3.0", "step_deg = 5.115")
    scenario = parse_scenario(text, source="<short>")
    assert scenario.obstacles[0].radius == 0.03


def test_the_paper_obstacle_under_its_path_is_fine() -> None:
    # The paper's end-effector runs on the obstacle's circle: on its surface, not inside it.
    scenario = parse_scenario(builtin_text("paper-circle"), source="<paper>")
    assert scenario.obstacles[0].radius == 0.03
    # A path partly inside an obstacle is a hard problem, not a typo.
    parse_scenario(paper_with_obstacle("[0.23, 0.0]", 0.03), source="<partly inside>")
