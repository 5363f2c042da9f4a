"""The pair loop over runs of consecutive indices (sphcli.solver.rhs_runs; `solver.pair_scheme:
runs`, and "auto" for Wendland C2 without density diffusion): each group's runs are exactly
the union of its particles' listed fluid partners, and the loop gives the symmetric loop's sums
to round-off, on a moved and on a disordered state, either viscous term, in one chunk and in
three, with a last group of fewer than four particles."""
import numpy as np
import pytest

from sphcli.case import CaseError, load_case
from sphcli.solver.rhs_runs import GROUP
from sphcli.solver.simulation import Simulation
from test_pair_loops import force_chunks  # tests/ is on the path (pytest prepend import mode)

# H/dx 25: 1 250 fluid particles, so that the last group holds 2 (1 250 = 4 x 312 + 2)
BASE = ["discretization.H_dx=25", "physics.Re=100"]


def make_case(*over):
    return load_case("cases/standing_wave.yaml", BASE + list(over))


def moved(sim: Simulation, steps: int = 5, jitter: float = 0.0, seed: int = 1) -> Simulation:
    """A few steps, then optionally every fluid particle displaced at random by up to
    `jitter` dx in each direction (the lattice's index order broken up), lists rebuilt."""
    for _ in range(steps):
        sim.advance(sim.stable_dt())
    if jitter:
        n, dx = sim.n, sim.c.dx
        rng = np.random.default_rng(seed)
        sim.F[0, :n] += jitter * dx * rng.uniform(-1, 1, n)
        sim.F[1, :n] = np.minimum(sim.F[1, :n] + jitter * dx * rng.uniform(-1, 1, n), 0.0)
        sim.F[0, :n] = np.clip(sim.F[0, :n], 0.01 * dx, sim.c.L - 0.01 * dx)
        sim._rebuild()
    sim._k1_valid = False
    return sim


@pytest.mark.parametrize("jitter, tight", [(0.0, False), (0.4, False), (0.4, True)])
def test_runs_are_exactly_the_union_of_each_groups_listed_fluid_partners(jitter, tight):
    """After the first build (count, then fill) the runs are rebuilt in one pass into segments
    sized from the last build; `tight`: no spare room, so that a segment overflows and the
    build falls back to the two passes."""
    sim = Simulation(make_case("solver.pair_scheme=runs"))
    if tight:
        sim.run_ranges = sim.run_ranges[:sim.run_start[-1]].copy()
    sim = moved(sim, jitter=jitter)
    n, start, nbr = sim.n, sim.nbr_start, sim.nbr
    assert n % GROUP != 0                                  # a partial last group is covered
    ng = sim.run_start.size - 1
    assert ng == -(-n // GROUP)
    for g in range(ng):
        members = range(g * GROUP, min(g * GROUP + GROUP, n))
        listed = np.concatenate([nbr[start[i]:start[i + 1]] for i in members])
        runs = sim.run_ranges[sim.run_start[g]:sim.run_start[g + 1]]
        assert (runs[:, 1] > runs[:, 0]).all()
        assert (runs[1:, 0] > runs[:-1, 1]).all()           # ascending, disjoint, merged
        covered = np.concatenate([np.arange(a, b) for a, b in runs]) if runs.size else []
        np.testing.assert_array_equal(covered, np.unique(listed[listed < n]))
        assert sim.has_ghosts[g] == int((listed >= n).any())
    assert sim.has_ghosts.any() and not sim.has_ghosts.all()


@pytest.mark.parametrize("jitter", [0.0, 0.4])
@pytest.mark.parametrize("viscous", ["monaghan", "morris"])
@pytest.mark.parametrize("chunks", [1, 3])
def test_runs_loop_gives_the_symmetric_loops_sums_to_round_off(jitter, viscous, chunks):
    """Same state through both loops: du, dv, drho to 1e-12 of their largest value (measured
    up to 3e-14), the pair count exactly, the viscous and wall powers to 1e-12 relative (the
    runs loop sums in another order)."""
    sym = moved(Simulation(make_case(f"discretization.viscous_term={viscous}",
                                     "solver.pair_scheme=symmetric")), jitter=jitter)
    runs = Simulation(make_case(f"discretization.viscous_term={viscous}",
                                "solver.pair_scheme=runs"), state=sym.state_dict())
    for sim in (sym, runs):
        force_chunks(sim, chunks)
        sim.evaluate()
    assert runs.runs and not sym.runs and runs.gbounds.size - 1 == chunks
    assert runs.pairs == sym.pairs > 0
    for name in ("du", "dv", "drho"):
        a, b = getattr(sym, name), getattr(runs, name)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * np.abs(a).max(), err_msg=name)
    assert runs.power == pytest.approx(sym.power, rel=1e-12)
    assert runs.power_wall == pytest.approx(sym.power_wall, rel=1e-12)
    assert abs(sym.power_wall) > 0 and abs(sym.power) > 0


