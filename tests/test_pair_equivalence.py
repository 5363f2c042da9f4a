"""The fast pair loop (runs of consecutive indices, sphcli.solver.pairs.runs) against the
reference (gather over the full list, sphcli.solver.pairs.reference), option by option: every
kernel, both viscous terms, no/Molteni/Antuono diffusion, linear/Tait EOS, shifting on/off, both
dx/h, periodic sides and no-slip ghosts, in one thread chunk and in three; and the runs
themselves (docs/method.md §5.5)."""
import os
import subprocess
import sys

import numba
import numpy as np
import pytest

from sphcli.case import KERNEL_NAMES, load_case
from sphcli.solver.pairs.loop import ReferenceLoop, RunsLoop
from sphcli.solver.pairs.runs_build import GROUP
from sphcli.solver.simulation import Simulation

STEPS = 20            # ~0.06 T at H/dx 12: the surface particles move by ~0.02 H
BASE = {"discretization.H_dx": 12, "physics.Re": 100}
ANTUONO = "{form: antuono, delta: 0.1}"
OPTIONS = {
    "default": {},
    "morris": {"discretization.viscous_term": "morris"},
    "molteni": {"discretization.density_diffusion": "{form: molteni, delta: 0.1}"},
    "antuono": {"discretization.density_diffusion": ANTUONO},
    "tait": {"physics.eos": "tait"},
    "shifting": {"discretization.shifting.form": "sun2017"},
    "dxh0.222": {"discretization.dx_h": 0.222},
    "kdk": {"time.integrator": "kdk", "time.cfl": 1.2},
    "rgk_all": {"discretization.kernel": "renormalized_gaussian",
                "discretization.viscous_term": "morris", "physics.eos": "tait",
                "discretization.density_diffusion": ANTUONO,
                "discretization.shifting.form": "sun2017"},
    "rgk_dxh0.222_antuono": {"discretization.kernel": "renormalized_gaussian",
                             "discretization.dx_h": 0.222,
                             "discretization.density_diffusion": ANTUONO},
    "rgk_kdk_molteni": {"discretization.kernel": "renormalized_gaussian",
                        "time.integrator": "kdk", "time.cfl": 1.2,
                        "discretization.density_diffusion": "{form: molteni, delta: 0.1}"},
    "periodic": {"discretization.lateral": "periodic"},         # docs/method.md §6.4, §6.5
    "no_slip": {"discretization.ghost_velocity": "no_slip", "discretization.viscous_term": "morris"},
    "periodic_no_slip_kdk_antuono": {"discretization.lateral": "periodic",
                                     "discretization.ghost_velocity": "no_slip",
                                     "time.integrator": "kdk", "time.cfl": 1.2,
                                     "discretization.density_diffusion": ANTUONO},
    "rkgc": {"discretization.gradient_correction": "rkgc"},          # docs/method.md §5.6
    "rkgc_rgk_antuono_kdk_periodic": {"discretization.gradient_correction": "rkgc",
                                      "discretization.kernel": "renormalized_gaussian",
                                      "discretization.density_diffusion": ANTUONO,
                                      "time.integrator": "kdk", "time.cfl": 1.2,
                                      "discretization.lateral": "periodic"},
    "rkgc_morris_dxh0.222": {"discretization.gradient_correction": "rkgc",
                             "discretization.viscous_term": "morris",
                             "discretization.dx_h": 0.222},
    "ccsph_kdk_no_slip": {"discretization.gradient_correction": "ccsph",    # method.md §5.7
                          "discretization.ghost_velocity": "no_slip",
                          "time.integrator": "kdk", "time.cfl": 1.2},
}
# (the corrections with diffusion: rkgc_rgk_antuono_kdk_periodic; each row with its own
# combination of compiled variants costs the suite a compilation, about a minute)
OPTIONS.update({k: {"discretization.kernel": k} for k in KERNEL_NAMES if k != "wendland_c2"})
# Measured over 20 steps at H/dx 12 (every row of OPTIONS, 1 and 3 chunks): position differences
# up to ~1e-15 m, velocity ~1e-14 m/s, density ~1e-12 kg/m^3.
TOL = {"X": 1e-13, "Y": 1e-13, "U": 1e-12, "V": 1e-12, "RHO": 5e-11}


def case(sets: dict, *more: str):
    over = [f"{k}={v}" for k, v in {**BASE, **sets}.items()] + list(more)
    return load_case("cases/standing_wave.yaml", over)


def run_both(sets: dict, chunks: int):
    fast = Simulation(case(sets))
    assert isinstance(fast.loop, RunsLoop)
    fast.loop.set_chunks(fast, chunks)
    ref = Simulation(case(sets, "solver.pair_loop=reference", "solver.neighbour_skin=0"))
    assert isinstance(ref.loop, ReferenceLoop)
    y0 = fast.Y[:fast.n].copy()
    for _ in range(STEPS):
        dt = fast.stable_dt()
        fast.advance(dt)
        ref.advance(dt)
    assert np.abs(fast.Y[:fast.n] - y0).max() > 1e-3      # the surface moved
    return fast, ref


