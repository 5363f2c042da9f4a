"""benchmarks/peers.py and its PySPH case, without PySPH: the case script compiles, sets up
sphwave's wave (docs/method.md §1-§3) and fits the decay as sphwave does; peers.py skips PySPH
with one line when it is absent and needs nothing outside the project."""
import importlib.util
import py_compile
from pathlib import Path

import numpy as np
import pytest

from sphcli import theory
from sphcli.analysis.energy import fit_ek_maxima
from sphcli.solver.constants import EOS_TAIT
from sphcli.solver.eos import density_of_enthalpy
from sphcli.solver.lattice import lattice_positions

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
CASE, PEERS = BENCH / "pysph_standing_wave.py", BENCH / "peers.py"


def load(path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def case():
    return load(CASE)


def test_both_scripts_compile_and_peers_needs_nothing_outside_the_project(tmp_path):
    for p in (CASE, PEERS):
        py_compile.compile(str(p), cfile=str(tmp_path / (p.stem + ".pyc")), doraise=True)
    for p in (PEERS, BENCH.parent / "Makefile"):
        assert "shared" not in p.read_text(), p


def test_peers_skips_pysph_in_one_line_when_absent(tmp_path, capsys):
    assert load(PEERS).pysph_python(tmp_path / "no-venv") is None
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 1 and out[0].startswith("PySPH: skipped")


def test_the_pysph_case_is_sphwaves_wave(case):
    H_dx = 20
    w = case.wave()
    assert w["omega"] == pytest.approx(theory.omega(1.0, 9.81), rel=1e-14)
    assert w["T"] == pytest.approx(theory.period(1.0, 9.81), rel=1e-14)
    assert w["nu"] == pytest.approx(theory.viscosity(500, 1.0, 9.81), rel=1e-14)
    assert w["beta_L"] == pytest.approx(theory.lighthill_beta(500, 1.0, 9.81), rel=1e-14)
    fluid, wall = case.lattice(H_dx)
    x, y = lattice_positions(2 * H_dx, H_dx, 1.0 / H_dx)
    np.testing.assert_array_equal(fluid["x"], x)
    np.testing.assert_array_equal(fluid["y"], y)
    u, v = case.initial_velocity(x, y)
    u0, v0 = theory.initial_velocity(x, y, 0.1, 1.0, 9.81)
    np.testing.assert_allclose(u, u0, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(v, v0, rtol=1e-13, atol=1e-16)
    rho = [density_of_enthalpy.py_func(-9.81 * yi, 1000.0, case.C0, EOS_TAIT, 7.0) for yi in y]
    np.testing.assert_allclose(case.hydrostatic_density(y), rho, rtol=1e-14)  # w(rho) = -g y
    # walls: 4 layers left, right and below (corners too), up to y = H/4, none in the fluid
    assert wall["x"].size == 2 * 4 * (5 + H_dx + 4) + 4 * 2 * H_dx
    assert not set(zip(wall["i"], wall["j"])) & set(zip(fluid["i"], fluid["j"]))
    # the neighbour count is the all-pairs one, |r_ij|^2 < (2h)^2 as PySPH's NNPS computes it
    # (the lattice pairs on the support's edge fall either side by rounding)
    h = 2.0 / H_dx
    xs, ys = (np.concatenate([fluid[c], wall[c]]) for c in "xy")
    xij, yij = xs[None, :] - fluid["x"][:, None], ys[None, :] - fluid["y"][:, None]
    brute = (xij * xij + yij * yij + 0.0 < (2.0 * h) ** 2).sum(axis=1).mean()
    assert case.mean_neighbours(fluid, wall, h, 1.0 / H_dx) == brute
    assert 45 - 36 / H_dx <= brute <= 49 - 40 / H_dx

def test_decay_fit_at_the_ek_maxima_agrees_with_sphwaves(case):
    w = case.wave()
    t = np.arange(0.0, 5 * w["T"], 0.0032)
    rng = np.random.default_rng(0)
    ek = (np.exp(-w["beta_L"] * t) * np.cos(w["omega"] * t) ** 2
          * (1 + 1e-4 * rng.standard_normal(t.size)))
    times, values = case.ek_maxima(t, ek, w["T"])
    ref = fit_ek_maxima(t, ek, w["T"])
    assert times.size == ref.n_points == 9          # t = T/2 ... 9T/2
    np.testing.assert_allclose(times, ref.times, rtol=1e-6)
    assert case.decay_rate(times, values) == pytest.approx(ref.beta, rel=1e-6)
    assert case.decay_rate(times, values) == pytest.approx(w["beta_L"], rel=0.02)
