"""Tests of sphcli.theory (docs/method.md §1-§3) against reference tables of the linear and the
viscous theory (rounded) and against independent re-derivations."""

import numpy as np
import pytest

from sphcli import theory as th

H, G, L = 1.0, 1.0, 2.0  # kH = pi, scaled units
EPS = 0.1
T = th.period(H, G, L)


def trapezoid_2d(f, x, y):
    """Trapezoidal rule of f[j, i] over the tensor grid (y_j, x_i)."""
    return np.trapezoid(np.trapezoid(f, x, axis=1), y)


# ---------------------------------------------------------------------------------------
# Linear potential theory (method.md §1, §2.1)
# ---------------------------------------------------------------------------------------


def test_wavenumber_and_default_length():
    assert th.wavenumber(2.0) == pytest.approx(np.pi, rel=1e-15)
    assert th.omega(H, G) == th.omega(H, G, 2 * H)  # L defaults to 2H


@pytest.mark.parametrize("H_, g_", [(1.0, 1.0), (1.0, 9.81), (0.3, 9.81)])
def test_omega_and_period_for_kH_pi(H_, g_):
    # The reference values are rounded to 1.769149 and 3.551532 (method.md §1: T = 3.5515
    # sqrt(H/g)); the exact values are
    # sqrt(pi tanh pi) = 1.7691470 and 3.5515338, hence the 2e-6 tolerance.
    w = th.omega(H_, g_, 2 * H_)
    assert w == pytest.approx(1.769149 * np.sqrt(g_ / H_), rel=2e-6)
    assert w**2 == pytest.approx(np.pi * np.tanh(np.pi) * g_ / H_, rel=1e-14)
    assert th.period(H_, g_, 2 * H_) == pytest.approx(3.551532 * np.sqrt(H_ / g_), rel=2e-6)
    assert 20 * th.period(H_, g_, 2 * H_) == pytest.approx(71.03 * np.sqrt(H_ / g_), abs=5e-3)


def test_viscosity():
    assert th.viscosity(500, 1.0, 1.0) == pytest.approx(2e-3, rel=1e-15)
    assert th.viscosity(500, 1.0, 9.81) == pytest.approx(np.sqrt(9.81) / 500, rel=1e-15)
    assert th.viscosity(np.inf, 1.0, 9.81) == 0.0
    with pytest.raises(ValueError):
        th.viscosity(0.0, 1.0, 1.0)


def phi0(x, y, epsilon, H_, g_, L_):
    """method.md §2.1 velocity potential, written independently of the module."""
    k = 2 * np.pi / L_
    w = np.sqrt(g_ * k * np.tanh(k * H_))
    return -(epsilon * H_ * g_ / (2 * w)) * np.cosh(k * (y + H_)) / np.cosh(k * H_) * np.cos(k * x)


def test_initial_velocity_is_gradient_of_phi0():
    H_, g_, L_ = 1.0, 9.81, 2.0
    rng = np.random.default_rng(0)
    x = rng.uniform(0, L_, 50)
    y = rng.uniform(-H_, 0, 50)
    d = 1e-5
    u_fd = (phi0(x + d, y, EPS, H_, g_, L_) - phi0(x - d, y, EPS, H_, g_, L_)) / (2 * d)
    v_fd = (phi0(x, y + d, EPS, H_, g_, L_) - phi0(x, y - d, EPS, H_, g_, L_)) / (2 * d)
    u, v = th.initial_velocity(x, y, EPS, H_, g_, L_)
    scale = np.sqrt(g_ * H_)
    assert np.max(np.abs(u - u_fd)) < 1e-8 * scale
    assert np.max(np.abs(v - v_fd)) < 1e-8 * scale
    # method.md §2.1 (phi ~ -cos kx): at x = 0 the surface first moves down, at x = lambda/2 it moves up.
    assert th.initial_velocity(0.0, 0.0, EPS, H_, g_, L_)[1] < 0
    assert th.initial_velocity(L_ / 2, 0.0, EPS, H_, g_, L_)[1] > 0