@pytest.mark.parametrize("chunks", [1, 3])
@pytest.mark.parametrize("option", list(OPTIONS))
def test_fast_loop_follows_the_reference_to_round_off(option, chunks):
    """State after 20 steps, the pair count, and every energy, power and work of the budget."""
    fast, ref = run_both(OPTIONS[option], chunks)
    n = fast.n
    assert fast.pairs == ref.pairs > 0
    for arr, tol in TOL.items():
        np.testing.assert_allclose(getattr(fast, arr)[:n], getattr(ref, arr)[:n], rtol=0,
                                   atol=tol, err_msg=arr)
    ef, er = fast.energies(), ref.energies()
    for key in (k for k in ef if k[0] in "EPW"):
        scale = max(abs(ef["Ek"]), abs(er[key]))
        # W_shift sums each step's jump of E_m, a difference of nearby large numbers: measured
        # 2e-10 relative apart after 20 steps (the others <= 1e-11)
        rel = 1e-8 if key == "Wshift" else 1e-10
        assert ef[key] == pytest.approx(er[key], rel=rel, abs=1e-12 * scale), key


def test_fast_loop_is_the_same_on_two_threads():
    """Two numba threads against one, three chunks each: the same trajectory bit for bit."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one thread here")
    before = numba.get_num_threads()
    states = []
    try:
        for k in (1, 2):
            numba.set_num_threads(k)
            sim = Simulation(case(OPTIONS["rgk_all"]))
            sim.loop.set_chunks(sim, 3)
            for _ in range(STEPS):
                sim.advance(sim.stable_dt())
            states.append(sim.F[:, :sim.n].copy())
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(states[0], states[1])


def test_particle_powers_sum_to_the_runs_powers():
    """Simulation.particle_powers (reference traversal, particle by particle) against the
    powers of the fast loop's last evaluation (Antuono diffusion, so all three are nonzero)."""
    sim = Simulation(case(OPTIONS["antuono"]))
    for _ in range(5):
        sim.advance(sim.stable_dt())
    sim.ensure_derivatives()
    p = sim.particle_powers()
    for key, total in (("nu", sim.power), ("wall", sim.power_wall), ("diff", sim.power_diff)):
        assert p[key].shape == (sim.n,) and total != 0.0
        assert p[key].sum() == pytest.approx(total, rel=1e-10), key
    assert (p["nu"] <= 1e-12 * abs(sim.power)).all()      # Monaghan's term dissipates, pair by pair


def moved(sim: Simulation, jitter: float, seed: int = 1) -> Simulation:
    """A few steps, then every fluid particle displaced at random by up to `jitter` dx (the
    lattice's index order broken up), lists rebuilt."""
    for _ in range(5):
        sim.advance(sim.stable_dt())
    n, dx = sim.n, sim.c.dx
    rng = np.random.default_rng(seed)
    sim.F[0, :n] = np.clip(sim.F[0, :n] + jitter * dx * rng.uniform(-1, 1, n), 0.01 * dx,
                           sim.c.L - 0.01 * dx)
    sim.F[1, :n] = np.minimum(sim.F[1, :n] + jitter * dx * rng.uniform(-1, 1, n), 0.0)
    sim._rebuild()
    sim._k1_valid = False
    return sim


