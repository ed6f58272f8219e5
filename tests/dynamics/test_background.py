"""The one-thread kernel with vectorized T1 trials (vertexflow._kernels.integrate
.advance_vectorized), compiled on another core while a run steps and taken at a record:
the same flips and positions bit for bit as the kernel that tries flips one by one."""

import os
import subprocess
import sys

import numba
import numpy as np
import pytest

import vertexflow as vf
from vertexflow import defaults
from vertexflow._kernels import integrate
from vertexflow.dynamics import background


def _run(kernel, rule, steps=600, shape="edge"):
    tissue = vf.voronoi(150, seed=4)
    sim = vf.Simulation(tissue, vf.VertexModel(beta=0.45, shape_tensor=shape), t1_rule=rule)
    sim._one_thread = kernel
    sim.run(steps)
    return tissue.positions.copy(), tissue.he_next.copy(), sim.t1.n_total


@pytest.mark.parametrize("rule", ["lengthening", "energy"])
def test_both_kernels_make_the_same_flips_bit_for_bit(rule):
    one_by_one = _run(integrate.advance, rule)
    vectorized = _run(integrate.advance_vectorized, rule)
    assert one_by_one[2] > 5, "too few flips: the test checks little"
    for a, b in zip(one_by_one, vectorized):
        assert np.array_equal(a, b)


def test_a_run_switches_at_a_record_once_compiled_and_nothing_changes(monkeypatch):
    monkeypatch.setattr(defaults, "VECTORIZED_TRIALS_MIN_CELLS", 100)
    tissue = vf.voronoi(150, seed=4)
    sim = vf.Simulation(tissue, vf.VertexModel(beta=0.45), record_every=100)
    sim.run(300)  # its records ask for the kernel: compiled (or loaded) in the background
    background.wait(timeout=120)
    sim.run(300)
    assert sim._one_thread is integrate.advance_vectorized
    monkeypatch.setattr(defaults, "VECTORIZED_TRIALS_MIN_CELLS", 10**9)
    ref = vf.Simulation(vf.voronoi(150, seed=4), vf.VertexModel(beta=0.45), record_every=100)
    ref.run(600)
    assert ref._one_thread is integrate.advance
    assert np.array_equal(ref.tissue.positions, tissue.positions)
    assert ref.t1.n_total == sim.t1.n_total > 5


@pytest.mark.parametrize("cells, rule, shape", [(150, "fixed", "edge"),
                                                (150, "lengthening", "area_inertia"),
                                                (60, "lengthening", "edge")])
def test_runs_the_vectorized_trials_do_not_help_keep_their_kernel(monkeypatch, cells, rule,
                                                                   shape):
    monkeypatch.setattr(defaults, "VECTORIZED_TRIALS_MIN_CELLS", 100)
    sim = vf.Simulation(vf.voronoi(cells, seed=4), vf.VertexModel(beta=0.45, shape_tensor=shape),
                        t1_rule=rule, record_every=50)
    sim.run(300)
    background.wait(timeout=120)
    sim.run(300)
    assert sim._one_thread is integrate.advance


class _Unbuildable:
    """A kernel whose compilation fails."""

    __name__ = "unbuildable"
    overloads: dict = {}

    def compile(self, signature):
        raise RuntimeError("this kernel does not compile")


def test_a_run_stops_asking_for_a_kernel_whose_compilation_failed(monkeypatch):
    monkeypatch.setattr(defaults, "VECTORIZED_TRIALS_MIN_CELLS", 100)
    monkeypatch.setattr(integrate, "advance_vectorized", _Unbuildable())
    asked = []
    ready = background.ready
    monkeypatch.setattr(background, "ready", lambda *a: asked.append(1) or ready(*a))
    sim = vf.Simulation(vf.voronoi(150, seed=4), vf.VertexModel(beta=0.45), record_every=50)
    sim.run(100)
    background.wait(timeout=60)
    assert background.failed(integrate.advance_vectorized)
    sim.run(500)  # one more question finds the compilation failed; then none
    assert len(asked) == 2 and sim._one_thread is integrate.advance
    assert sim.t1.n_total > 0


def _python(code: str, cache, **env) -> str:
    """The output of ``code`` in a fresh interpreter whose numba cache is ``cache``."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          timeout=600, env={**os.environ, "NUMBA_CACHE_DIR": str(cache),
                                            background.PRECOMPILE_VARIABLE: "1", **env}).stdout


_STARTED = ("import vertexflow\n"
            "from vertexflow.dynamics import background as b\n"
            "p = b._PRECOMPILER\n"
            "b.wait()\n"
            "print(p is not None, p.returncode if p else None)")

#: The kernels the forces and a record call that numba compiled rather than loaded.
_COMPILED = ("import gc\n"
             "from numba.core.registry import CPUDispatcher\n"
             "import vertexflow as vf\n"
             "tissue = vf.hexagonal(30, seed=2)\n"
             "model = vf.VertexModel(beta=0.2)\n"
             "model.forces(tissue)\n"
             "vf.Simulation(tissue, model).measure()\n"
             "ds = [d for d in gc.get_objects() if isinstance(d, CPUDispatcher)]\n"
             "print(sorted(d.__name__ for d in ds if d.stats.cache_misses))\n"
             "print(sorted(d.__name__ for d in ds if d.stats.cache_hits))")


@pytest.mark.skipif(numba.config.NUMBA_DEFAULT_NUM_THREADS < 2,
                    reason="the process starts on 2 cores or more")
def test_a_reset_cache_has_the_record_kernels_compiled_in_another_process(tmp_path):
    assert _python(_STARTED, tmp_path).split() == ["True", "0"]  # the first import starts it
    # ... and it compiled everything the forces and a record need, with the types they get
    compiled, loaded = _python(_COMPILED, tmp_path).splitlines()
    assert compiled == "[]"
    for name in ("geometry_kernel", "distribute_forces", "hexatic_kernel", "vertex_cluster_kernel"):
        assert name in loaded
    assert _python(_STARTED, tmp_path).split() == ["False", "None"]  # a kept cache: none


def test_the_precompiling_process_can_be_turned_off(tmp_path):
    out = _python(_STARTED, tmp_path, **{background.PRECOMPILE_VARIABLE: "0"})
    assert out.split() == ["False", "None"]


@pytest.mark.skipif(numba.config.NUMBA_DEFAULT_NUM_THREADS < 2,
                    reason="the process starts on 2 cores or more")
def test_without_a_process_to_be_had_the_import_goes_on(monkeypatch):
    from vertexflow import _kernels

    def no_process(*args, **kwargs):
        raise OSError("Resource temporarily unavailable")

    monkeypatch.setattr(_kernels, "CACHE_RESET", True)
    monkeypatch.setattr(background, "_PRECOMPILER", None)
    monkeypatch.setenv(background.PRECOMPILE_VARIABLE, "1")
    monkeypatch.setattr(subprocess, "Popen", no_process)
    assert background.start_precompiling() is None and background._PRECOMPILER is None