@pytest.mark.parametrize("jitter", [0.0, 0.4])
@pytest.mark.parametrize("chunks", [1, 3])
def test_runs_continuity_pass_gives_the_full_passs_density_rate(jitter, chunks):
    """The kick-drift-kick midpoint's pass over the runs (drho alone) against the full pass
    over the runs, on the same state: to 1e-12 of the largest value."""
    sim = moved(Simulation(make_case("solver.pair_scheme=runs")), jitter=jitter)
    force_chunks(sim, chunks)
    sim.evaluate()
    drho = sim.drho.copy()
    sim.drho[:] = np.nan
    sim.evaluate_continuity()
    assert sim.continuity_evaluations == 1 and np.abs(drho).max() > 0
    np.testing.assert_allclose(sim.drho, drho, rtol=0, atol=1e-12 * np.abs(drho).max())


@pytest.mark.parametrize("integrator", ["rk4", "kdk"])
def test_runs_trajectory_follows_the_symmetric_one(integrator):
    """60 steps with the list rebuilt on the way: the two schemes' particles stay within
    round-off of each other (measured 2e-15 m), and they moved."""
    sym = Simulation(make_case("solver.pair_scheme=symmetric", f"time.integrator={integrator}"))
    runs = Simulation(make_case("solver.pair_scheme=runs", f"time.integrator={integrator}"))
    y0 = sym.Y[:sym.n].copy()
    for _ in range(60):
        dt = sym.stable_dt()
        sym.advance(dt)
        runs.advance(dt)
    assert runs.rebuilds > 2
    assert np.abs(sym.Y[:sym.n] - y0).max() > 1e-3
    np.testing.assert_allclose(runs.X[:runs.n], sym.X[:sym.n], rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs.Y[:runs.n], sym.Y[:sym.n], rtol=0, atol=1e-12)
    assert runs.energies()["Wnu"] == pytest.approx(sym.energies()["Wnu"], rel=1e-10)


@pytest.mark.parametrize("over, runs", [
    ((), True),
    (("discretization.viscous_term=morris",), True),
    (("discretization.kernel=renormalized_gaussian",), False),
    (("discretization.density_diffusion={form: antuono, delta: 0.1}",), False),
])
def test_auto_takes_the_runs_loop_where_it_applies(over, runs):
    case = make_case(*over)
    assert case.solver.pair_scheme == "auto"                  # the default
    assert case.pair_loop == ("runs" if runs else "symmetric")
    assert Simulation(case).runs == runs


def test_runs_scheme_refuses_a_kernel_it_is_not_written_for():
    with pytest.raises(CaseError) as err:
        make_case("solver.pair_scheme=runs", "discretization.kernel=renormalized_gaussian")
    msg = str(err.value)
    assert "\n" not in msg and "solver.pair_scheme" in msg and "wendland_c2" in msg


_SAME_IN_EVERY_PROCESS = """
import sys, numpy as np, numba
from sphcli.case import load_case
from sphcli.solver import rhs_runs
from sphcli.solver.simulation import Simulation
case = load_case("cases/standing_wave.yaml", ["discretization.H_dx=24", "physics.Re=100",
                 "time.integrator=kdk", "solver.pair_scheme=runs"])
sim = Simulation(case)
for _ in range(30):
    sim.advance(sim.stable_dt())
np.save(sys.argv[1], sim.F[:, :sim.n])
print(sum(sum(d.stats.cache_misses.values())
          for d in (rhs_runs._accumulate_runs, rhs_runs._accumulate_runs_continuity)))
"""


def test_a_process_that_compiles_the_runs_loops_sums_as_one_that_loads_them(tmp_path):
    """With an empty numba cache, the first process's runs loops are compiled by a child into
    the cache and loaded (sphcli.solver.cached_compile), so it gives the same bits as a later
    process that loads them: a run resumed in a new process continues bit for bit. (Compiled
    in the process itself, the two differed by 4e-16 m in x after these 30 steps.)"""
    import os
    import subprocess
    import sys
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), NUMBA_NUM_THREADS="2")
    states = []
    for k in range(2):
        out = tmp_path / f"state{k}.npy"
        res = subprocess.run([sys.executable, "-c", _SAME_IN_EVERY_PROCESS, str(out)], env=env,
                             capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stderr
        assert res.stdout.split()[-1] == "0", "the runs loops were compiled in the process"
        states.append(np.load(out))
    assert np.array_equal(states[0], states[1])
