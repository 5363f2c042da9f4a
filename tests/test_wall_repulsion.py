"""The walls' push on the fluid within dx/2 of them (`discretization.wall_repulsion`,
docs/method.md §6.6): its force law on a displaced bottom row, the row it holds where the mirror
alone lets it through, and its work in the energy budget."""
import pytest

from sphcli.case import load_case
from sphcli.solver.equilibrium import wall_force
from sphcli.solver.simulation import Simulation, UnstableRun

SHIFTS = (0.1, 0.2, 0.4)


def make_case(*sets: str):
    return load_case("cases/standing_wave.yaml", ["discretization.dx_h=0.222", *sets])


def test_the_push_adds_its_force_law_to_the_mirror_walls():
    """Bottom row moved s dx towards the wall (densities frozen): the push adds
    a0 (1 - d/r0)^2 with d = (1/2 - s) dx, r0 = dx/2, a0 = kappa c0^2/dx, i.e.
    kappa c0_factor^2 (H/dx) (2s)^2 times the row's weight, to the mirror's own force (WC2,
    dx/h 0.222, H/dx 30: 0.041 / 0.057 / 0.025 of the weight alone)."""
    kappa, h_dx = 0.02, 30
    plain = wall_force(make_case(f"discretization.H_dx={h_dx}"), SHIFTS)
    pushed = wall_force(make_case(f"discretization.H_dx={h_dx}",
                                  f"discretization.wall_repulsion={kappa}"), SHIFTS)
    for s in SHIFTS:
        law = kappa * 10.0 ** 2 * h_dx * (2.0 * s) ** 2
        assert pushed[s] - plain[s] == pytest.approx(law, rel=1e-9), (s, plain, pushed)
    assert pushed[0.1] > 40 * plain[0.1]


def test_the_push_holds_the_bottom_row_that_the_plain_mirror_lets_through():
    """WC2, dx/h 0.222, H/dx 20, the plain mirror (no hydrostatic ghost density): the bottom row
    leaves through the wall at 0.08 T; with kappa = 0.02 it stays above 0.36 dx over 0.5 T
    (measured 0.365), the budget closes (E_m - E_m(0) - W_nu - W_wall: -3.9e-4 of E_m(0), the
    time integration's), and the particles' wall powers sum to P_wall with the push in it."""
    sets = ("discretization.H_dx=20", "discretization.ghost_hydrostatic=false")
    plain = Simulation(make_case(*sets))
    with pytest.raises(UnstableRun, match="left the tank"):
        while plain.t < 0.3 * plain.case.period:
            plain.advance(plain.stable_dt())
            plain.check_health()
    sim = Simulation(make_case(*sets, "discretization.wall_repulsion=0.02"))
    c, n = sim.case, sim.n
    e0 = sim.energies()
    em0 = e0["Ek"] + e0["Ep"] + e0["Ec"]
    lowest = 1.0
    while sim.t < 0.5 * c.period:
        sim.advance(sim.stable_dt())
        sim.check_health()
        lowest = min(lowest, float((sim.Y[:n] + c.physics.H).min() / c.dx))
    assert lowest > 0.3
    e = sim.energies()
    residual = e["Ek"] + e["Ep"] + e["Ec"] - em0 - e["Wnu"] - e["Wwall"] - e["Wdiff"]
    assert abs(residual) < 1.5e-3 * em0
    powers = sim.particle_powers()
    assert abs(sim.power_wall) > 1.0          # the push is working at this state
    assert powers["wall"].sum() == pytest.approx(sim.power_wall, rel=1e-10)
