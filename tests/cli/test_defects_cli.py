"""`vertexflow defects`: the defects per frame (text and --json, equal to the library's),
the netCDF dataset, the two pictures, and one-line errors."""

import json

import numpy as np
import pytest

import vertexflow as vf
from vertexflow.analysis.defects import analyze_defects

from conftest import run_cli


def test_text_lists_every_defect_of_each_frame(t1_run, capsys):
    _, path = t1_run
    code, out, err = run_cli(capsys, "defects", path, "--frames", "-1", "0", "--quiet")
    assert code == 0, err
    with vf.open_trajectory(path) as traj:
        ds = analyze_defects(traj, frames=[-1, 0], maps=False)
        n = traj.n_frames
    lines = out.splitlines()
    headers = [line for line in lines if line.startswith("frame ")]
    assert [h.split()[1] for h in headers] == [str(n - 1), "0"]
    rows = [line for line in lines if line.startswith("  ")]
    assert len(rows) == ds.sizes["defect"]
    first = rows[0].split()
    assert first[0] == ("+1/2" if ds["defect_charge"].values[0] > 0 else "-1/2")
    assert float(first[3]) == pytest.approx(ds["defect_x"].values[0], abs=1e-3)
    assert err == ""  # --quiet: no progress bar


def test_json_and_netcdf_hold_the_same_defects(t1_run, capsys, tmp_path):
    import xarray as xr

    _, path = t1_run
    out_nc = tmp_path / "d.nc"
    code, out, err = run_cli(capsys, "defects", path, "--json", "--out", out_nc, "--quiet")
    assert code == 0, err
    data = json.loads(out)
    ds = xr.open_dataset(out_nc, engine="h5netcdf").load()
    assert [f["frame"] for f in data["frames"]] == ds["frame"].values.tolist()
    listed = [d for f in data["frames"] for d in f["defects"]]
    assert len(listed) == ds.sizes["defect"]
    np.testing.assert_allclose([d["orientation"] for d in listed], ds["defect_orientation"])
    assert data["n_defects_averaged"] == {"+1/2": int(ds["n_defects"][0]),
                                          "-1/2": int(ds["n_defects"][1])}
    assert "sigma_iso" in ds and data["written"] == [str(out_nc)]
    assert data["parameters"]["sigma"] == pytest.approx(ds.attrs["sigma"])


def test_pictures(t1_run, capsys, tmp_path):
    _, path = t1_run
    code, out, err = run_cli(capsys, "defects", path, "--frames", "-1", "--plot",
                             tmp_path / "p.png", "--maps", tmp_path / "m.png", "--dpi", "30",
                             "--quiet")
    assert code == 0, err
    assert (tmp_path / "p.png").stat().st_size > 1000 and (tmp_path / "m.png").stat().st_size > 1000
    assert f"wrote {tmp_path / 'm.png'}" in out and "defect-centred maps averaged over" in out


@pytest.mark.parametrize("argv, message", [
    (["--frames", "999"], "frame 999 is out of range"),
    (["--sigma", "-1"], "--sigma = -1.0; expected a finite number > 0"),
    (["--spacing", "1e-9"], "use a larger spacing"),
    (["--maps", "x.xyz"], "--maps 'x.xyz': '.xyz' is not an image format"),
    (["--out", "/dev/null"], "is not a regular file"),
    (["--tau", "nan"], "--tau = nan"),
])
def test_errors_are_one_line(t1_run, capsys, argv, message):
    _, path = t1_run
    code, out, err = run_cli(capsys, "defects", path, *argv, "--quiet")
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1


def test_the_trajectory_is_never_the_output(t1_run, capsys):
    _, path = t1_run
    before = path.read_bytes()
    code, _, err = run_cli(capsys, "defects", path, "--out", path, "--quiet")
    assert code == 2 and "is a file this command reads or writes" in err
    assert path.read_bytes() == before