def test_initial_velocity_free_slip_compatibility():
    y = np.linspace(-H, 0, 101)
    x = np.linspace(0, L, 101)
    for wall in (0.0, L):
        u, _ = th.initial_velocity(wall, y, EPS, H, G, L)
        assert np.max(np.abs(u)) < 1e-15
        d = 1e-6  # dv/dx = 0 at the side walls
        _, vp = th.initial_velocity(wall + d, y, EPS, H, G, L)
        _, vm = th.initial_velocity(wall - d, y, EPS, H, G, L)
        assert np.max(np.abs(vp - vm) / (2 * d)) < 1e-8
    _, v = th.initial_velocity(x, -H, EPS, H, G, L)
    assert np.max(np.abs(v)) == 0.0
    d = 1e-6  # du/dy = 0 at the bottom
    up, _ = th.initial_velocity(x, -H + d, EPS, H, G, L)
    um, _ = th.initial_velocity(x, -H - d, EPS, H, G, L)
    assert np.max(np.abs(up - um) / (2 * d)) < 1e-8


@pytest.mark.parametrize("H_, g_", [(1.0, 1.0), (1.0, 9.81), (2.0, 9.81)])
def test_initial_velocity_surface_maxima(H_, g_):
    x = np.linspace(0, 2 * H_, 20001)
    u, v = th.initial_velocity(x, 0.0, EPS, H_, g_, 2 * H_)
    scale = np.sqrt(g_ * H_)
    assert np.max(np.abs(u)) / scale == pytest.approx(0.08879, abs=5e-6)
    assert np.max(np.abs(v)) / scale == pytest.approx(0.08846, abs=5e-6)


@pytest.mark.parametrize("H_, g_, L_", [(1.0, 1.0, 2.0), (1.0, 9.81, 2.0), (1.0, 9.81, 1.0)])
def test_initial_kinetic_energy_matches_grid_integral(H_, g_, L_):
    rho0 = 1000.0
    x = np.linspace(0, L_, 801)
    y = np.linspace(-H_, 0, 801)
    X, Y = np.meshgrid(x, y)
    u, v = th.initial_velocity(X, Y, EPS, H_, g_, L_)
    Ek_grid = trapezoid_2d(0.5 * rho0 * (u * u + v * v), x, y)
    assert Ek_grid == pytest.approx(th.initial_kinetic_energy(EPS, H_, g_, L_, rho0), rel=1e-4)


def test_initial_kinetic_energy_value():
    assert th.initial_kinetic_energy(EPS, H, G, L) == pytest.approx(1.25e-3, rel=1e-14)


# ---------------------------------------------------------------------------------------
# Lighthill (method.md §3.1, §3.2)
# ---------------------------------------------------------------------------------------


def test_lighthill_beta_values():
    assert th.lighthill_beta(500, H, G, L) == pytest.approx(0.078957, rel=1e-5)
    assert th.lighthill_beta(5000, H, G, L) == pytest.approx(0.0078957, rel=1e-5)
    assert th.lighthill_beta(np.inf, H, G, L) == 0.0


LIGHTHILL_TABLE = {  # reference E_k(t)/E_k(0) at t = nT, Lighthill (method.md §3.1) and exact (§3.3)
    500: [0.7555, 0.5707, 0.2461, 0.0606, 0.0149, 0.0037],
    1000: [0.8692, 0.7555, 0.4961, 0.2461, 0.1221, 0.0606],
    2000: [0.9323, 0.8692, 0.7043, 0.4961, 0.3494, 0.2461],
    5000: [0.9723, 0.9455, 0.8692, 0.7555, 0.6566, 0.5707],
}
EXACT_TABLE = {
    500: [0.7711, 0.5949, 0.2729, 0.0742, 0.0200, 0.0054],
    1000: [0.8754, 0.7666, 0.5146, 0.2647, 0.1361, 0.0699],
    2000: [0.9346, 0.8737, 0.7135, 0.5091, 0.3633, 0.2591],
    5000: [0.9730, 0.9467, 0.8720, 0.7605, 0.6632, 0.5783],
}
TABLE_PERIODS = np.array([1, 2, 5, 10, 15, 20])


