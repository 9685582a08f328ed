"""The user's entries in a result folder are never moved, deleted or overwritten, and the folder
itself (its inode, mode and owner) is never replaced, whatever instant a run is stopped at.

Each user entry is checked by its inode and its status-change time: a ``rename`` (even away and
back) changes the latter, so "not moved" is checked, not only "still there".
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import redres
from redres.cli import main
from redres.results import staging
from redres.results.folder import MANIFEST, ResultFolder
from redres.results.folder_lock import process_alive

from .helpers import paper_text

SRC = str(Path(redres.__file__).parents[1])


def make_user_files(folder: Path, count: int) -> dict[str, tuple[int, int, int]]:
    """``count`` files of the user's in ``folder`` (some in sub-folders, some hidden, some with
    names a run's files use elsewhere); returns ``{relative path: (inode, ctime, size)}``."""
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for k in range(count):
        if k % 10 == 0:
            name = f"data/part-{k // 1000}/n{k:05d}.txt"
        elif k % 10 == 1:
            name = f".hidden-{k:05d}"
        else:
            name = f"note-{k:05d}.txt"
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"user file {k}\n")
        names.append(name)
    everything = snapshot(folder)
    return {name: everything[name] for name in names}


def snapshot(folder: Path) -> dict[str, tuple[int, int, int]]:
    """``{relative path: (inode, ctime [ns], size)}`` of every file below ``folder``."""
    found = {}
    for root, _dirs, files in os.walk(folder):
        for name in files:
            info = os.lstat(os.path.join(root, name))
            found[os.path.relpath(os.path.join(root, name), folder)] = (
                info.st_ino,
                info.st_ctime_ns,
                info.st_size,
            )
    return found


def assert_untouched(folder: Path, before: dict[str, tuple[int, int, int]]) -> None:
    """Every file of ``before`` is where it was, never renamed nor rewritten."""
    now = snapshot(folder)
    lost = [name for name in before if name not in now]
    changed = [name for name in before if name in now and now[name] != before[name]]
    assert not lost, f"{len(lost)} of {len(before)} user files gone, e.g. {lost[:3]}"
    assert not changed, f"{len(changed)} user files moved or rewritten, e.g. {changed[:3]}"


def _run(out: Path, method: str = "gradient_projection", steps: int = 6) -> int:
    return main(["run", _scenario(out.parent, steps), "--method", method, "--out", str(out)])


def _scenario(folder: Path, steps: int) -> str:
    path = folder / f"paper-{steps}.toml"
    if not path.exists():  # the paper's first poses, or its whole circle in more of them
        text = paper_text(steps=steps)
        if steps > 120:
            text = text.replace("step_deg = 3.0", f"step_deg = {360 / steps}")
        path.write_text(text)
    return str(path)


def test_a_run_never_deletes_the_users_inputs_report_or_data_folder(tmp_path: Path) -> None:
    out = tmp_path / "project"
    (out / "inputs").mkdir(parents=True)
    (out / "inputs" / "mine.csv").write_text("my data\n")
    (out / "report.html").write_text("<p>my own report</p>")
    (out / "data").mkdir()
    (out / "data" / "poses.csv").write_text("not the scenario's poses\n")
    (out / "data" / "other.txt").write_text("mine\n")
    before = snapshot(out)
    scenario = tmp_path / "in" / "s.toml"
    targets = redres.load_scenario("paper-circle").targets[:3]
    (tmp_path / "in" / "data").mkdir(parents=True)
    rows = "".join(f"{float(x)!r},{float(y)!r},{float(p)!r}\n" for x, y, p in targets)
    (tmp_path / "in" / "data" / "poses.csv").write_text("x,y,phi\n" + rows)
    text = paper_text(steps=3)
    head, _, tail = text.partition("[path]")
    scenario.write_text(
        head + '[path]\nkind = "poses"\nfile = "data/poses.csv"\n' + tail[tail.index("\n[") :]
    )
    for method in ("gradient_projection", "slsqp"):  # a first run, then a run over it
        assert main(["run", str(scenario), "--method", method, "--out", str(out)]) == 0
        assert_untouched(out, before)
    copy = (out / "scenario.toml").read_text()
    assert 'file = "inputs-2/poses.csv"' in copy  # the user holds both data/ and inputs/
    again = ResultFolder(out).read(need_summary=True)[0]
    assert (again.targets == redres.load_scenario(scenario).targets).all()


