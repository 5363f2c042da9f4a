"""Close pairs and the walls' nearest particles (docs/method.md §8.3), on a lattice with planted
pairs: counts, regions and distances are facts of the planted geometry."""
import numpy as np
import pytest

from sphcli.analysis.close_pairs import pairs_at
from sphcli.case import load_case
from sphcli.solver.lattice import lattice_positions


@pytest.fixture()
def lattice():
    case = load_case("cases/standing_wave.yaml", ["discretization.H_dx=20"])
    x, y = lattice_positions(case.nx, case.ny, case.dx)
    return case, x.copy(), y.copy()


def _at(case, x, y):
    return pairs_at(dict(x=x, y=y, t=0.5 * case.period), case)


def test_the_lattice_has_no_close_pair_and_sits_half_a_spacing_from_each_wall(lattice):
    case, x, y = lattice
    r = _at(case, x, y)
    assert r["n_close"] == 0 and sum(r["regions"].values()) == 0
    assert r["q_min"] == pytest.approx(case.discretization.dx_h, rel=1e-9)
    assert (r["bottom"], r["left"], r["right"]) == pytest.approx((0.5, 0.5, 0.5), abs=1e-9)
    assert r["periods"] == pytest.approx(0.5)


def test_planted_pairs_are_counted_in_their_regions_and_a_crossing_reads_negative(lattice):
    case, x, y = lattice
    dx, H, L = case.dx, case.physics.H, case.L
    bottom_mid = np.flatnonzero((np.abs(y - y.min()) < 1e-9) & (np.abs(x - 0.5 * L) < dx))[0]
    x[bottom_mid] += 0.6 * dx                       # 0.4 dx from its right neighbour
    bulk = np.argmin((x - 0.5 * L) ** 2 + (y + 0.5 * H) ** 2)
    y[bulk] += 0.7 * dx                             # 0.3 dx below the particle above it
    left = np.argmin(x)
    x[left] = -0.2 * dx                             # through the left wall
    r = _at(case, x, y)
    assert r["n_close"] == 2
    assert r["regions"]["bottom"] == 1 and r["regions"]["bulk"] == 1
    assert r["q_min"] == pytest.approx(0.3 * dx / case.h, rel=1e-6)
    assert r["left"] == pytest.approx(-0.2, abs=1e-9)
    assert r["bottom"] == pytest.approx(0.5, abs=1e-9)
