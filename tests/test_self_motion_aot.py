"""self_motion's kernels compiled ahead of time: no numba at run time, the same bytes.

The build test compiles the module (numba.pycc, about 30 s) into a temporary cache folder and
solves paper-circle in a fresh process that uses it: numba must stay unimported and the
trajectory must equal the JIT's to the last bit.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from redres.solvers.self_motion import aot, aot_build


def test_a_call_the_module_was_not_compiled_for_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    def compiled(*args: object) -> None:
        raise TypeError("no matching signature")

    monkeypatch.setattr(aot, "_MODULE", SimpleNamespace(score=compiled))
    calls = []
    wrapped = aot.exported("score", lambda *args: calls.append(args))
    wrapped(1, 2)
    assert calls == [(1, 2)]


def test_nothing_is_served_without_a_build(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("REDRES_CACHE_DIR", str(tmp_path))
    assert aot.load() is None
    assert aot.module_name().startswith("redres_self_motion_")


def test_a_cache_turned_off_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("REDRES_CACHE_DIR", "off")
    monkeypatch.setenv("REDRES_AOT_BUILD", "1")
    monkeypatch.setattr(aot, "_MODULE", False)
    notices: list[str] = []
    assert aot.ensure_built(notice=notices.append) is None
    assert notices == []
    assert list(tmp_path.iterdir()) == []  # no folder named "off" in the working directory


def _solve_in_a_fresh_process(cache: Path) -> dict:
    code = (
        "import json, sys, redres\n"
        "p = redres.build_problem(redres.load_scenario('paper-circle'))\n"
        "r = redres.resolve(p, 'self_motion')\n"
        "print(json.dumps({'numba': 'numba' in sys.modules, 'q': r.trajectory.tolist()}))\n"
    )
    env = {**os.environ, "REDRES_CACHE_DIR": str(cache)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    ).stdout
    return json.loads(out)  # type: ignore[no-any-return]


@pytest.mark.skipif(aot._installed("numba") == "absent", reason="compiling needs numba")
def test_the_ahead_of_time_module_gives_the_jit_bytes_without_numba(tmp_path: Path) -> None:
    jit = _solve_in_a_fresh_process(tmp_path / "empty")
    assert jit["numba"] is True
    path = aot_build.build(tmp_path / "built")
    assert path.is_file()
    ahead = _solve_in_a_fresh_process(tmp_path / "built")
    assert ahead["numba"] is False
    assert ahead["q"] == jit["q"]  # floats from JSON: equal lists are equal bits


def _cli_run(cache: Path, out: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "REDRES_CACHE_DIR": str(cache), "REDRES_AOT_BUILD": "1"}
    command = [sys.executable, "-m", "redres", "run", "paper-circle", "--method", "self_motion"]
    return subprocess.Popen(
        [*command, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


@pytest.mark.skipif(aot._installed("numba") == "absent", reason="compiling needs numba")
def test_concurrent_first_runs_build_the_module_once_and_later_runs_load_it(
    tmp_path: Path,
) -> None:
    cache = tmp_path / "cache"
    runs = [_cli_run(cache, tmp_path / f"first{k}") for k in range(2)]
    outputs = [run.communicate(timeout=1800) for run in runs]
    assert [run.returncode for run in runs] == [0, 0], [err for _, err in outputs]
    notices = sum(err.count(aot.BUILD_NOTICE) for _, err in outputs)
    assert notices == 1  # one built it, the other waited for it
    built = [p.name for p in cache.iterdir()]
    assert any(name.startswith(aot.module_name() + ".") for name in built)
    assert not any(name.endswith((".lock", ".failed")) or name.startswith(".") for name in built)
    # The result folders hold no compiled module: it lives in the cache only.
    assert not any(p.suffix == ".so" for k in range(2) for p in (tmp_path / f"first{k}").iterdir())
    later = _solve_in_a_fresh_process(cache)
    assert later["numba"] is False
    first = json.loads((tmp_path / "first0" / "summary.json").read_text())
    assert first["status"] == "success"
