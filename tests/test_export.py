"""VTU / PVD export (sphcli.export) and `sphwave export`: round trip through meshio."""
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from sphcli.case import case_to_yaml, load_case
from sphcli.cli import export
from sphcli.export import (export_run, export_snapshot_vtu, read_pvd, vtu_name, write_pvd,
                           write_vtu)
from sphcli.rundir.runfile import ENERGY_KEYS, open_run
from sphcli.rundir.writer import RunWriter

FIELDS = ("x", "y", "u", "v", "rho", "p", "m")


def fields(n, seed):
    rng = np.random.default_rng(seed)
    f = {k: rng.normal(size=n) for k in FIELDS}
    f["rho"] = 1000 + f["rho"]
    return f


@pytest.fixture
def run_dir(tmp_path):
    """A run directory with 3 snapshots of random fields (no solver)."""
    case = load_case("cases/standing_wave.yaml", ["discretization.H_dx=8"])
    w = RunWriter(tmp_path / "run", case_to_yaml(case))
    w.add_energy(dict({k: 0.0 for k in ENERGY_KEYS}, Ek=1.0, Em=1.0))   # every series present
    snaps = {}
    for k, t in enumerate((0.0, 0.25, 0.5)):
        snaps[k] = (t, fields(case.n_fluid, k))
        w.add_snapshot(k, t, 10 * k, snaps[k][1])
    w.flush()
    return tmp_path / "run", snaps


def pvd_entries(path):
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def test_vtu_round_trip_keeps_every_array(tmp_path):
    f = fields(123, 7)
    w = np.linspace(-1, 1, 123)
    p = write_vtu(tmp_path / "a.vtu", f, vorticity=w)
    m = meshio.read(p)
    np.testing.assert_array_equal(m.points[:, 0], f["x"])
    np.testing.assert_array_equal(m.points[:, 1], f["y"])
    assert np.all(m.points[:, 2] == 0)
    for k in FIELDS:
        np.testing.assert_array_equal(m.point_data[k], f[k])
    np.testing.assert_array_equal(m.point_data["vorticity"], w)
    np.testing.assert_array_equal(m.point_data["velocity"][:, :2], np.column_stack([f["u"], f["v"]]))
    assert m.cells[0].type == "vertex" and len(m.cells[0].data) == 123


def test_export_run_writes_one_vtu_per_snapshot_and_a_pvd_with_their_times(run_dir):
    d, snaps = run_dir
    run = open_run(d)
    omega = np.arange(run.case.n_fluid, dtype=float)
    with h5py.File(run.file, "a") as f:                 # as `analyze vorticity` stores it
        f["analysis/vorticity/000001"] = omega
    res = export_run(d)
    assert [p.name for p in res["files"]] == [vtu_name(k) for k in snaps]
    assert res["with_vorticity"] == [1]
    assert pvd_entries(res["pvd"]) == [(t, vtu_name(k)) for k, (t, _) in snaps.items()]
    for k, (t, f) in snaps.items():
        m = meshio.read(d / "vtu" / vtu_name(k))
        for key in FIELDS:
            np.testing.assert_array_equal(m.point_data[key], f[key])
        assert ("vorticity" in m.point_data) == (k == 1)
    np.testing.assert_array_equal(meshio.read(d / "vtu" / vtu_name(1)).point_data["vorticity"], omega)


def test_run_loop_hook_adds_each_snapshot_to_the_pvd(run_dir, tmp_path):
    d, snaps = run_dir
    for k, (t, f) in snaps.items():                     # what the run loop calls, one by one
        p = export_snapshot_vtu(d, k, t, f)
        assert p == d / "vtu" / vtu_name(k)
        assert pvd_entries(d / "vtu" / "run.pvd") == [(snaps[i][0], vtu_name(i)) for i in range(k + 1)]
    export_snapshot_vtu(d, 1, snaps[1][0], snaps[1][1])   # rewriting one keeps one entry for it
    assert len(read_pvd(d / "vtu" / "run.pvd")) == 3
    (d / "vtu" / "run.pvd").write_text("<broken")         # a damaged collection is rebuilt
    export_snapshot_vtu(d, 2, snaps[2][0], snaps[2][1])
    assert [f for _, f in read_pvd(d / "vtu" / "run.pvd")] == [vtu_name(k) for k in snaps]
    assert pvd_entries(write_pvd(d)) == [(t, vtu_name(k)) for k, (t, _) in snaps.items()]


def test_cli_export_and_its_errors(run_dir, tmp_path):
    d, snaps = run_dir
    app = typer.Typer()

    @app.callback()
    def _root():
        """test app"""

    export.register(app)
    r = CliRunner().invoke(app, ["export", str(d), "--out", str(tmp_path / "pv")])
    assert r.exit_code == 0, r.output
    assert "wrote 3 VTU files" in r.stdout
    assert len(read_pvd(tmp_path / "pv" / "run.pvd")) == 3
    r = CliRunner().invoke(app, ["export", str(d), "--format", "xdmf"])
    assert r.exit_code == 2 and r.stderr.startswith("error:") and "Traceback" not in r.output
    r = CliRunner().invoke(app, ["export", str(tmp_path / "missing")])
    assert r.exit_code == 2 and "no such file" in r.stderr
