"""Physics validation: short viscous runs against the exact linear solution (docs/method.md §3.3, §9.3)."""
import numpy as np
import pytest

from sphcli import theory
from sphcli.analysis.energy import fit_ek_maxima
from sphcli.case import load_case
from sphcli.rundir.runfile import open_run
from sphcli.solver.driver import run_case


def _viscous_run(tmp_path_factory, kernel, overrides):
    case = load_case("cases/standing_wave.yaml", [f"discretization.kernel={kernel}"] + overrides)
    out = tmp_path_factory.mktemp(kernel)
    run_case(case, out)
    return case, open_run(out)


@pytest.mark.slow
@pytest.mark.parametrize("kernel", ["wendland_c2", "renormalized_gaussian"])
def test_short_viscous_run_has_the_linear_period_and_decay_rate(tmp_path_factory, kernel):
    """Re = 100, H_dx = 40, dx_h = 0.5, 2 periods (E_k every 2 steps).

    Measured: period from the E_k maxima / (2 pi/omega) = 0.9967 (WC2), 1.0008 (RGK);
    beta (E_k maxima fit) / beta_exact = 1.048 (WC2), 1.006 (RGK). Tolerances: 2 % on the
    period (the issue's bound), 7 % on the decay rate.
    """
    case, run = _viscous_run(tmp_path_factory, kernel, [       # CFL 1: as measured
        "physics.Re=100", "discretization.H_dx=40", "time.periods=2", "output.energy_every=2",
        "time.cfl=1.0"])
    p, e = case.physics, run.energy
    fit = fit_ek_maxima(e["t"], e["Ek"], case.period)
    assert fit.n_points == 3
    maxima = np.r_[0.0, fit.times]            # E_k maxima sit at t = n T/2
    period = 2.0 * np.polyfit(np.arange(maxima.size), maxima, 1)[0]
    assert period / case.period == pytest.approx(1.0, abs=0.02)
    beta_exact = theory.exact_beta(p.Re, p.H, p.g, case.L)
    assert fit.beta / beta_exact == pytest.approx(1.0, abs=0.07)


# Fast decay guard (issue 15), in `make test-fast`: Re = 100, H/dx = 20, dx/h = 0.5, 2.25 periods
# (four E_k maxima, at T/2 ... 2T), E_k sampled at every step, beta from the E_k maxima (method.md §9.3
# method 1, sphcli.analysis.energy) over beta_exact (sphcli.theory). Measured beta/beta_exact:
# WC2 1.114, RGK 1.002 (H/dx 20 is coarse: WC2 decays 11 % too fast here, 5 % at H/dx 40). The
# viscosity scaled by 1.1 (Re = 100/1.1) gives 1.207 and 1.088, by 0.9 gives 1.019 and 0.914:
# +-8.5 % in beta, so a +-10 % error in the viscous term falls outside the +-3 % window.
DECAY_GUARD = {"wendland_c2": 1.114, "renormalized_gaussian": 1.002}


@pytest.fixture
def one_thread():
    """800 particles run as fast on one numba thread, and two threads on a busy 2-core machine
    wait on each other at every parallel region (measured: 2 s on one, 22-89 s on two)."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


@pytest.mark.parametrize("kernel", list(DECAY_GUARD))
def test_fast_decay_guard_pins_the_viscous_decay_rate_to_3_percent(kernel, one_thread):
    from sphcli.solver.simulation import Simulation

    case = load_case("cases/standing_wave.yaml", [
        f"discretization.kernel={kernel}", "physics.Re=100", "discretization.H_dx=20",
        "time.periods=2.25"])
    sim = Simulation(case)
    t, ek = [0.0], [sim.energies()["Ek"]]
    while sim.t < case.t_end * (1.0 - 1e-12):
        sim.advance(min(sim.stable_dt(), case.t_end - sim.t))
        t.append(sim.t)
        ek.append(sim.energies()["Ek"])
    fit = fit_ek_maxima(t, ek, case.period)
    assert fit.n_points == 4
    p = case.physics
    ratio = fit.beta / theory.exact_beta(p.Re, p.H, p.g, case.L)
    assert ratio == pytest.approx(DECAY_GUARD[kernel], rel=0.03), f"beta/beta_exact = {ratio:.4f}"
    maxima = np.r_[0.0, fit.times]            # E_k maxima sit at t = n T/2
    period = 2.0 * np.polyfit(np.arange(maxima.size), maxima, 1)[0]
    assert period / case.period == pytest.approx(1.0, abs=0.02)
