"""The tiny sweep of the sweep tests, and its serial reference (no Dask)."""

from vertexflow.sweeps import PointStore, Sweep, run_point
from vertexflow.sweeps.store import DONE

#: A 2x2x2 sweep of 20-cell tissues (0.1 to 0.5 s a point on a shared core).
TINY = """\
[run]
cells = 20
steps = 2000
record_every = 20

[grid]
beta = [0.05, 0.25]
P0 = [1.0, 2.0]
seed = [1, 2]

[measure]
window = 1.0
shear_modulus = true
relax = 0.2
shear_window = 0.2
"""


def write_tiny(folder) -> str:
    path = folder / "tiny.toml"
    path.write_text(TINY)
    return str(path)


def serial_dataset(folder):
    """The tiny sweep's Dataset with every point run in this process, one after another."""
    import tomllib

    sweep = Sweep.from_dict(tomllib.loads(TINY), TINY)
    store = PointStore(folder, sweep).open()
    for point in sweep.points():
        store.save(point, DONE, run_point(sweep.config(point), sweep.measure,
                                          store.trajectory(point)))
    return store.dataset()
