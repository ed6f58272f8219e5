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
