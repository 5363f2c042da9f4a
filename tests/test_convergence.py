"""Richardson extrapolation and the fitted order (sphcli/analysis/convergence.py) on series with
known limits and orders."""

import pytest

from sphcli.analysis.convergence import fitted_order, richardson


def series(p, limit=1.0, c=3.0, ns=(25, 50, 100)):
    return list(ns), [limit + c * n ** -p for n in ns]


@pytest.mark.parametrize("p", [0.7, 1.0, 2.0])
def test_three_resolutions_observe_the_order_and_find_the_limit(p):
    ns, f = series(p, limit=1.02)
    ex = richardson(ns, f)
    assert ex.observed and ex.order == pytest.approx(p, rel=1e-9)
    assert ex.value == pytest.approx(1.02, abs=1e-12)
    # the GCI is 1.25 times the correction from the finest grid
    assert ex.uncertainty == pytest.approx(1.25 * abs(f[-1] - 1.02), rel=1e-9)


def test_two_resolutions_use_the_assumed_order_with_the_two_grid_safety_factor():
    ns, f = series(1.0, limit=0.99, ns=(50, 100))
    ex = richardson(ns, f, assumed_order=1.0)
    assert not ex.observed and ex.value == pytest.approx(0.99, abs=1e-12)
    assert ex.uncertainty == pytest.approx(3.0 * abs(f[-1] - 0.99), rel=1e-9)
    wrong = richardson(ns, f, assumed_order=2.0)      # a wrong order misses, within its GCI
    assert abs(wrong.value - 0.99) > 1e-4 and abs(wrong.value - 0.99) < wrong.uncertainty
    assert richardson(ns, f) is None                  # two grids, no order: nothing to say


def test_oscillating_three_grid_data_falls_back_to_the_assumed_order():
    ns, f = [25, 50, 100], [1.10, 1.02, 1.05]
    assert richardson(ns, f) is None
    assert not richardson(ns, f, assumed_order=1.0).observed


def test_fitted_order_of_an_error_series():
    ns, f = series(1.5, limit=1.0)
    assert fitted_order(ns, [abs(v - 1.0) for v in f]) == pytest.approx(1.5, rel=1e-9)
    assert fitted_order([50], [0.1]) is None
    assert fitted_order([50, 100], [0.1, 0.1]) == pytest.approx(0.0, abs=1e-12)   # no convergence
