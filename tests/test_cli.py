"""The command line: listing, showing, and errors as one line with exit code 2."""

from __future__ import annotations

import importlib.util
import json
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

from redres.cli import main


def test_scenarios_and_show(capsys) -> None:
    assert main(["scenarios"]) == 0
    assert "paper-circle" in capsys.readouterr().out
    assert main(["show", "paper-circle"]) == 0
    assert "[robot]" in capsys.readouterr().out
    assert main(["methods"]) == 0
    assert "pattern_search" in capsys.readouterr().out


def test_version_comes_from_the_package_metadata(capsys) -> None:
    with pytest.raises(SystemExit) as caught:
        main(["--version"])
    assert caught.value.code == 0
    assert capsys.readouterr().out == f"redres {metadata.version('redres')}\n"
    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert metadata.version("redres") == pyproject["project"]["version"]


@pytest.mark.parametrize(
    "argv,expected",
    [
        (["run", "missing.toml"], "error: missing.toml: <file>: no such file"),
        (["run", "--method", "pattern_serch"], "did you mean 'pattern_search'?"),
        (["show", "nope"], "error: unknown scenario 'nope'"),
        (["frobnicate"], "error: argument command: invalid choice"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv, expected, capsys) -> None:
    with pytest.raises(SystemExit) if argv == ["frobnicate"] else _no_raise() as caught:
        code = main(argv)
    if caught is not None and isinstance(caught, pytest.ExceptionInfo):
        code = caught.value.code
    err = capsys.readouterr().err
    assert code == 2
    assert expected in err
    assert err.count("\n") == 1


class _no_raise:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def test_unknown_option_in_scenario_file(tmp_path: Path, capsys) -> None:
    from redres.scenario.file import builtin_text

    text = builtin_text("paper-circle") + "\n[solver.options]\nmesh_expansoin = 2.0\n"
    path = tmp_path / "bad.toml"
    path.write_text(text.replace("[solver]\n", "[solver]\n", 1))
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert "mesh_expansoin" in err and "mesh_expansion" in err
    assert not (tmp_path / "out").exists()


def test_unusable_out_folder_is_one_line_and_exit_2(tmp_path: Path, capsys) -> None:
    not_a_folder = tmp_path / "file.txt"
    not_a_folder.write_text("x")
    assert main(["run", "paper-circle", "--out", str(not_a_folder)]) == 2
    err = capsys.readouterr().err
    assert "exists and is not a folder" in err and err.count("\n") == 1
    assert main(["compare", "paper-circle", "--out", str(not_a_folder / "sub")]) == 2
    assert "cannot create the folder" in capsys.readouterr().err


def test_compare_with_an_empty_method_list_is_refused(tmp_path: Path, capsys) -> None:
    assert main(["compare", "paper-circle", "--methods", ",", "--out", str(tmp_path)]) == 2
    assert "no method names given" in capsys.readouterr().err


def _line_after(lines: list[str], prefix: str) -> str:
    return lines[next(i for i, line in enumerate(lines) if line.startswith(prefix)) + 1]


def test_methods_say_which_extra_they_need_and_whether_it_is_here(capsys, monkeypatch) -> None:
    assert main(["methods"]) == 0
    lines = capsys.readouterr().out.splitlines()
    genetic = _line_after(lines, "genetic (")
    assert genetic.startswith("    needs redres[ga] (pymoo")
    assert genetic.endswith(": installed") == (importlib.util.find_spec("pymoo") is not None)
    assert _line_after(lines, "pattern_search (").startswith("    faster with redres[fast] (numba")
    for name in ("self_motion (", "dynamic_programming ("):
        assert _line_after(lines, name).startswith("    faster with redres[fast] (numba")
    assert _line_after(lines, "sampled_dynamic_programming (").startswith(
        "    needs redres[urdf] (yourdfpy"
    )
    assert not _line_after(lines, "slsqp (").startswith("    ")  # core dependencies only
    assert lines[-1].startswith("spatial (URDF) scenarios: needs redres[urdf] (yourdfpy")
    monkeypatch.setitem(sys.modules, "pymoo", None)  # as if the extra were not installed
    assert main(["methods"]) == 0
    genetic = _line_after(capsys.readouterr().out.splitlines(), "genetic (")
    assert genetic.endswith(": not installed: pip install 'redres[ga]'")


def test_method_extras_match_the_registry_and_pyproject() -> None:
    from redres.core.kinds import KIND_MODULES
    from redres.extras import URDF
    from redres.methods.registry import METHODS, method_extras

    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    extras = pyproject["project"]["optional-dependencies"]
    declared = [e for name in METHODS for e in method_extras(name)]
    declared += [e for _, kind_extras, _ in KIND_MODULES.values() for e in kind_extras]
    assert URDF in declared
    for extra in declared:
        packages = [requirement.split(">")[0].split("=")[0] for requirement in extras[extra.name]]
        assert extra.package in packages, (extra.name, extra.package)
    assert method_extras("slsqp") == ()


def test_an_edited_copy_of_a_builtin_gets_its_own_result_folder(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    from .helpers import paper_text

    monkeypatch.chdir(tmp_path)
    Path("my.toml").write_text(paper_text(steps=3))  # keeps name = "paper-circle"
    assert main(["run", "my.toml", "--method", "gradient_projection"]) == 0
    assert main(["compare", "my.toml", "--methods", "gradient_projection"]) == 0
    assert main(["run", "--method", "gradient_projection"]) == 0  # the built-in itself
    capsys.readouterr()
    folders = sorted(p.name for p in Path("results").iterdir())
    assert folders == ["my-compare", "my-gradient_projection", "paper-circle-gradient_projection"]
    poses = [
        json.loads((Path("results") / name / "summary.json").read_text())["poses"]
        for name in ("my-gradient_projection", "paper-circle-gradient_projection")
    ]
    assert poses == [3, 120]


def test_methods_name_lists_every_option_with_default_and_description(capsys) -> None:
    import dataclasses

    from redres.methods.options import describe_options
    from redres.methods.registry import METHODS

    for name, method in METHODS.items():
        options = describe_options(method.options_type)
        fields = [f.name for f in dataclasses.fields(method.options_type)]
        assert [o.name for o in options] == fields, name  # every option has a default
        for option in options:
            assert option.description, f"{name}.{option.name} has no description"
            assert ":math:" not in option.description and "``" not in option.description
    assert main(["methods", "gradient_projection"]) == 0
    out = capsys.readouterr().out
    assert "  gain = 0.02\n" in out and "  influence_distance = (unset)\n" in out
    assert "      k of the null-space term" in out
    assert main(["methods", "gradient_projectoin"]) == 2
    assert "did you mean 'gradient_projection'" in capsys.readouterr().err


def test_a_failed_run_piped_into_a_closed_reader_still_exits_1(tmp_path: Path) -> None:
    import subprocess

    from tests.helpers import paper_text

    text = paper_text(steps=2).replace("radius = 0.03", "radius = 0.3", 1)  # the path's, 1st
    assert "radius = 0.3\n" in text
    path = tmp_path / "far.toml"
    path.write_text(text)
    argv = [sys.executable, "-m", "redres", "run", str(path), "--method", "gradient_projection"]
    process = subprocess.Popen(  # the method's own failure: past the check before the solve
        [*argv, "--out", str(tmp_path / "out"), "--no-check-reachability"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert process.stdout is not None and process.stderr is not None
    process.stdout.close()  # like `| head -0`: the reader is gone before anything is printed
    err = process.stderr.read().decode()
    assert process.wait(timeout=120) == 1, err
    assert "BrokenPipeError" not in err and "Traceback" not in err
    assert (tmp_path / "out" / "summary.json").is_file()