@pytest.mark.parametrize("Re", sorted(LIGHTHILL_TABLE))
def test_lighthill_table(Re):
    ratio = th.lighthill_ek_ratio(TABLE_PERIODS * T, Re, EPS, H, G, L)
    np.testing.assert_allclose(ratio, LIGHTHILL_TABLE[Re], rtol=0, atol=2e-4)


def test_lighthill_energies_sum_to_envelope():
    t = np.linspace(0, 5 * T, 77)
    total = th.lighthill_ek_ratio(t, 500, EPS, H, G, L) + th.lighthill_ep_ratio(t, 500, EPS, H, G, L)
    np.testing.assert_allclose(total, np.exp(-th.lighthill_beta(500, H, G, L) * t), rtol=1e-14)


# ---------------------------------------------------------------------------------------
# Dispersion relation (method.md §3.3)
# ---------------------------------------------------------------------------------------

ROOT_TABLE = [  # Re, beta_exact, beta_exact/beta_L, asymptote/beta_L, omega_d/omega
    (50, 0.59330, 0.7514, 0.7638, 0.9506),
    (500, 0.073049, 0.9252, 0.9253, 0.99835),
    (1000, 0.037395, 0.9472, 0.9472, 0.99942),
    (2000, 0.019004, 0.9627, 0.9627, 0.99979),
    (5000, 0.0077098, 0.9765, 0.9764, 0.99995),
]


@pytest.mark.parametrize("Re, beta, ratio, asym, wd", ROOT_TABLE)
def test_exact_root_table(Re, beta, ratio, asym, wd):
    beta_L = th.lighthill_beta(Re, H, G, L)
    s = th.exact_root(Re, H, G, L)
    assert th.exact_beta(Re, H, G, L) == pytest.approx(beta, rel=1e-4)
    assert th.exact_beta(Re, H, G, L) / beta_L == pytest.approx(ratio, abs=5e-5)
    assert th.asymptotic_beta(Re, H, G, L) / beta_L == pytest.approx(asym, abs=5e-5)
    # 1e-5: the table's 0.99942 at Re = 1000 is 0.9994146 (one unit off in the last digit).
    assert s.imag / th.omega(H, G, L) == pytest.approx(wd, abs=1e-5 if Re >= 500 else 5e-5)


@pytest.mark.parametrize("Re", [50, 500, 5000])
def test_exact_root_solves_dispersion_relation(Re):
    nu = th.viscosity(Re, H, G)
    k = th.wavenumber(L)
    s = th.exact_root(Re, H, G, L)
    assert abs(th.dispersion_residual(s, nu, k, H, G)) < 1e-12
    assert np.sqrt(k * k + s / nu).real > 0
    assert s.real < 0 < s.imag


def test_damped_frequency_at_Re500():
    wd = th.exact_root(500, H, G, L).imag
    assert wd / th.omega(H, G, L) == pytest.approx(0.99835, abs=2e-6)


def test_exact_beta_is_scale_free():
    # Same Re, SI gravity and another depth: beta sqrt(H/g) and beta/beta_L unchanged.
    H_, g_ = 0.7, 9.81
    b1 = th.exact_beta(500, H, G, L)
    b2 = th.exact_beta(500, H_, g_, 2 * H_)
    assert b2 * np.sqrt(H_ / g_) == pytest.approx(b1, rel=1e-10)
    assert b2 / th.lighthill_beta(500, H_, g_, 2 * H_) == pytest.approx(0.9252, abs=5e-5)