def test_a_users_summary_in_a_folder_never_written_by_redres_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "project"
    out.mkdir()
    (out / "summary.json").write_text('{"my": "figures"}')
    before = snapshot(out)
    assert _run(out) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "summary.json: not written by redres" in err
    assert_untouched(out, before)
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


def test_redres_files_of_an_earlier_run_go_but_only_those(tmp_path: Path) -> None:
    out = tmp_path / "res"
    (out).mkdir()
    (out / "arm.png").write_bytes(b"the user's own picture, there before any run")
    assert _run(out) == 0
    (out / "joints.png").write_bytes(b"drawn by redres plot after the run")
    before = snapshot(out)
    assert _run(out, "slsqp") == 0
    assert not (out / "joints.png").exists()
    assert (out / "arm.png").read_bytes().startswith(b"the user's own")
    assert_untouched(out, {k: v for k, v in before.items() if k == "arm.png"})
    manifest = json.loads((out / MANIFEST).read_text())
    assert "arm.png" in manifest["users"] and "trajectory.csv" in manifest["entries"]


def test_the_folders_own_mode_owner_and_inode_are_kept(tmp_path: Path) -> None:
    out = tmp_path / "private"
    out.mkdir()
    os.chmod(out, 0o700)
    before = os.stat(out)
    for method in ("gradient_projection", "slsqp"):
        assert _run(out, method) == 0
        after = os.stat(out)
        assert stat.S_IMODE(after.st_mode) == 0o700
        assert (after.st_ino, after.st_uid, after.st_gid) == (
            before.st_ino,
            before.st_uid,
            before.st_gid,
        )


def test_a_symlinked_out_stays_a_link_and_its_targets_files_stay(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "real"
    before = make_user_files(target, 20)
    link = tmp_path / "link"
    link.symlink_to(target, target_is_directory=True)
    assert _run(link) == 0
    assert _run(link, "slsqp") == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert (target / "trajectory.csv").is_file()
    assert_untouched(target, before)
    # A failed write says the folder keeps its previous files: it must be true.
    kept = snapshot(target)
    real = staging.write_file

    def full_disk(path: Path, data: bytes) -> None:
        if path.name == "steps.csv":
            raise OSError(28, "No space left on device", str(path))
        real(path, data)

    monkeypatch.setattr(staging, "write_file", full_disk)
    capsys.readouterr()
    assert _run(link, "gradient_projection") == 3
    err = capsys.readouterr().err
    assert "the folder keeps its previous files" in err and err.count("\n") == 1
    assert link.is_symlink()
    assert snapshot(target) == kept


_KILLED_AT_RENAME = textwrap.dedent(
    """
    import os, sys
    sys.path.insert(0, {src!r})
    import redres.runner
    redres.runner.CHECKPOINT_INTERVAL_S = 0.0
    calls = [0]
    real_rename, real_replace = os.rename, os.replace

    def counted(real):
        def rename(a, b, *args, **kwargs):
            calls[0] += 1
            if calls[0] == {at}:
                os._exit(137)  # as a SIGKILL: no handler, no cleanup
            return real(a, b, *args, **kwargs)
        return rename

    os.rename, os.replace = counted(real_rename), counted(real_replace)
    from redres.cli import main
    main({argv!r})
    """
)


@pytest.mark.parametrize("at", [2, 5, 9, 14])
def test_a_kill_at_any_rename_of_a_checkpoint_loses_no_user_file(tmp_path: Path, at: int) -> None:
    out = tmp_path / "res"
    assert _run(out, steps=4) == 0  # an earlier result, then the user's files beside it
    before = make_user_files(out, 300)
    argv = ["run", _scenario(tmp_path, 400), "--method", "gradient_projection", "--out", str(out)]
    script = _KILLED_AT_RENAME.format(src=SRC, at=at, argv=argv)
    child = subprocess.run([sys.executable, "-c", script], capture_output=True, timeout=120)
    assert child.returncode == 137, child.stderr.decode()[-400:]
    assert_untouched(out, before)
    assert _run(out, steps=4) == 0  # the next run into the folder (which sweeps what was left)
    assert_untouched(out, before)
    assert not [p for p in out.iterdir() if p.name.startswith(".redres-staging")]
    assert not [p for p in tmp_path.iterdir() if ".redres-staging" in p.name]


_CHILD_RUN = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {src!r})
    import redres.runner
    redres.runner.CHECKPOINT_INTERVAL_S = 0.0  # a checkpoint after every pose it can
    from redres.cli import run_main
    sys.argv = ["redres", *{argv!r}]
    run_main()
    """
)


def _consistent_or_absent(out: Path) -> None:
    """The run files, once any unfinished installation is completed, are one run's set."""
    folder = ResultFolder(out)
    folder.settle()
    assert not staging.pending(out)
    if not folder.trajectory_file.exists():
        return
    trajectory = folder.read_trajectory()
    steps = (out / "steps.csv").read_text().splitlines()[1:]
    summary = json.loads((out / "summary.json").read_text())
    assert len(trajectory) - 1 == len(steps) == summary["solved_poses"]


