"""Every option through both pair loops (issue 15): the symmetric loop (each pair once, thread
chunks, Verlet list with skin) and the gather loop (each particle over all its neighbours, list
rebuilt at every stage) give the same trajectories to round-off, for the Morris viscous term,
both delta-SPH forms (Molteni, Antuono), the Tait EOS and every kernel, with one chunk and with
several."""
import numba
import numpy as np
import pytest

from sphcli.case import KERNEL_NAMES, load_case
from sphcli.solver.simulation import Simulation

STEPS = 10            # ~0.03 T at H/dx 12: the surface particles move by ~0.01 H
BASE = {"discretization.H_dx": 12, "physics.Re": 100}
OPTIONS = {
    "default": {},
    "morris": {"discretization.viscous_term": "morris"},
    "molteni": {"discretization.density_diffusion": "{form: molteni, delta: 0.1}"},
    "antuono": {"discretization.density_diffusion": "{form: antuono, delta: 0.1}"},
    "tait": {"physics.eos": "tait"},
    "all": {"discretization.viscous_term": "morris", "physics.eos": "tait",
            "discretization.density_diffusion": "{form: antuono, delta: 0.1}",
            "discretization.kernel": "renormalized_gaussian"},
}
# Measured over 20 steps (every option, kernel and chunk count below): max differences 9e-16 m
# in position, 9e-15 m/s in velocity, 4.5e-13 kg/m^3 in density, 4e-15 relative in W_nu (10 steps:
# no larger).
TOL = {"X": 1e-13, "Y": 1e-13, "U": 1e-12, "V": 1e-12, "RHO": 5e-11}


def case(sets: dict, **solver):
    over = {**BASE, **sets, **{f"solver.{k}": v for k, v in solver.items()}}
    return load_case("cases/standing_wave.yaml", [f"{k}={v}" for k, v in over.items()])


@pytest.fixture
def threads():
    """Set numba's thread count for one test and restore it afterwards."""
    before = numba.get_num_threads()

    def set_(k):
        if k > numba.config.NUMBA_NUM_THREADS:
            pytest.skip(f"numba allows {numba.config.NUMBA_NUM_THREADS} thread(s) here")
        numba.set_num_threads(k)

    yield set_
    numba.set_num_threads(before)


def force_chunks(sim: Simulation, chunks: int):
    """Split the symmetric loop's particles into `chunks` thread chunks whatever the thread
    count (the Simulation takes one per numba thread); prange runs them on the threads there are."""
    sim.power_chunk = np.zeros((chunks,) + sim.power_chunk.shape[1:])
    sim.bounds = np.zeros(chunks + 1, np.int64)
    sim.offsets = np.zeros(chunks + 1, np.int64)
    sim._partition()
    if sim.runs:
        sim.gbounds = np.zeros(chunks + 1, np.int64)
        sim.goffsets = np.zeros(chunks + 1, np.int64)
        sim._build_runs()


def run_both(sets: dict, chunks: int | None = None):
    fast = Simulation(case(sets))
    if chunks is not None:
        force_chunks(fast, chunks)
    plain = Simulation(case(sets, neighbour_skin=0, pair_scheme="gather"))
    y0 = fast.Y[:fast.n].copy()
    for _ in range(STEPS):
        dt = fast.stable_dt()
        fast.advance(dt)
        plain.advance(dt)
    assert np.abs(fast.Y[:fast.n] - y0).max() > 1e-3      # the surface moved (by ~0.01 H)
    return fast, plain


def assert_same(fast, plain):
    n = fast.n
    assert fast.pairs == plain.pairs
    for arr, tol in TOL.items():
        a, b = getattr(fast, arr)[:n], getattr(plain, arr)[:n]
        np.testing.assert_allclose(a, b, rtol=0, atol=tol, err_msg=arr)
    ef, ep = fast.energies(), plain.energies()
    for key in (k for k in ef if k[0] in "EPW"):   # energies E_*, powers P_* and works W_*
        scale = max(abs(ef["Ek"]), abs(ep[key]))
        assert ef[key] == pytest.approx(ep[key], rel=1e-10, abs=1e-12 * scale), key


