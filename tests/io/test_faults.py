"""Fault injection (issue 9): concurrent writers, kill -9 at random points of each writing
command then resume, symlinked, hard-linked and read-only outputs, mid-file corruption,
a full disk, Ctrl-C, and outputs checked before the work.  Writers run as separate
processes (`python -m vertexflow.cli`) where the fault is a process's."""

import hashlib
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest

from vertexflow.cli import main
from vertexflow.config import RunConfig
from vertexflow.errors import TrajectoryError
from vertexflow.io import open_trajectory
from vertexflow.io.files import WriteLock
from vertexflow.runner import resume_run, start_run

from conftest import assert_same_trajectory, run_cli

pytestmark = pytest.mark.slow

SMALL = ["--cells", "100", "--seed", "5", "--quiet"]


def vertexflow(*argv, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "vertexflow.cli", *map(str, argv)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            **kwargs)


def wait_for_frames(path, n, proc, timeout=60.0):
    start = time.monotonic()
    while time.monotonic() - start < timeout:
        assert proc.poll() is None, proc.stderr.read()
        try:
            with open_trajectory(path) as traj:
                if traj.n_frames >= n:
                    return
        except TrajectoryError:
            pass
        time.sleep(0.05)
    raise AssertionError(f"{path} did not get {n} frames in {timeout} s")


def digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture
def live_run(tmp_path):
    """(path, process) of a long `vertexflow run` that is writing its file."""
    path = tmp_path / "live.h5"
    proc = vertexflow("run", "--out", path, "--steps", "100000000", "--frame-every", "100",
                      *SMALL)
    try:
        wait_for_frames(path, 2, proc)
        yield path, proc
    finally:
        proc.kill()
        proc.wait(timeout=30)


# --------------------------------------------------------------------------- 1: one writer
def test_a_second_writer_of_a_live_file_is_refused_naming_the_process(live_run, capsys):
    path, proc = live_run
    for extra in (["--overwrite"], ["--resume", "--steps", "100000000"]):
        code, _, err = run_cli(capsys, "run", "--out", path, *SMALL, *extra)
        assert code == 2, err
        assert f"is being written by process {proc.pid}" in err and "corrupt" not in err
    code, _, err = run_cli(capsys, "shear", "ramp", "--out", path, "--overwrite", "--quiet")
    assert code == 2 and f"process {proc.pid}" in err
    assert proc.poll() is None  # the live run goes on
    with open_trajectory(path) as traj:  # and its file is still its own
        assert traj.params["steps"] == 100000000 and traj.seed == 5


def test_a_live_file_can_be_read(live_run, capsys):
    path, _ = live_run
    code, out, err = run_cli(capsys, "info", path)
    assert code == 0, err


def test_two_writers_in_one_process_are_refused(tmp_path):
    lock = WriteLock(tmp_path / "x.h5").acquire()
    try:
        with pytest.raises(TrajectoryError, match=f"being written by process {os.getpid()}"):
            WriteLock(tmp_path / "x.h5").acquire()
    finally:
        lock.release()
    WriteLock(tmp_path / "x.h5").acquire().release()  # free again
    assert not (tmp_path / ".x.h5.lock").exists()


# --------------------------------------------------------------------------- kill -9, resume
KILL_COMMANDS = {
    "run": (["run", "--steps", "30000", "--frame-every", "500", *SMALL], ["run"]),
    "shear ramp": (["shear", "ramp", "--steps", "0", "--strain-step", "0.01",
                    "--max-strain", "0.3", "--relax", "5", *SMALL], ["shear", "ramp"]),
    "activity-ramp": (["activity-ramp", "--beta-start", "0.2", "--beta-end", "0.26",
                       "--dbeta", "0.003", "--t-relax", "10", *SMALL], ["activity-ramp"]),
}


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    """The uninterrupted file of every command of KILL_COMMANDS."""
    folder = tmp_path_factory.mktemp("references")
    out = {}
    for name, (argv, _) in KILL_COMMANDS.items():
        out[name] = folder / f"{name.replace(' ', '_')}.h5"
        assert main([*argv, "--out", str(out[name])]) == 0
    return out


@pytest.mark.parametrize("name", list(KILL_COMMANDS))
@pytest.mark.parametrize("trial", range(2))
def test_kill_9_at_a_random_point_then_resume_gives_the_uninterrupted_file(
        tmp_path, capsys, references, name, trial):
    argv, command = KILL_COMMANDS[name]
    path = tmp_path / "killed.h5"
    delay = random.Random(f"{name}{trial}").uniform(0.0, 3.0)
    proc = vertexflow(*argv, "--out", path)
    time.sleep(delay)
    proc.kill()
    proc.wait(timeout=30)
    capsys.readouterr()
    if not path.exists():  # killed before its first frame: no stub blocks a new run
        assert [p.name for p in tmp_path.iterdir() if not p.name.startswith(".")] == []
        assert main([*argv, "--out", str(path)]) == 0
    else:
        code = main([*command, "--out", str(path), "--resume", "--quiet"])
        assert code == 0, capsys.readouterr().err
    with open_trajectory(references[name]) as a, open_trajectory(path) as b:
        assert_same_trajectory(a, b)
    assert not (tmp_path / ".killed.h5.lock").exists()


