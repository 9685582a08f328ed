"""``compare``: rows re-verified from the files, failing methods keep their rows, the CLI."""

from __future__ import annotations

import csv
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import redres
from redres.cli import main
from redres.compare import CompareRow, compare_methods, format_table, write_comparison
from redres.core.problem import Problem
from redres.core.result import Result
from redres.errors import UnknownNameError
from redres.methods.registry import METHODS, Method, RunSettings
from redres.scenario.file import builtin_text, parse_scenario

FAST = ["gradient_projection", "slsqp"]


def scenario_text(poses: list[list[float]]) -> str:
    """paper-circle with its path replaced by explicit poses."""
    text = builtin_text("paper-circle")
    rows = ", ".join("[" + ", ".join(repr(v) for v in pose) + "]" for pose in poses)
    path = f'[path]\nkind = "poses"\nposes = [{rows}]\n\n'
    return re.sub(r"\[path\]\n.*?\n\n", lambda _: path, text, count=1, flags=re.S)


def paper_poses(count: int) -> list[list[float]]:
    targets = redres.load_scenario("paper-circle").targets[:count]
    return [[float(v) for v in row] for row in targets]


@pytest.fixture
def short_scenario() -> redres.Scenario:
    return parse_scenario(scenario_text(paper_poses(4)), "short.toml")


def unreachable_text() -> str:
    """Pose 3 is 1 m from the base; the arm reaches 0.39 m. The check before the solve is off:
    these tests are of the methods' own failures (tests/test_reachability.py has the check)."""
    text = scenario_text(paper_poses(2) + [[1.0, 0.0, 0.0]])
    return text.replace("[solver]\n", "[solver]\ncheck_reachability = false\n", 1)


@pytest.fixture
def unreachable_scenario() -> redres.Scenario:
    return parse_scenario(unreachable_text(), "far.toml")


def test_rows_come_from_the_written_files(short_scenario, tmp_path: Path) -> None:
    rows = compare_methods(short_scenario, FAST, tmp_path)
    write_comparison(tmp_path, short_scenario, rows)
    for row in rows:
        assert row.success and row.verified and row.reason == ""
        assert row.poses_met == row.poses == 4
        trajectory = redres.results.trajectory.read_trajectory(
            tmp_path / row.method / "trajectory.csv"
        )
        assert row.total_displacement_l1 == pytest.approx(np.abs(np.diff(trajectory, axis=0)).sum())
        assert row.max_position_error_m is not None and row.max_position_error_m <= 1e-3
        assert row.min_clearance_m is not None and row.min_clearance_m >= 0.015
    assert not rows[0].uses_step_box and rows[1].uses_step_box
    data = json.loads((tmp_path / "compare.json").read_text())
    assert data["scenario"] == short_scenario.name
    assert [r["method"] for r in data["rows"]] == FAST
    table = list(csv.DictReader((tmp_path / "compare.csv").read_text().splitlines()))
    assert [r["method"] for r in table] == FAST
    assert float(table[1]["total_displacement_l1"]) == rows[1].total_displacement_l1
    assert "slsqp" in format_table(rows)


def test_a_tampered_trajectory_file_fails_the_reverification(
    short_scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from redres import compare

    def shifted(path):  # what a corrupted file would read back as
        trajectory = redres.results.trajectory.read_trajectory(path)
        trajectory[-1, 0] += 0.05
        return trajectory

    monkeypatch.setattr(compare, "read_trajectory", shifted)
    (row,) = compare_methods(short_scenario, ["slsqp"], tmp_path)
    assert row.status == "success"  # what the run itself reported ...
    assert not row.verified and not row.success  # ... but the file does not pass
    assert row.reason.startswith("re-verification of trajectory.csv failed: pose 4")


def _raising_method(problem: Problem, options: object, settings: RunSettings) -> Result:
    raise RuntimeError("solver exploded")


def test_failed_methods_keep_their_rows(
    unreachable_scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    options_type = METHODS["slsqp"].options_type
    monkeypatch.setitem(
        METHODS, "exploding", Method("exploding", options_type, _raising_method, "raises")
    )
    for name in [m for m in sys.modules if m == "pymoo" or m.startswith("pymoo.")] + ["pymoo"]:
        monkeypatch.setitem(sys.modules, name, None)  # as if the 'ga' extra were missing
    methods = [*FAST, "exploding", "genetic"]
    rows = {row.method: row for row in compare_methods(unreachable_scenario, methods, tmp_path)}
    assert list(rows) == methods
    for name in FAST:
        row = rows[name]
        assert not row.success and row.status == "infeasible" and not row.verified
        assert row.poses_met == 2 and row.poses == 3
        assert "pose 3" in row.reason and "out of reach" in row.reason
        assert row.total_displacement_l1 is not None  # the poses met are still measured
    exploding = rows["exploding"]
    assert exploding.status == "error" and exploding.reason == "RuntimeError: solver exploded"
    assert exploding.total_displacement_l1 is None and exploding.function_evaluations is None
    assert "redres[ga]" in rows["genetic"].reason and rows["genetic"].status == "error"
    write_comparison(tmp_path, unreachable_scenario, list(rows.values()))
    data = json.loads((tmp_path / "compare.json").read_text())
    assert [r["success"] for r in data["rows"]] == [False] * 4
    assert data["rows"][2]["total_displacement_l1"] is None


def test_a_stale_result_is_not_read_as_a_new_one(
    short_scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    compare_methods(short_scenario, ["slsqp"], tmp_path)
    options_type = METHODS["slsqp"].options_type
    monkeypatch.setitem(METHODS, "slsqp", Method("slsqp", options_type, _raising_method, "x"))
    (row,) = compare_methods(short_scenario, ["slsqp"], tmp_path)
    assert row.status == "error"
    assert not (tmp_path / "slsqp" / "trajectory.csv").exists()


def test_unknown_method_is_refused_before_anything_runs(short_scenario, tmp_path: Path) -> None:
    with pytest.raises(UnknownNameError, match="did you mean 'slsqp'"):
        compare_methods(short_scenario, ["gradient_projection", "slsqpp"], tmp_path)
    assert not any(tmp_path.iterdir())


def test_cli_compare_exit_codes(unreachable_scenario, tmp_path: Path, capsys) -> None:
    path = tmp_path / "far.toml"
    path.write_text(unreachable_text())
    out = tmp_path / "cmp"
    # Failing rows are results: the comparison ran, exit 0.
    assert main(["compare", str(path), "--methods", ",".join(FAST), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "gradient_projection" in printed and "failures:" in printed
    assert (out / "compare.csv").is_file() and (out / "compare.json").is_file()
    # Bad input: exit 2, one line, nothing written.
    assert main(["compare", str(path), "--methods", "nope", "--out", str(tmp_path / "x")]) == 2
    assert "unknown method 'nope'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_a_row_without_figures_prints_dashes_and_its_reason() -> None:
    row = CompareRow("m", False, "error", 0, 1, *([None] * 7), False, True, "why not", "d")
    assert json.loads(json.dumps(row.as_dict()))["reason"] == "why not"
    header, line, *rest = format_table([row]).splitlines()
    assert line.split()[:4] == ["m", "NO", "0/1", "-"]
    assert rest == ["failures:", "  m: why not"]