@pytest.fixture(scope="module")
def default_run():
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        fast, _ = run_both({})
    finally:
        numba.set_num_threads(before)
    return fast


@pytest.mark.parametrize("option", list(OPTIONS))
@pytest.mark.parametrize("n_threads", [1, 2])
def test_each_option_gives_the_same_trajectories_through_both_pair_loops(option, n_threads,
                                                                       threads, default_run):
    threads(n_threads)                 # the Simulation takes one chunk per thread
    fast, plain = run_both(OPTIONS[option])
    assert fast.bounds.size - 1 == n_threads
    assert_same(fast, plain)
    # the option is active: the run differs from the default one
    if option != "default":
        n = fast.n
        assert np.abs(fast.U[:n] - default_run.U[:n]).max() > 1e-6


@pytest.mark.parametrize("kernel", KERNEL_NAMES)
def test_every_kernel_gives_the_same_trajectories_through_both_pair_loops_in_three_chunks(
        kernel, threads):
    """Three chunks on one thread: the chunked buffer path runs whatever the machine (uneven
    chunks: particle counts 97/96/95 at H/dx 12)."""
    threads(1)
    fast, plain = run_both({"discretization.kernel": kernel}, chunks=3)
    assert fast.bounds.size - 1 == 3 and np.diff(fast.bounds).min() > 0
    assert_same(fast, plain)


@pytest.mark.parametrize("viscous", ["monaghan", "morris"])
@pytest.mark.parametrize("chunks", [1, 3])
def test_vectorised_path_is_bit_identical(viscous, chunks):
    """The symmetric loop's vectorised path (Wendland C2, no density diffusion) gives the scalar
    loop's sums bit for bit: same expressions, same order (issue 12)."""
    from sphcli.solver import rhs, rhs_vectorised

    sim = Simulation(case({"discretization.viscous_term": viscous}))
    force_chunks(sim, chunks)
    for _ in range(5):
        sim.advance(sim.stable_dt())
    assert rhs_vectorised.vectorised_pair_loop(sim.pc)
    assert sim.n_ghost > 0
    out = {}
    for vec in (True, False):
        buf, pw = np.zeros_like(sim.buf), np.zeros_like(sim.power_chunk)
        pairs = rhs._accumulate_pairs_once(sim.F, sim.n, sim.nbr_start, sim.nbr,
                                           sim.pc._replace(vectorise=vec), sim.GR, sim.bounds,
                                           sim.offsets, buf, pw, sim.scratch)
        out[vec] = pairs, buf, pw
    assert out[True][0] == out[False][0] > 0
    np.testing.assert_array_equal(out[True][1], out[False][1])
    np.testing.assert_array_equal(out[True][2], out[False][2])


@pytest.mark.parametrize("option", ["default", "molteni", "antuono", "all"])
@pytest.mark.parametrize("chunks", [1, 3])
@pytest.mark.parametrize("vectorise", [True, False])
def test_continuity_pass_gives_the_full_evaluations_density_rate_bit_for_bit(option, chunks,
                                                                            vectorise):
    """The kick-drift-kick midpoint's continuity-only pass (sphcli.solver.continuity) sums what
    the full symmetric loop sums for drho/dt, in its order: drho and P_diff are the same bit for
    bit, on a moved state, through the vectorised path (Wendland C2, no diffusion) and the
    scalar one. (The runs loop, which "auto" takes for the full pass, sums in another order:
    its drho agrees to round-off, tests/test_pair_runs.py.)"""
    sim = Simulation(case(OPTIONS[option], pair_scheme="symmetric"))
    sim.pc = sim.pc._replace(vectorise=vectorise)
    force_chunks(sim, chunks)
    for _ in range(5):
        sim.advance(sim.stable_dt())
    sim.evaluate()
    drho, p_diff = sim.drho.copy(), sim.power_diff
    sim.drho[:] = np.nan
    sim.evaluate_continuity()
    assert np.abs(drho).max() > 0 and (p_diff != 0.0) == (option != "default")
    np.testing.assert_array_equal(sim.drho, drho)
    assert sim.power_diff == p_diff