def test_ctrl_c_keeps_the_file_and_says_how_to_continue(tmp_path):
    path = tmp_path / "int.h5"
    proc = vertexflow("run", "--out", path, "--steps", "100000000", "--frame-every", "100",
                      *SMALL)
    wait_for_frames(path, 2, proc)
    start = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - start < 5, "Ctrl-C took too long"
    assert proc.returncode == 130 and "Traceback" not in err
    assert f"continue it with: vertexflow run --out {path} --resume" in err
    with open_trajectory(path) as traj:  # the last record is also the last frame
        assert traj.frame_steps[-1] == traj.observables["step"][-1]


def test_ctrl_c_before_any_file_does_not_offer_resume(tmp_path):
    argv = ["run", "--out", str(tmp_path / "x.h5"), "--cells", "10000", "--quiet"]
    proc = subprocess.Popen(  # says when vertexflow is imported, then runs the command
        [sys.executable, "-c", "import sys, vertexflow.cli as c; print('ready', flush=True); "
         f"sys.exit(c.main({argv!r}))"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(0.5)  # building or preparing the tissue
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err and "--resume" not in err
    assert not (tmp_path / "x.h5").exists()


# --------------------------------------------------------------------------- in-place resume
@pytest.fixture
def half_run(tmp_path):
    """(path, full reference) of a 600-step run stopped at 300 steps."""
    config = RunConfig(cells=100, steps=600, seed=9, record_every=100, frame_every=100)
    start_run(config, tmp_path / "full.h5")
    start_run(config.replace(steps=300), tmp_path / "half.h5")
    return tmp_path / "half.h5", tmp_path / "full.h5"


def test_resume_through_a_symlink_resumes_the_target(tmp_path, half_run):
    path, full = half_run
    link = tmp_path / "link.h5"
    link.symlink_to(path)
    resume_run(link, steps=600)
    assert link.is_symlink() and link.resolve() == path
    with open_trajectory(full) as a, open_trajectory(path) as b:
        assert_same_trajectory(a, b)


def test_resume_keeps_hard_links_owner_and_mode(tmp_path, half_run):
    path, full = half_run
    os.chmod(path, 0o640)
    other = tmp_path / "other.h5"
    os.link(path, other)
    before = os.stat(path)
    resume_run(path, steps=600)
    after = os.stat(path)
    assert (after.st_ino, after.st_mode, after.st_uid) == (before.st_ino, before.st_mode,
                                                            before.st_uid)
    with open_trajectory(full) as a, open_trajectory(other) as b:
        assert_same_trajectory(a, b)


def test_resume_of_a_killed_run_is_in_place(tmp_path, live_run, capsys):
    path, proc = live_run
    proc.kill()
    proc.wait(timeout=30)
    inode = os.stat(path).st_ino
    with open_trajectory(path) as traj:
        target = int(traj.observables["step"][-1]) + 200
    assert main(["run", "--out", str(path), "--resume", "--steps", str(target), "--quiet"]) == 0
    assert os.stat(path).st_ino == inode
    assert [p.name for p in tmp_path.iterdir()] == ["live.h5"]  # no copies, no lock left


def test_resume_of_a_read_only_file_is_refused(tmp_path, half_run, capsys):
    path, _ = half_run
    os.chmod(path, 0o444)
    before = digest(path)
    code, _, err = run_cli(capsys, "run", "--out", path, "--resume", "--steps", "600")
    assert code == 2 and "is read-only" in err and "chmod u+w" in err
    assert digest(path) == before and os.stat(path).st_mode & 0o777 == 0o444


def test_an_interrupted_copy_back_is_finished_by_the_next_resume(tmp_path, half_run):
    path, full = half_run
    copy = tmp_path / ".half.h5.resume-copy"
    shutil.copy(path, copy)
    path.write_bytes(path.read_bytes()[:1000])  # the copy-back was cut short
    resume_run(path, steps=600)
    assert not copy.exists()
    with open_trajectory(full) as a, open_trajectory(path) as b:
        assert_same_trajectory(a, b)


# --------------------------------------------------------------------------- 3, 4, 5: outputs
def test_overwrite_replaces_only_a_trajectory_that_is_not_an_input(tmp_path, half_run, capsys):
    path, _ = half_run
    text = tmp_path / "notes.txt"
    text.write_text("keep me")
    for out, message in ((text, "not a vertexflow trajectory"), (tmp_path, "is a folder"),
                         ("/dev/null", "not a regular file")):
        code, _, err = run_cli(capsys, "run", "--out", out, "--overwrite", *SMALL)
        assert code == 2 and message in err, err
    assert text.read_text() == "keep me"
    before = digest(path)
    for protocol in ("step", "ramp"):
        code, _, err = run_cli(capsys, "shear", protocol, path, "--out", path, "--overwrite",
                               "--quiet")
        assert code == 2 and "is also an input of this command" in err
    assert digest(path) == before


def test_outputs_are_checked_before_the_work(tmp_path, half_run, capsys):
    path, _ = half_run
    folder = tmp_path / "ro"
    folder.mkdir()
    os.chmod(folder, 0o555)
    cases = [["run", "--out", path, "--cells", "100000"],
             ["run", "--out", folder / "x.h5", "--cells", "100000"],
             ["run", "--out", tmp_path / "missing" / "x.h5", "--cells", "100000"],
             ["shear", "ramp", "--out", path, "--cells", "100000"],
             ["activity-ramp", "--out", path, "--cells", "100000"]]
    for argv in cases:
        start = time.monotonic()
        code, _, err = run_cli(capsys, *argv, "--quiet")
        assert code == 2 and time.monotonic() - start < 5, (argv, err)
        assert ("already exists" in err and "--overwrite" in err or "not writable" in err
                or "does not exist" in err), err


def test_an_error_before_the_first_frame_leaves_no_stub(tmp_path, capsys):
    path = tmp_path / "x.h5"
    code, _, err = run_cli(capsys, "run", "--out", path, "--noise", "0.5", "--cells", "100",
                           "--quiet")
    assert code == 2 and "--noise" in err
    assert list(tmp_path.iterdir()) == []
    code, _, err = run_cli(capsys, "run", "--out", path, "--cells", "100", "--steps", "10",
                           "--quiet")
    assert code == 0, err


def test_overwrite_keeps_the_old_file_if_the_new_run_fails_before_its_first_frame(
        tmp_path, half_run, capsys):
    path, _ = half_run
    before = digest(path)
    code, _, err = run_cli(capsys, "run", "--out", path, "--overwrite", "--beta", "1e20",
                           "--noise", "0.5", "--cells", "100", "--quiet")
    assert code == 2 and digest(path) == before


# --------------------------------------------------------------------------- 6: the end
def test_a_blow_up_keeps_the_last_good_state_as_a_record_and_a_frame(tmp_path, capsys):
    path = tmp_path / "b.h5"
    code, _, err = run_cli(capsys, "run", "--out", path, "--beta", "40", "--cells", "100",
                           "--steps", "100000", "--record-every", "10", "--quiet")
    assert code == 2 and "blew up at step" in err and "reduce dt" not in err.lower()
    with open_trajectory(path) as traj:
        assert traj.frame_steps[-1] == traj.observables["step"][-1]
        traj.frame(-1).validate()


# --------------------------------------------------------------------------- 7: checksums
def _damage(path, dataset: str, index: int = -1) -> None:
    with h5py.File(path, "r") as f:
        ds = f[dataset]
        info = ds.id.get_chunk_info(index % ds.id.get_num_chunks())
        offset = info.byte_offset + info.size // 2
    with open(path, "r+b") as f:
        f.seek(offset)
        byte = f.read(1)
        f.seek(offset)
        f.write(bytes([byte[0] ^ 0xFF]))


@pytest.mark.parametrize("dataset", ["frames/positions", "observables/q", "t1/step"])
def test_damaged_bytes_are_reported_by_info_plot_and_resume(tmp_path, t1_run, capsys, dataset):
    _, source = t1_run
    path = tmp_path / "damaged.h5"
    shutil.copy(source, path)
    _damage(path, dataset, index=0)
    for argv in (["info", path], ["plot", path, "-o", tmp_path / "p.png"],
                 ["run", "--out", path, "--resume"]):
        code, _, err = run_cli(capsys, *argv)
        assert code == 2 and f"dataset /{dataset} is damaged" in err, (argv, err)
        assert "Traceback" not in err


# --------------------------------------------------------------------------- 10: a full disk
@pytest.fixture
def small_disk(tmp_path):
    """A 1 MB tmpfs (needs root); skipped where it cannot be mounted."""
    mount = tmp_path / "disk"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)],
                      capture_output=True).returncode:
        pytest.skip("cannot mount a small tmpfs here")
    yield mount
    subprocess.run(["umount", str(mount)], check=True)


def test_a_full_disk_is_one_clear_error_and_the_file_stays_usable(small_disk):
    path = small_disk / "full.h5"
    proc = subprocess.run([sys.executable, "-m", "vertexflow.cli", "run", "--out", str(path),
                           "--steps", "100000", "--frame-every", "100", *SMALL],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "No space left on device" in proc.stderr and "keeps every step up to" in proc.stderr
    kept = int(proc.stderr.split("keeps every step up to ")[1].split(";")[0])
    with open_trajectory(path) as traj:
        assert traj.verify().observables["step"][-1] == kept
        traj.frame(-1).validate()