@pytest.mark.parametrize("jitter, tight", [(0.0, False), (0.4, False), (0.4, True)])
def test_runs_are_exactly_the_union_of_each_groups_listed_fluid_partners(jitter, tight):
    """After the first build (count, then fill) the runs are rebuilt in one pass into segments
    sized from the last build; `tight`: no spare room, so that a segment overflows and the
    build falls back to the two passes. H/dx 25: the last group holds 2 particles."""
    sim = Simulation(case({"discretization.H_dx": 25}))
    loop = sim.loop
    if tight:
        loop.run_ranges = loop.run_ranges[:loop.run_start[-1]].copy()
    sim = moved(sim, jitter)
    n, start, nbr = sim.n, sim.nbr_start, sim.nbr
    assert n % GROUP != 0
    ng = loop.run_start.size - 1
    assert ng == -(-n // GROUP)
    for g in range(ng):
        members = range(g * GROUP, min(g * GROUP + GROUP, n))
        listed = np.concatenate([nbr[start[i]:start[i + 1]] for i in members])
        runs = loop.run_ranges[loop.run_start[g]:loop.run_start[g + 1]]
        assert (runs[:, 1] > runs[:, 0]).all()
        assert (runs[1:, 0] > runs[:-1, 1]).all()           # ascending, disjoint, merged
        covered = np.concatenate([np.arange(a, b) for a, b in runs]) if runs.size else []
        np.testing.assert_array_equal(covered, np.unique(listed[listed < n]))
        assert loop.has_ghosts[g] == int((listed >= n).any())
    assert loop.has_ghosts.any() and not loop.has_ghosts.all()


@pytest.mark.parametrize("kernel", ["wendland_c2", "renormalized_gaussian", "cubic_spline"])
def test_renormalisation_sums_over_the_runs_equal_the_references(kernel):
    """The density gradients' and correction matrices' sums (sphcli.solver.pairs.runs_sums,
    one pass per kernel form) against the gather over the full list, on a jittered tank with
    a disturbed density, in three chunks. Measured: within 1.4e-14 of each column's largest
    value."""
    from sphcli.solver.pair_sums import RENORMALISATION

    sets = {"discretization.kernel": kernel, "discretization.H_dx": 16}
    fast = Simulation(case(sets))
    fast.loop.set_chunks(fast, 3)
    ref = Simulation(case(sets, "solver.pair_loop=reference"))
    sums = []
    for sim in (fast, ref):
        sim.RHO[:sim.n] *= 1.0 + 1e-3 * np.random.default_rng(2).standard_normal(sim.n)
        sim = moved(sim, 0.3)
        S = np.zeros((RENORMALISATION, sim.n))
        sim.loop.pair_sums(sim, RENORMALISATION, S)
        sums.append(S)
    for col in range(RENORMALISATION):
        scale = np.abs(sums[1][col]).max()
        assert scale > 1e-3, (col, scale)                  # a column the disorder fills
        np.testing.assert_allclose(sums[0][col], sums[1][col], rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("option", ["default", "rgk_dxh0.222_antuono"])
def test_continuity_pass_gives_the_full_passs_density_rate(option):
    """The kick-drift-kick midpoint's pass (drho alone) against the full pass, same state, on a
    disordered arrangement: to 1e-12 of the largest value."""
    sim = moved(Simulation(case(OPTIONS[option])), 0.4)
    sim.evaluate()
    drho = sim.drho.copy()
    sim.drho[:] = np.nan
    sim.evaluate_continuity()
    assert np.abs(drho).max() > 0
    np.testing.assert_allclose(sim.drho, drho, rtol=0, atol=1e-12 * np.abs(drho).max())


_SAME_IN_EVERY_PROCESS = """
import sys, numpy as np
from sphcli.case import load_case
from sphcli.solver.pairs import runs
from sphcli.solver.simulation import Simulation
case = load_case("cases/standing_wave.yaml", ["discretization.H_dx=24", "physics.Re=100",
                 "time.integrator=kdk"])
sim = Simulation(case)
for _ in range(30):
    sim.advance(sim.stable_dt())
np.save(sys.argv[1], sim.F[:, :sim.n])
print(sum(sum(d.stats.cache_misses.values()) for k, d in runs._COMPILED.items()
          if k.startswith("accumulate")))
"""


def test_a_process_that_compiles_the_fast_loop_sums_as_one_that_loads_it(tmp_path):
    """With an empty numba cache, the first process's accumulation passes are compiled by a
    child into the cache and loaded (sphcli.solver.cached_compile), so it gives the same bits as
    a later process that loads them: a run resumed in a new process continues bit for bit."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), NUMBA_NUM_THREADS="2")
    states = []
    for k in range(2):
        out = tmp_path / f"state{k}.npy"
        res = subprocess.run([sys.executable, "-c", _SAME_IN_EVERY_PROCESS, str(out)], env=env,
                             capture_output=True, text=True, timeout=900)
        assert res.returncode == 0, res.stderr
        assert res.stdout.split()[-1] == "0", "the accumulation passes were compiled in the process"
        states.append(np.load(out))
    assert np.array_equal(states[0], states[1])


def _variants(c) -> set:
    """The runs traversal's variants a case compiles (the continuity pass with KDK)."""
    from sphcli.solver.constants import constants_from_case
    from sphcli.solver.pairs.runs import variant_name

    k = constants_from_case(c)
    passes = (True, False) if c.time.integrator == "kdk" else (True,)
    return {variant_name(full, k.kid, k.delta > 0.0, k.correction) for full in passes}


def test_the_cache_warm_up_compiles_every_variant_this_file_needs():
    """sphcli.solver.warm_cache's SUITE (what CI compiles ahead, two at a time) holds every
    variant of the option rows above, so that none is left to compile one after another."""
    from sphcli.case import case_from_dict
    from sphcli.solver.warm_cache import SUITE

    warmed = set().union(*(_variants(case_from_dict({"discretization": {"H_dx": 8}}, s))
                           for s in SUITE))
    needed = set().union(*(_variants(case(sets)) for sets in OPTIONS.values()))
    assert needed <= warmed, sorted(needed - warmed)
