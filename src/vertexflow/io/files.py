"""Output files: checked before the work, one writer at a time, no stubs, resumed in place.

The one mechanism every writing command goes through (``run``, ``shear``, the activity
ramp; :class:`vertexflow.io.TrajectoryWriter` uses it):

* :func:`check_output` checks an output path before anything expensive runs: its folder
  exists and is writable, it is not a folder or a device, and an existing file is
  replaced only with ``overwrite``, only if it is a vertexflow trajectory that no process
  is writing and that is not an input of the same command.
* :class:`WriteLock` is an exclusive ``flock`` on a hidden lock file beside the trajectory
  (``.run.h5.lock``, holding the writer's process id), held for the whole life of a
  writer and independent of HDF5's own locking (which HDF5 drops in its
  single-writer/multiple-reader mode).  The kernel releases it when the process dies,
  so a killed run never blocks its resume; a stale lock file is reused.
* :class:`StagedFile`: a new trajectory is written to a hidden file in the same folder
  and renamed onto its path once it holds its first frame, so an error (or Ctrl-C)
  before that leaves no stub, and ``--overwrite`` keeps the old file until then.
* :func:`reopen_in_place` reopens a trajectory for appending without replacing it: the
  file keeps its inode, owner, mode, hard links and symlinks.  Symlinks are followed:
  the target is what is written.
"""

from __future__ import annotations

import errno
import fcntl
import os
import shutil
from pathlib import Path

import h5py

from ..errors import TrajectoryError

#: The ``format`` attribute of a vertexflow trajectory.
FORMAT = "vertexflow-trajectory"


def real_path(path) -> Path:
    """``path`` with every symlink resolved (the file that is actually written)."""
    return Path(os.path.realpath(os.fspath(path)))


def _hidden(real: Path, suffix: str) -> Path:
    return real.with_name(f".{real.name}.{suffix}")


def reason(exc: OSError) -> str:
    """The operating system's one-line reason of ``exc`` (e.g. 'No space left on device')."""
    if exc.errno is not None:
        return os.strerror(exc.errno)
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def writable(path) -> bool:
    """Whether ``path`` may be written: the process may write it and its mode has a write
    bit (so that a file or folder made read-only is respected, also by root)."""
    return os.access(path, os.W_OK) and bool(os.stat(path).st_mode & 0o222)


