"""Results on disk are written atomically, as a set: an interrupted, killed or concurrent
write leaves the previous set or the whole new one, never a mix.

Each test here failed on main before the fix it guards.
"""


import pytest
from rig_files import listing, short_rig_file

from compressor_control.rigs import van_helvoirt_2007


def test_an_interrupted_write_leaves_the_previous_set_untouched(tmp_path, monkeypatch, capsys):
    from compressor_control import cli

    out = tmp_path / "out"
    config = short_rig_file(tmp_path)
    assert cli.main(["simulate", str(config), "--out", str(out)]) == 0
    before = {name: (out / name).read_bytes() for name in listing(out)}
    assert list(before) == ["rig.csv", "rig.npz"]

    def interrupted(*args, **kwargs):  # Ctrl-C while the NPZ is written, after the CSV
        raise KeyboardInterrupt

    from compressor_control.calibration import records

    monkeypatch.setattr(records.np, "savez", interrupted)  # the writer the CLI uses
    config.write_text(config.read_text().replace("speed = 15723.0", "speed = 19512.0"))
    assert cli.main(["simulate", str(config), "--out", str(out)]) == 130
    assert capsys.readouterr().err.strip().count("\n") == 0  # one line
    assert listing(out) == ["rig.csv", "rig.npz"]  # no temporary or partial file
    assert {name: (out / name).read_bytes() for name in listing(out)} == before


def test_a_set_that_would_replace_a_folder_is_refused_whole(tmp_path, capsys):
    """The second file's move failed (rig.npz a folder) and left the new rig.csv beside the
    old results: every target is checked before the commit."""
    from compressor_control import cli

    out = tmp_path / "out"
    config = short_rig_file(tmp_path)
    assert cli.main(["simulate", str(config), "--out", str(out)]) == 0
    before = (out / "rig.csv").read_bytes()
    (out / "rig.npz").unlink()
    (out / "rig.npz").mkdir()
    config.write_text(config.read_text().replace("speed = 15723.0", "speed = 19512.0"))
    assert cli.main(["simulate", str(config), "--out", str(out)]) == 1
    assert "rig.npz is a folder" in capsys.readouterr().err
    assert listing(out) == ["rig.csv", "rig.npz"] and (out / "rig.csv").read_bytes() == before


KILLED_WHILE_MOVING = """
import os, sys
from compressor_control import _atomic, cli
moves = []
rename = os.rename
def replace(src, dst):
    if os.path.dirname(os.fspath(dst)) == sys.argv[2]:  # not numba's cache files
        moves.append(dst)
        if len(moves) == 2:
            os._exit(9)  # SIGKILL-like: no cleanup, between the set's two moves
    rename(src, dst)
os.replace = replace
sys.exit(cli.main(["simulate", sys.argv[1], "--out", sys.argv[2]]))
"""


def test_a_set_killed_while_its_files_move_is_completed_by_the_next_reader(tmp_path):
    """A kill between the two moves left a CSV of one run beside an NPZ of another (961 vs 81
    samples): the set is committed by one rename, and whoever comes next finishes it."""
    import subprocess
    import sys

    from compressor_control import _atomic, cli
    from compressor_control.calibration import read_record

    out = tmp_path / "out"
    assert cli.main(["simulate", str(short_rig_file(tmp_path, t_final=1.0)), "--out",
                     str(out)]) == 0
    longer = short_rig_file(tmp_path, t_final=3.0)
    run = subprocess.run([sys.executable, "-c", KILLED_WHILE_MOVING, str(longer), str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 9, run.stderr
    assert _atomic.PENDING in listing(out)  # committed, not yet in place
    csv, npz = read_record(out / "rig.csv"), read_record(out / "rig.npz")
    assert listing(out) == ["rig.csv", "rig.npz"]
    assert csv.time[-1] == npz.time[-1] == 3.0 and csv.time.size == npz.time.size


def test_ctrl_c_while_a_set_commits_completes_it_and_says_so(tmp_path, monkeypatch, capsys):
    """It completed the set but printed "no results written"."""
    import os
    import signal

    from compressor_control import _atomic, cli
    from compressor_control.calibration import read_record

    commit = _atomic._commit

    def interrupted(staging, directory):
        os.kill(os.getpid(), signal.SIGINT)  # held back until the set is in place
        commit(staging, directory)

    monkeypatch.setattr(_atomic, "_commit", interrupted)
    out = tmp_path / "out"
    assert cli.main(["simulate", str(short_rig_file(tmp_path)), "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert f"the complete results in {out} were written" in err and "no results" not in err
    assert listing(out) == ["rig.csv", "rig.npz"]
    assert read_record(out / "rig.npz").time[-1] == 2.0


def test_a_result_set_appears_whole_with_normal_permissions(tmp_path):
    import os

    from compressor_control import _atomic

    out = tmp_path / "out"
    stale = out / f"{_atomic.STAGING}killed"  # a killed run's staging folder
    stale.mkdir(parents=True)
    (stale / "rig.csv").write_text("partial")
    with _atomic.file_set(out) as staging:
        (staging / "a.csv").write_text("1")
        (staging / "a.npz").write_bytes(b"2")
        assert listing(out) == [staging.name]  # nothing visible before the end
    assert listing(out) == ["a.csv", "a.npz"]  # the stale folder is gone too
    umask = os.umask(0)
    os.umask(umask)
    assert (out / "a.csv").stat().st_mode & 0o777 == 0o666 & ~umask


def test_a_set_written_inside_another_joins_it(tmp_path):
    # save_rig into a command's staging folder: the inner set must not wait for the outer's
    # lock (it deadlocked once) and its file must appear with the outer set, not before.
    from compressor_control import _atomic
    from compressor_control.config import save_rig
    from compressor_control.config.load import RunSettings

    out = tmp_path / "out"
    with _atomic.file_set(out) as staging:
        (staging / "REPORT.md").write_text("report")
        save_rig(staging / "fitted.toml", van_helvoirt_2007(), RunSettings(1.0, 15723.0, 0.5,
                                                                           {}))
        assert listing(out) == [staging.name]
    assert listing(out) == ["REPORT.md", "fitted.toml"]


def test_result_sets_of_two_runs_commit_one_after_the_other(tmp_path):
    """Two runs into one folder: the second waits for the first's commit (a lock on the
    folder), so the files of one set are never mixed with the other's."""
    import threading

    from compressor_control import _atomic

    out = tmp_path / "out"
    out.mkdir()
    committed = threading.Event()

    def run():
        with _atomic.file_set(out) as staging:
            (staging / "a.csv").write_text("second")
            (staging / "a.npz").write_text("second")
        committed.set()

    with _atomic._locked(out, blocking=True):  # a first run, committing
        worker = threading.Thread(target=run)
        worker.start()
        assert not committed.wait(0.5)
        assert not (out / "a.csv").exists()
    worker.join(5.0)
    assert committed.is_set() and (out / "a.npz").read_text() == "second"


def test_a_failed_paper_study_leaves_no_figures_without_their_report(tmp_path, monkeypatch):
    from compressor_control import study

    def broken(*args, **kwargs):
        raise RuntimeError("report failed")

    monkeypatch.setattr(study, "_report", broken)
    with pytest.raises(RuntimeError, match="report failed"):
        study.run_paper_study(tmp_path / "out", record=30.0, log=lambda message: None)
    assert listing(tmp_path / "out") == []
