"""The package as a library: a fast import, nothing printed unless asked, one error
family."""

import inspect
import subprocess
import sys

import vertexflow as vf
from vertexflow.config import RunConfig


def test_import_does_not_load_the_optional_heavy_parts():
    code = ("import sys, vertexflow; "
            "print(sorted(m for m in ('matplotlib', 'meshio', 'imageio_ffmpeg', 'tqdm') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    assert callable(vf.draw_tissue) and vf.plot.write_movie is vf.write_movie  # loaded on use


def test_the_library_prints_nothing_unless_asked(tmp_path, capsys):
    vf.start_run(RunConfig(cells=100, steps=200, seed=1), tmp_path / "q.h5")
    vf.resume_run(tmp_path / "q.h5", steps=300)
    out, err = capsys.readouterr()
    assert out == "" and err == ""
    for function in (vf.start_run, vf.resume_run, vf.Simulation.run, vf.prepare_stress_free):
        progress = inspect.signature(function).parameters["progress"].default
        assert progress is False, function


def test_every_error_class_is_a_vertexflow_error():
    for name in ("ParameterError", "MeshError", "SimulationError", "TrajectoryError"):
        assert issubclass(getattr(vf, name), vf.VertexflowError)
    from vertexflow.errors import FrameIndexError

    assert issubclass(FrameIndexError, (vf.TrajectoryError, IndexError))


#: The rooms from the bottom up: a module may import only from its own room or below.
ROOMS = ("defaults", "errors", "validation", "_version", "_progress", "_kernels", "mesh",
         "tissues", "physics", "analysis", "dynamics", "rheology", "theory", "io", "plot",
         "config", "runner", "sweeps", "cli", "__init__", "__main__")


def test_imports_only_point_down():
    import re
    from pathlib import Path

    package = Path(vf.__file__).parent
    rank = {room: i for i, room in enumerate(ROOMS)}
    upward = []
    for path in package.rglob("*.py"):
        parts = path.relative_to(package).parts
        room = parts[0].removesuffix(".py")
        assert room in rank, f"{room} is not a room of the layout (add it to ROOMS)"
        for m in re.finditer(r"^\s*from (\.+)([\w.]*) import ([\w, ()]+)", path.read_text(), re.M):
            dots, module = len(m.group(1)), m.group(2)
            if dots == 1 and len(parts) > 1:
                target = room  # a module of the same room
            else:
                target = (module or m.group(3)).split(".")[0].split(",")[0].strip()
            if rank.get(target, -1) > rank[room]:
                upward.append(f"{path.relative_to(package)}: {m.group(0).strip()}")
    assert not upward, "imports pointing up:\n" + "\n".join(upward)