def test_small_viscosity_asymptote_at_Re5000():
    beta_L = th.lighthill_beta(5000, H, G, L)
    exact = th.exact_beta(5000, H, G, L)
    asym = th.asymptotic_beta(5000, H, G, L)
    assert abs(exact - asym) / beta_L < 2e-4
    # ... and the asymptote captures most of the departure from Lighthill.
    assert abs(exact - asym) < 0.05 * abs(exact - beta_L)


def test_inviscid_root():
    assert th.exact_root(np.inf, H, G, L) == complex(0.0, th.omega(H, G, L))
    assert th.exact_beta(np.inf, H, G, L) == 0.0


@pytest.mark.parametrize("Re", [50, 500, 5000])
def test_root_is_least_damped_collocation_mode(Re):
    # Independent check: the slowest oscillating eigenvalue of the collocated
    # initial-value problem (method.md §3.3) is the dispersion root.
    lam = th.linear_system(Re, H, G, L, N=120).eigenvalues()
    oscillating = lam[lam.imag > 0.1 * th.omega(H, G, L)]
    slowest = oscillating[np.argmax(oscillating.real)]
    s = th.exact_root(Re, H, G, L)
    assert abs(slowest - s) < 1e-9 * abs(s)
    assert lam.real.max() < 1e-9  # no growing spurious modes


# ---------------------------------------------------------------------------------------
# Spectral helpers (the Chebyshev collocation of method.md §3.3)
# ---------------------------------------------------------------------------------------


def test_chebyshev_matrix_differentiates_polynomials_exactly():
    D, x = th.chebyshev_matrix(16)
    assert x[0] == 1.0 and x[-1] == -1.0
    f = x**7 - 3 * x**3 + 2
    np.testing.assert_allclose(D @ f, 7 * x**6 - 9 * x**2, atol=1e-11)
    np.testing.assert_allclose(D @ np.exp(x), np.exp(x), atol=1e-9)


def test_clenshaw_curtis_weights():
    N = 16
    _, x = th.chebyshev_matrix(N)
    w = th.clenshaw_curtis_weights(N)
    for n in range(N + 1):
        exact = 2.0 / (n + 1) if n % 2 == 0 else 0.0
        assert w @ x**n == pytest.approx(exact, abs=1e-14)
    with pytest.raises(ValueError):
        th.clenshaw_curtis_weights(15)


# ---------------------------------------------------------------------------------------
# Time-domain exact linear solution (method.md §3.3)
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("Re", [500, 5000])
def test_linear_reference_initial_energy(Re):
    Ek, Ep = th.linear_reference(np.array([0.0]), Re, EPS, H, G, L)
    assert Ek[0] == pytest.approx(1.25e-3, rel=1e-6)
    assert Ep[0] < 1e-20 * Ek[0]


@pytest.mark.parametrize("Re", sorted(EXACT_TABLE))
def test_exact_table(Re):
    ratio = th.exact_ek_ratio(TABLE_PERIODS * T, Re, EPS, H, G, L)
    np.testing.assert_allclose(ratio, EXACT_TABLE[Re], rtol=0, atol=2e-4)


def test_exact_ratio_independent_of_units_and_amplitude():
    H_, g_ = 1.0, 9.81
    t = TABLE_PERIODS * th.period(H_, g_, 2 * H_)
    np.testing.assert_allclose(
        th.exact_ek_ratio(t, 500, 0.03, H_, g_, 2 * H_),
        th.exact_ek_ratio(TABLE_PERIODS * T, 500, EPS, H, G, L),
        rtol=1e-8,
    )


def test_eigen_solution_agrees_with_radau():
    t = np.linspace(0, 3 * T, 31)
    Ek1, Ep1 = th.linear_reference(t, 500, EPS, H, G, L, N=60)
    Ek2, Ep2 = th.linear_reference(t, 500, EPS, H, G, L, N=60, method="radau")
    Ek0 = th.initial_kinetic_energy(EPS, H, G, L)
    assert np.max(np.abs(Ek1 - Ek2)) < 1e-8 * Ek0
    assert np.max(np.abs(Ep1 - Ep2)) < 1e-8 * Ek0


