"""drake_qmpc.run.artifacts: the staged output folder is committed atomically, never
replaces a run unasked, and of two runs to one folder exactly one wins."""

import json
import os
import re
import threading
import time

import pytest

from drake_qmpc.run.artifacts import (
    OutputDirError,
    StagedDir,
    default_out_dir,
    update_latest,
)


def _stage(final, content: str, **kwargs) -> StagedDir:
    stage = StagedDir(final, **kwargs).__enter__()
    (stage.path / "metrics.json").write_text(json.dumps({"run": content}))
    return stage


def _run_of(folder) -> str:
    return json.loads((folder / "metrics.json").read_text())["run"]


def test_staged_dir_leaves_nothing_when_not_committed(tmp_path):
    final = tmp_path / "a" / "b" / "out"
    with pytest.raises(RuntimeError), StagedDir(final) as stage:
        (stage.path / "metrics.json").write_text("{}")
        assert stage.path.parent == final.parent and stage.path.name.startswith(".out.partial")
        raise RuntimeError("simulation failed")
    assert list(tmp_path.iterdir()) == []  # not even the parents it created


def test_an_earlier_run_is_replaced_only_with_overwrite(tmp_path):
    final = tmp_path / "out"
    final.mkdir()
    (final / "metrics.json").write_text(json.dumps({"run": "old"}))
    with pytest.raises(OutputDirError, match=r"holds an earlier run; pass --overwrite"):
        StagedDir(final).__enter__()
    assert _run_of(final) == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]

    with StagedDir(final, overwrite=True) as stage:
        (stage.path / "metrics.json").write_text(json.dumps({"run": "new"}))
        assert stage.commit() == final
    assert _run_of(final) == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging leftovers


def test_an_empty_folder_is_taken_and_a_foreign_one_refused(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    with StagedDir(empty) as stage:
        (stage.path / "metrics.json").write_text(json.dumps({"run": "a"}))
        stage.commit()
    assert _run_of(empty) == "a"

    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("keep me")
    for overwrite in (False, True):
        with pytest.raises(OutputDirError, match="does not hold a qmpc run"):
            StagedDir(foreign, overwrite=overwrite).__enter__()
    assert [p.name for p in foreign.iterdir()] == ["thesis.tex"]

    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OutputDirError, match="cannot write --out"):
        StagedDir(blocker / "out").__enter__()
    with pytest.raises(OutputDirError, match="exists and is not a folder"):
        StagedDir(blocker).__enter__()
    link = tmp_path / "link"
    link.symlink_to(empty)
    with pytest.raises(OutputDirError, match="symbolic link"):
        StagedDir(link, overwrite=True).__enter__()
    assert _run_of(empty) == "a"


def test_a_run_committed_meanwhile_is_not_replaced(tmp_path):
    final = tmp_path / "out"
    first, second = _stage(final, "first"), _stage(final, "second")  # both opened: no run yet
    first.commit()
    with pytest.raises(OutputDirError, match="written by another run meanwhile"):
        second.commit()
    second.__exit__(None, None, None)
    assert _run_of(final) == "first"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("overwrite", [False, True])
