"""Sweeps on real Dask clusters: a `dask scheduler` with two `dask worker` processes, one
killed mid-sweep; a LocalCluster sweep interrupted and resumed; an invalid point.  Each
gives the Dataset of a serial run with the same seeds."""

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import xarray as xr

from vertexflow.sweeps import load_sweep, open_results, run_sweep

from conftest import run_cli
from tiny import serial_dataset, write_tiny

DASK = [sys.executable, "-m", "distributed.cli"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(condition, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def records(folder: Path) -> list:
    return sorted((folder / "points").glob("*.json")) if (folder / "points").exists() else []


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return serial_dataset(tmp_path_factory.mktemp("serial"))


def assert_same(ds, serial):
    """Equal values, statuses and attributes (the trajectories' paths differ)."""
    xr.testing.assert_identical(ds, serial)
    assert set(ds["status"].values.ravel()) == {"done"}


def start(command, log: Path, processes: list) -> subprocess.Popen:
    out = open(log, "w")
    proc = subprocess.Popen(command, stdout=out, stderr=open(str(log) + ".err", "w"),
                            start_new_session=True)
    processes.append(proc)
    return proc


@pytest.fixture
def cluster(tmp_path, request):
    """(address, log folder) of a scheduler and two workers (each below its nanny, as
    `dask worker` starts them) on 127.0.0.1."""
    processes = []

    def stop():  # each process was started in its own session: end its whole group
        for proc in processes:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)

    request.addfinalizer(stop)
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path / "logs"
    logs.mkdir()
    start([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
           "--port", str(port), "--dashboard-address", ":0", "--no-show"],
          logs / "scheduler", processes)
    for k in range(2):
        start([sys.executable, "-m", "distributed.cli.dask_worker", address, "--host",
               "127.0.0.1", "--nthreads", "1", "--no-dashboard", "--name", f"w{k}"],
              logs / f"worker{k}", processes)
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(2, timeout=60)
    return address, logs


def numba_cache() -> dict:
    """The numba disk cache of vertexflow's kernels: file -> modification time."""
    import vertexflow

    root = Path(vertexflow.__file__).parent
    return {p: p.stat().st_mtime_ns for p in root.glob("**/__pycache__/*.nb[ic]")}


def test_a_killed_worker_changes_nothing(tmp_path, cluster, serial, capsys):
    from distributed import Client

    address, logs = cluster
    cache = numba_cache()  # filled by the serial run in this process
    sweep_file = write_tiny(tmp_path)
    out = tmp_path / "sweep"
    result = {}
    thread = threading.Thread(target=lambda: result.update(
        cli=run_cli(capsys, "sweep", sweep_file, "--out", out, "--scheduler", address, "--quiet")))
    with Client(address, timeout="30s") as client:
        pids = client.run(os.getpid)  # worker address -> its process (below the nanny)
        victim = next(a for a, w in client.scheduler_info()["workers"].items() if w["name"] == "w0")
        thread.start()
        wait_for(lambda: records(out) and client.processing().get(victim), 120,
                 "a finished point and a task on w0")
        n_before = len(records(out))
        os.kill(pids[victim], signal.SIGKILL)  # mid-task
        thread.join(180)
        code, stdout, err = result["cli"]
        assert code == 0, err
        assert n_before < 8 and "done: 8 of 8 points, 0 failed" in stdout
        client.wait_for_workers(2, timeout=60)  # the nanny replaced the worker
        assert pids[victim] not in client.run(os.getpid).values()
    assert_same(open_results(out), serial)
    for k in range(2):  # workers do not print
        assert (logs / f"worker{k}").read_text() == ""
    if os.environ.get("NUMBA_DISABLE_JIT") != "1":
        assert cache and numba_cache() == cache  # no worker compiled (and cached) a kernel


def test_an_interrupted_local_sweep_resumes_to_the_same_dataset(tmp_path, serial):
    sweep_file = write_tiny(tmp_path)
    out = tmp_path / "sweep"
    proc = subprocess.Popen([sys.executable, "-m", "vertexflow", "sweep", sweep_file, "--out",
                             str(out), "--workers", "1", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: len(records(out)) >= 2, 120, "two finished points")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    partial = open_results(out)  # written when interrupted
    done = {p.name: p.stat().st_mtime_ns for p in records(out)}
    assert 2 <= partial.attrs["n_done"] < 8
    assert partial.attrs["n_done"] == len(done)
    report = run_sweep(load_sweep(sweep_file), out, workers=1)
    assert report.ran == 8 - len(done) and report.done == 8 and report.failed == 0
    assert {p.name: p.stat().st_mtime_ns for p in records(out) if p.name in done} == done
    assert_same(open_results(out), serial)
    assert run_sweep(load_sweep(sweep_file), out).ran == 0  # all done: nothing runs


INVALID = """\
[run]
steps = 200
record_every = 20
seed = 1

[grid]
init = ["hexagonal", "single"]
cells = [20, 1]

[measure]
window = 1.0
shear_modulus = true
relax = 0.2
shear_window = 0.2
"""


def test_invalid_points_are_reported_and_the_rest_finish(tmp_path, capsys):
    (tmp_path / "bad.toml").write_text(INVALID)
    code, out, err = run_cli(capsys, "sweep", tmp_path / "bad.toml", "--out", tmp_path / "s",
                             "--workers", "1", "--quiet")
    assert code == 0 and "done: 1 of 4 points, 3 failed" in out and "retry" in out
    assert "Compute Failed" not in err
    ds = open_results(tmp_path / "s")
    error = ds["error"].to_pandas()
    assert ds["status"].sel(init="hexagonal", cells=20) == "done"
    assert error.loc["hexagonal", 20] == ""
    assert "but cells = 20" in error.loc["single", 20]  # refused by RunConfig: never run
    # failed in their tasks: no honeycomb of 1 cell; no shear without a periodic box
    assert error.loc["hexagonal", 1].startswith("ParameterError: n_cells = 1 cannot be tiled")
    assert error.loc["single", 1].startswith("ParameterError: shearing needs a periodic box")
    assert set(ds["status"].values.ravel()) == {"done", "failed"}
    assert ds["q"].sel(init="hexagonal", cells=20) > 0