def test_collocation_converged_in_N():
    t = np.linspace(0, 20 * T, 81)
    Ek80, _ = th.linear_reference(t, 500, EPS, H, G, L, N=80)
    Ek160, _ = th.linear_reference(t, 500, EPS, H, G, L, N=160)
    assert np.max(np.abs(Ek80 - Ek160)) < 1e-9 * Ek80[0]


def test_inviscid_total_energy_constant():
    t = np.linspace(0, 10 * T, 201)
    Ek0 = th.initial_kinetic_energy(EPS, H, G, L)
    Ek, Ep = th.linear_reference(t, np.inf, EPS, H, G, L)
    np.testing.assert_allclose(Ek + Ep, Ek0, rtol=1e-13)
    # The collocated system with nu = 0 gives the same inviscid solution.
    system = th.LinearSystem(0.0, H, G, L, 40)
    Ek_c, Ep_c = system.energies(system.evolve(t, system.initial_state(EPS)))
    np.testing.assert_allclose(Ek_c + Ep_c, Ek0, rtol=1e-10)
    np.testing.assert_allclose(Ek_c, Ek, atol=1e-10 * Ek0)


def fitted_total_energy_decay(Re, t0, t1, n=4001):
    t = np.linspace(t0, t1, n)
    Ek, Ep = th.linear_reference(t, Re, EPS, H, G, L)
    return -np.polyfit(t, np.log(Ek + Ep), 1)[0]


@pytest.mark.parametrize("Re", [500, 5000])
def test_fitted_decay_over_T_to_20T_is_exact_beta(Re):
    # beta_exact/beta_L = 0.9252 at Re = 500 and 0.9765 at Re = 5000 (method.md §3.3); a straight
    # line through ln(E_k + E_p) over [T, 20T] gives 0.9250 and 0.9762.
    beta = fitted_total_energy_decay(Re, T, 20 * T)
    assert beta == pytest.approx(th.exact_beta(Re, H, G, L), rel=1e-3)
    fitted = {500: 0.9250, 5000: 0.9762}[Re]
    assert beta / th.lighthill_beta(Re, H, G, L) == pytest.approx(fitted, abs=1e-4)


def test_fitted_decay_over_T_to_5T_has_known_ripple_bias():
    # E_k + E_p carries a ripple -(beta/(2 omega)) sin(2 omega t) in its logarithm (the
    # dissipation follows E_k ~ cos^2).  A least-squares line over a window W of whole
    # periods therefore returns beta (1 - 3/(omega W)^2): -0.47 % for W = 4T.
    W = 4 * T
    beta = fitted_total_energy_decay(500, T, 5 * T)
    bias = 3.0 / (th.omega(H, G, L) * W) ** 2
    assert beta == pytest.approx(th.exact_beta(500, H, G, L) * (1 - bias), rel=1e-3)
    assert abs(beta / th.exact_beta(500, H, G, L) - 1) > 3e-3  # the bias is real


def test_exact_ek_maxima():
    tmax, vmax = th.exact_ek_maxima(2, 500, EPS, H, G, L)
    # the maxima near nT/2 (method.md §3.1, §3.3)
    np.testing.assert_allclose(tmax / T, [0.494, 0.995], atol=5e-4)
    assert np.all(vmax < 1) and vmax[1] == pytest.approx(0.7718, abs=2e-4)
    tmax, vmax = th.exact_ek_maxima(40, 5000, EPS, H, G, L)
    assert tmax[-1] / T == pytest.approx(20.0, abs=1e-3)
    # E_k(20T)/E_k(0) at Re 5000: the exact value the 20-period runs are compared with
    assert vmax[-1] == pytest.approx(0.578, abs=5e-4)