def test_of_concurrent_commits_exactly_one_wins(tmp_path, overwrite):
    """Threads opening and committing to one folder at the same time, 20 rounds."""
    n = 4
    for round_ in range(20):
        final = tmp_path / f"out{round_}"
        barrier = threading.Barrier(n)
        won, lost = [], []

        def run(k, final=final, barrier=barrier, won=won, lost=lost):
            with StagedDir(final, overwrite=overwrite) as stage:
                (stage.path / "metrics.json").write_text(json.dumps({"run": str(k)}))
                barrier.wait()
                try:
                    stage.commit()
                    won.append(str(k))
                except OutputDirError:
                    lost.append(str(k))

        threads = [threading.Thread(target=run, args=(k,)) for k in range(n)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        if overwrite:  # each replaces the one before: all succeed, one is left
            assert len(won) == n and not lost
            assert _run_of(final) in won
        else:
            assert len(won) == 1 and len(lost) == n - 1
            assert _run_of(final) == won[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"out{r}" for r in range(20))


def test_a_fresh_folder_gets_a_suffix_when_taken_and_latest_follows(tmp_path):
    out = default_out_dir("stand", "proposed", root=tmp_path / "runs")
    assert out.parent == tmp_path / "runs" / "stand" / "proposed"
    assert re.fullmatch(r"\d{8}-\d{6}", out.name)
    assert abs(time.mktime(time.strptime(out.name, "%Y%m%d-%H%M%S")) - time.time()) < 60
    stages = [_stage(out, str(k), unique=True, option="output folder") for k in range(3)]
    committed = [s.commit() for s in stages]
    assert [p.name for p in committed] == [out.name, f"{out.name}-2", f"{out.name}-3"]
    assert [_run_of(p) for p in committed] == ["0", "1", "2"]
    for p in committed:
        link = update_latest(p)
        assert link == out.parent / "latest" and os.readlink(link) == p.name  # relative
        assert _run_of(link) == _run_of(p)
    assert sorted(p.name for p in out.parent.iterdir()) == sorted(
        [*(p.name for p in committed), "latest"]
    )  # no temporary links left


def test_latest_that_is_not_a_link_is_refused(tmp_path):
    run = tmp_path / "20261215-153012"
    run.mkdir()
    (tmp_path / "latest").mkdir()
    with pytest.raises(OutputDirError, match="not a symbolic link"):
        update_latest(run)
    assert (tmp_path / "latest").is_dir() and not (tmp_path / "latest").is_symlink()


def _dead_pid() -> int:
    """A process id no process has (one just ended)."""
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    return int(proc.stdout)


def test_overwrite_replaces_a_run_folder_holding_only_what_a_run_writes(tmp_path):
    final = tmp_path / "out"
    (final / "proposed").mkdir(parents=True)
    for name in ("summary.json", "replay.html", "x_y_yaw.png"):
        (final / name).write_text("{}")
    for name in ("metrics.json", "log.npz", "scenario.yaml", "estimation.png"):
        (final / "proposed" / name).write_text("{}")
    for notes in (final / "notes.txt", final / "proposed" / "mine.png"):
        notes.write_text("keep me")
        for overwrite in (False, True):
            with pytest.raises(OutputDirError) as info:
                StagedDir(final, overwrite=overwrite).__enter__()
            assert str(info.value) == (
                f"--out {final} holds {notes.relative_to(final)}, which a run does not write; "
                "move it away first (--overwrite replaces a run's own files only)")
        assert notes.read_text() == "keep me"
        notes.unlink()
    (final / "convex").mkdir()  # a controller's folder, empty
    stage = _stage(final, "new", overwrite=True)
    (final / "notes.txt").write_text("added while the run ran")
    with pytest.raises(OutputDirError, match="holds notes.txt"):
        stage.commit()
    stage.__exit__(None, None, None)
    (final / "notes.txt").unlink()
    with StagedDir(final, overwrite=True) as stage:
        (stage.path / "metrics.json").write_text(json.dumps({"run": "new"}))
        stage.commit()
    assert _run_of(final) == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_what_a_killed_run_left_is_removed_by_the_next_run(tmp_path, caplog):
    dead, alive = _dead_pid(), os.getpid()
    staged = tmp_path / f".out.partial-{dead}-abc_123"
    staged.mkdir()
    (staged / "metrics.json").write_text("{}")
    aside = tmp_path / f".earlier.old-{dead}-x1y2z3"  # killed while replacing "earlier"
    (aside / "earlier").mkdir(parents=True)
    (aside / "earlier" / "metrics.json").write_text(json.dumps({"run": "earlier"}))
    link = tmp_path / f".latest-{dead}-123456"
    link.symlink_to("nowhere")
    running = tmp_path / f".other.partial-{alive}-k9k9k9"  # this process's: in use
    running.mkdir()
    old_style = tmp_path / ".older.partial-q1w2e3r4"  # no process id: reported only
    old_style.mkdir()
    with StagedDir(tmp_path / "out") as stage:
        (stage.path / "metrics.json").write_text(json.dumps({"run": "new"}))
        assert stage.path.name.startswith(f".out.partial-{alive}-")
        stage.commit()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["out", "earlier", running.name, old_style.name])
    assert _run_of(tmp_path / "earlier") == "earlier"  # put back: its replacement never came
    messages = [r.getMessage() for r in caplog.records]
    assert f"removed {staged} (left by a run that was killed: process {dead})" in messages
    assert any(m.startswith(f"{old_style}: left by an interrupted run") for m in messages)