def test_signals_at_random_instants_of_runs_lose_or_move_no_user_file(tmp_path: Path) -> None:
    """SIGINT, SIGTERM and SIGKILL at random instants of runs into a folder holding 10,000
    user files (and an earlier result): none of them is lost, moved or rewritten, the folder
    keeps its inode and mode, and its run files are always one run's set.

    Quick profile: 12 instants (a few seconds per instant on a loaded 2-core machine). The long
    profile, 200 instants, runs with ``REDRES_LONG_SIGNAL_TEST=1``::

        REDRES_LONG_SIGNAL_TEST=1 python -m pytest -q -s tests/test_user_entries.py -k random

    and prints how many instants landed in each phase (``-s`` shows it).
    """
    import signal

    import numpy as np

    instants = 200 if os.environ.get("REDRES_LONG_SIGNAL_TEST") == "1" else 12
    rng = np.random.default_rng(20261218)
    out = tmp_path / "res"
    assert _run(out, steps=4) == 0
    before = make_user_files(out, 10_000)
    folder_before = os.stat(out)
    argv = ["run", _scenario(tmp_path, 200), "--method", "gradient_projection"]
    argv += ["--out", str(out)]
    script = _CHILD_RUN.format(src=SRC, argv=argv)
    signals = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)
    seen = {"journal left": 0, "finished": 0, "stopped": 0, "killed": 0}
    for k in range(instants):
        sig = signals[k % 3]
        child = subprocess.Popen(
            [sys.executable, "-c", script], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
        )
        try:
            child.wait(timeout=float(rng.uniform(0.05, 2.0)))
        except subprocess.TimeoutExpired:
            child.send_signal(sig)
        _, err = child.communicate(timeout=60)
        code = child.returncode
        seen["finished" if code == 0 else "killed" if code == -9 else "stopped"] += 1
        seen["journal left"] += staging.pending(out)
        assert_untouched(out, before)
        if code in (130, 0):  # (a signal during the interpreter's own start-up is not ours)
            assert b"Traceback" not in err, err.decode()[-600:]
        after = os.stat(out)
        assert (after.st_ino, after.st_mode) == (folder_before.st_ino, folder_before.st_mode)
        _consistent_or_absent(out)
    print(f"\n{instants} instants: {seen}")
    assert_untouched(out, before)


