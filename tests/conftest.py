"""Shared fixtures of the trajectory, CLI and error tests: small runs written to tmp paths."""

import numpy as np
import pytest

from vertexflow.config import RunConfig
from vertexflow.runner import start_run

#: A small run with many T1 flips (random Voronoi start, strong activity).
T1_RUN = dict(init="voronoi", cells=100, beta=0.45, steps=3000, seed=3, record_every=100,
              frame_every=500)


def quiet_run(config: RunConfig, path, **kwargs):
    """``start_run`` as the library runs it: no progress bar, no log lines."""
    return start_run(config, path, **kwargs)


@pytest.fixture(scope="session")
def t1_run(tmp_path_factory):
    """(config, path) of one uninterrupted 3000-step voronoi run with T1s."""
    config = RunConfig(**T1_RUN)
    path = tmp_path_factory.mktemp("t1run") / "t1.h5"
    quiet_run(config, path)
    return config, path


@pytest.fixture(scope="session")
def hex_run(tmp_path_factory):
    """(config, path) of a 500-step hexagonal run (no T1s), as `vertexflow run` makes it."""
    config = RunConfig(cells=100, steps=500, seed=1, record_every=100, frame_every=100)
    path = tmp_path_factory.mktemp("hexrun") / "hex.h5"
    quiet_run(config, path)
    return config, path


def assert_same_trajectory(a, b):
    """Bitwise equality of the observables, frames and T1 logs of two open trajectories."""
    oa, ob = a.observables, b.observables
    assert set(oa) == set(ob)
    for name in oa:
        assert oa[name].shape == ob[name].shape, name
        differ = np.flatnonzero(np.any((oa[name] != ob[name]).reshape(len(oa[name]), -1), axis=1))
        assert differ.size == 0, (
            f"observable {name!r} differs at steps {oa['step'][differ][:10].tolist()}")
    np.testing.assert_array_equal(a.frame_steps, b.frame_steps)
    np.testing.assert_array_equal(a.frame_times, b.frame_times)
    for i in range(a.n_frames):
        fa, fb = a.frame(i), b.frame(i)
        for name in ("positions", "he_src", "he_tgt", "he_cell", "he_next", "he_twin"):
            assert np.array_equal(getattr(fa, name), getattr(fb, name)), \
                f"frame {i} (step {a.frame_steps[i]}): {name} differs"
        assert (fa.box.Lx, fa.box.Ly, fa.box.strain) == (fb.box.Lx, fb.box.Ly, fb.box.strain)
    la, lb = a.t1_log, b.t1_log
    for name in la.FIELDS:
        fa, fb = getattr(la, name), getattr(lb, name)
        assert fa.shape == fb.shape, f"T1 log {name}: {fa.shape} vs {fb.shape}"
        assert np.array_equal(fa, fb), f"T1 log {name} differs"


def run_cli(capsys, *argv):
    """(exit code, stdout, stderr) of ``vertexflow *argv`` run in-process; SystemExit is caught."""
    from vertexflow.cli import main

    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def central_t1(tissue, new_length: float = 0.4):
    """A copy of ``tissue`` with the flippable edge nearest the box centre flipped and
    its new edge ``new_length`` long (0.4: 8 pixels at 20 pixels per length, visible), and
    the cells (C1, C2, C3, C4) of the flip."""
    centre = 0.5 * np.array([tissue.box.Lx, tissue.box.Ly])
    from vertexflow.mesh import compute_geometry
    from vertexflow.physics.t1 import flippable_edges
    from vertexflow.physics import t1_flip

    g = compute_geometry(tissue)
    edges = flippable_edges(tissue)
    far = [np.hypot(*(g.centre[[tissue.he_cell[e], tissue.he_cell[tissue.he_twin[e]]]]
                      - centre).T).max() for e in edges]
    after = tissue.copy()
    cells = t1_flip(after, int(edges[int(np.argmin(far))]), new_length)
    after.validate()
    return after, cells