# ---------------------------------------------------------------------- lock
class WriteLock:
    """An exclusive lock on the trajectory ``path`` for one writer (see the module text)."""

    def __init__(self, path):
        self.path = real_path(path)
        self.lock_path = _hidden(self.path, "lock")
        self._fd: int | None = None

    def acquire(self) -> "WriteLock":
        """Take the lock, or raise :class:`TrajectoryError` naming the process that holds it."""
        while True:
            try:
                fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise TrajectoryError(
                    f"cannot create the lock file {str(self.lock_path)!r} ({reason(exc)}); "
                    "write to a folder you can write to"
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                pid = _pid_in(fd)
                os.close(fd)
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise busy(self.path, pid) from None
                raise TrajectoryError(f"cannot lock {str(self.path)!r} ({reason(exc)})") from None
            try:  # its previous holder may have removed the lock file meanwhile
                same = os.stat(self.lock_path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            os.unlink(self.lock_path)
        except OSError:
            pass  # a read-only folder since, or removed by hand: the lock still goes
        os.close(self._fd)
        self._fd = None


def _pid_in(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode().strip()
        return int(text) if text else None
    except (OSError, ValueError):
        return None


def busy(path, pid: int | None) -> TrajectoryError:
    who = f"process {pid}" if pid else "another process"
    return TrajectoryError(
        f"{str(path)!r} is being written by {who}; wait until it ends (or stop it), or "
        "write to another --out"
    )


def writer_of(path) -> int | None:
    """The process id of the vertexflow writer holding ``path`` (0 if unknown), or None."""
    lock_path = _hidden(real_path(path), "lock")
    try:
        fd = os.open(lock_path, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return _pid_in(fd) or 0
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


# ---------------------------------------------------------------------- checks
def open_hdf5(path) -> h5py.File:
    """Open an HDF5 file read-only; a file still (or last) open for writing, i.e. a live or
    killed run, is read in single-writer/multiple-reader mode.  Plain mode is tried first
    because it checks the end of file, so a truncated file fails at once instead of
    hanging.  Raises :class:`TrajectoryError` with a message that says what is wrong."""
    path = Path(path)
    try:
        try:
            return h5py.File(path, "r")
        except OSError as exc:
            if "already open for write" not in str(exc):
                raise
        return h5py.File(path, "r", libver="latest", swmr=True)
    except OSError as exc:
        raise unreadable(path, exc) from None


def unreadable(path, exc: OSError) -> TrajectoryError:
    """The error for a file that HDF5 could not open: missing, a folder, not readable,
    being written, or corrupt."""
    path = Path(path)
    if not path.exists():
        return TrajectoryError(f"no trajectory file at {str(path)!r}; check the path")
    if path.is_dir():
        return TrajectoryError(f"{str(path)!r} is a folder, not a trajectory file; give the file")
    if not os.access(path, os.R_OK):
        return TrajectoryError(f"{str(path)!r} cannot be read (permission denied); make it "
                               "readable (chmod u+r) or read it as its owner")
    pid = writer_of(path)
    if pid is not None:
        return busy(path, pid)
    if _hidden(real_path(path), "resume-copy").exists():
        return TrajectoryError(f"{str(path)!r} was being restored by an interrupted --resume; "
                               "run the same --resume again to finish it")
    if not h5py.is_hdf5(path):
        return TrajectoryError(f"{str(path)!r} is not an HDF5 file, so not a vertexflow "
                               "trajectory; check the path")
    return TrajectoryError(
        f"{str(path)!r} cannot be opened as HDF5 ({reason(exc)}); the file is damaged: "
        "restore a copy or rerun the simulation to a new file"
    )


def is_trajectory(path) -> bool:
    """Whether ``path`` is an HDF5 file with the vertexflow ``format`` attribute."""
    try:
        with open_hdf5(path) as f:
            return f.attrs.get("format") == FORMAT
    except TrajectoryError:
        return False


def check_output(path, overwrite: bool = False, inputs=(), resumable: bool = True) -> Path:
    """Check that a new trajectory may be written to ``path``; return its real path.

    Refused, with what to do: a folder that does not exist or cannot be written; a path
    that is a folder; an existing file without ``overwrite``; with ``overwrite``, a file
    that is not a regular file or not a vertexflow trajectory, one that some process is
    writing, or one of ``inputs`` (the files the same command reads).  ``resumable``: the
    command has ``--resume``, which the "already exists" message then offers.
    """
    given = Path(path)
    real = real_path(given)
    if real.is_dir():
        raise TrajectoryError(f"--out {str(given)!r} is a folder; give a file name, e.g. "
                              f"{str(given / 'run.h5')!r}")
    folder = real.parent
    if not folder.is_dir():
        raise TrajectoryError(f"the folder {str(folder)!r} of --out does not exist; create it "
                              f"first (mkdir -p {folder})")
    if not (writable(folder) and os.access(folder, os.X_OK)):
        raise TrajectoryError(f"the folder {str(folder)!r} is not writable; choose an --out "
                              "in a folder you can write to")
    if not (real.exists() or given.is_symlink()):
        return real
    if not overwrite:
        hint = ", or continue it with --resume" if resumable else ""
        raise TrajectoryError(f"{str(given)!r} already exists; choose another --out, replace "
                              f"it with --overwrite{hint}")
    if not real.is_file():
        raise TrajectoryError(f"--out {str(given)!r} is not a regular file; --overwrite "
                              "replaces only vertexflow trajectories: choose another --out")
    for source in inputs:
        if source is not None and Path(source).exists() and os.path.samefile(source, real):
            raise TrajectoryError(f"--out {str(given)!r} is also an input of this command "
                                  f"({str(source)!r}); write to another --out")
    pid = writer_of(real)
    if pid is not None:
        raise busy(given, pid)
    if not is_trajectory(real):
        raise TrajectoryError(f"--out {str(given)!r} exists and is not a vertexflow "
                              "trajectory; --overwrite replaces only those: choose another "
                              "--out or remove the file yourself")
    return real


def check_writable(path) -> Path:
    """Check that the trajectory ``path`` exists and may be appended to; its real path."""
    real = real_path(path)
    if not real.exists():
        raise TrajectoryError(f"no trajectory file at {str(path)!r} to continue; check --out")
    if real.is_dir():
        raise TrajectoryError(f"--out {str(path)!r} is a folder, not a trajectory file")
    if not writable(real):
        raise TrajectoryError(f"{str(path)!r} is read-only, so it cannot be continued; make "
                              f"it writable (chmod u+w {real}) or continue a copy")
    return real


# ---------------------------------------------------------------------- staging, resuming
class StagedFile:
    """A new file written under a hidden name in its folder, renamed onto ``real`` by
    :meth:`promote` (atomic), or removed by :meth:`discard`."""

    def __init__(self, real: Path):
        self.real = real
        self.tmp = _hidden(real, f"{os.getpid()}.partial")
        self.promoted = False
        for stale in real.parent.glob(f".{real.name}.*.partial"):  # left by killed runs
            pid = stale.name[len(real.name) + 2:-len(".partial")]
            if pid.isdigit() and not _alive(int(pid)):
                stale.unlink(missing_ok=True)

    def promote(self) -> None:
        os.replace(self.tmp, self.real)
        self.promoted = True

    def discard(self) -> None:
        if not self.promoted:
            self.tmp.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def reopen_in_place(real: Path) -> h5py.File:
    """Open the trajectory ``real`` (checked with :func:`check_writable`, locked) for
    appending, in place.

    A cleanly closed file is opened directly.  A writer killed in HDF5's
    single-writer/multiple-reader mode leaves the file marked "open for writing", which
    HDF5 refuses to reopen for writing; the file is still readable, so it is copied to a
    hidden file in its folder and the copy is written back into the same file (same inode,
    owner and mode), then removed.  If that is interrupted, the next resume finishes it
    from the copy.
    """
    copy = _hidden(real, "resume-copy")
    if copy.exists():
        _copy_back(copy, real)
    try:
        return h5py.File(real, "r+", libver="latest")
    except OSError as exc:
        if "already open for write" not in str(exc):
            raise unreadable(real, exc) from None
    partial = _hidden(real, "resume-copy.partial")
    src = open_hdf5(real)
    try:
        with h5py.File(partial, "w", libver="latest") as dst:
            dst.attrs.update(dict(src.attrs))
            for group in src:
                src.copy(src[group], dst, name=group)
        with open(partial, "rb") as f:
            os.fsync(f.fileno())
        os.replace(partial, copy)
    except OSError as exc:
        partial.unlink(missing_ok=True)
        raise TrajectoryError(f"{str(real)!r} could not be prepared for resuming "
                              f"({reason(exc)}); the file is unchanged") from None
    finally:
        src.close()
    _copy_back(copy, real)
    return h5py.File(real, "r+", libver="latest")


def _copy_back(copy: Path, real: Path) -> None:
    try:
        with open(copy, "rb") as src, open(real, "r+b") as dst:
            shutil.copyfileobj(src, dst, 1 << 20)
            dst.truncate()
            dst.flush()
            os.fsync(dst.fileno())
    except OSError as exc:
        raise TrajectoryError(
            f"{str(real)!r} could not be rewritten for resuming ({reason(exc)}); a complete "
            f"copy is kept in {str(copy)!r}, which the next --resume restores"
        ) from None
    copy.unlink()