def test_a_read_only_file_system_exits_3(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import errno

    real_mkdir = Path.mkdir

    def read_only(self: Path, *args: object, **kwargs: object) -> None:
        if self.name == "res":
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(self))
        real_mkdir(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(Path, "mkdir", read_only)
    assert _run(tmp_path / "res") == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Read-only file system" in err


def test_a_folder_on_a_read_only_mount_exits_3(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mount = tmp_path / "ro"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)])
    if made.returncode != 0:
        pytest.skip("mounting a tmpfs needs root")
    try:
        (mount / "res").mkdir()
        subprocess.run(["mount", "-o", "remount,ro", str(mount)], check=True)
        argv = ["run", _scenario(tmp_path, 4), "--method", "gradient_projection"]
        assert main([*argv, "--out", str(mount / "res")]) == 3
        assert "Read-only file system" in capsys.readouterr().err
    finally:
        subprocess.run(["umount", str(mount)], check=False)


def test_plot_does_not_draw_over_a_users_picture(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "res"
    out.mkdir()
    (out / "joints.png").write_bytes(b"the user's own picture")
    assert _run(out) == 0
    capsys.readouterr()
    assert main(["plot", str(out), "--no-gif"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "joints.png: not written by redres" in err
    assert (out / "joints.png").read_bytes() == b"the user's own picture"


def test_what_an_older_versions_staging_sibling_stranded_is_put_back(tmp_path: Path) -> None:
    """Older versions swapped the whole folder with a sibling ``.NAME.redres-staging-PID`` and
    moved the user's entries back one by one; a kill left some there. The next run puts back
    what the folder lacks and removes the sibling only when what is left is redres's."""
    out = tmp_path / "res"
    assert _run(out) == 0
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True
    )
    pid = int(dead.stdout)
    sibling = tmp_path / f".res.redres-staging-{pid}"
    sibling.mkdir()
    (sibling / "stranded.txt").write_text("mine")
    (sibling / "trajectory.csv").write_text("an older run's\n")  # the folder has its own
    other = tmp_path / f".res.redres-staging-{pid + 1}"
    other.mkdir()
    (other / "notes.txt").write_text("mine too")
    (out / "notes.txt").write_text("a newer file of the same name")
    if process_alive(pid + 1):
        pytest.skip("the pid after a finished process's is in use")
    assert _run(out, "slsqp") == 0
    assert (out / "stranded.txt").read_text() == "mine"
    assert not sibling.exists()
    assert (other / "notes.txt").read_text() == "mine too"  # not redres's, and the folder has one
    assert (out / "notes.txt").read_text() == "a newer file of the same name"


def test_ctrl_c_during_the_renames_waits_for_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import signal

    folder = tmp_path / "f"
    folder.mkdir()
    real = staging._apply

    def signalled(target: Path, journal: dict[str, object]) -> None:
        # raise_signal delivers in this thread now; os.kill may reach another thread of the
        # test process, whose handler call the main thread may run only after the block ended
        signal.raise_signal(signal.SIGINT)  # lands between the journal and the renames
        real(target, journal)

    monkeypatch.setattr(staging, "_apply", signalled)
    # Python's own SIGINT handler, whatever the runner inherited: a shell starts a background
    # job with SIGINT ignored, and then no Ctrl-C is delivered, rightly, held back or not.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            staging.install(folder, {"a.txt": b"1", "b/c.txt": b"2"}, ["a.txt", "b"], ())
    finally:
        signal.signal(signal.SIGINT, previous)
    assert (folder / "a.txt").read_bytes() == b"1" and (folder / "b" / "c.txt").is_file()
    assert not staging.pending(folder)
    assert sorted(p.name for p in folder.iterdir()) == ["a.txt", "b"]
