"""1 -> N thread speed-up of whole steps, with the thread counts alternating in one process.

A shared host slows one timing now and then (another tenant on the second core), so each round
times a few steps at 1 thread and then at N on the same state, and the script prints the median
of the per-round ratios and the ratio of the best timings (the least disturbed rounds). Run it
from two checkouts in turns to compare commits in the same hour:

    python benchmarks/thread_scaling.py                          # H/dx 100 and 400, 15 rounds
    python benchmarks/thread_scaling.py --H-dx 100 --rounds 25 --set time.cfl=1.0
"""
from __future__ import annotations

import argparse
import statistics
import time

import numba

from sphcli.case import load_case
from sphcli.solver.simulation import Simulation


def warm_up(sim: Simulation, threads: int) -> None:
    """Steps until the neighbour list has been rebuilt once after its first build, so that every
    compiled function (the one-pass rebuild included) is loaded before the timing."""
    numba.set_num_threads(threads)
    first = sim.rebuilds
    for _ in range(1000):
        sim.advance(sim.stable_dt())
        if sim.rebuilds > first:
            break
    sim.advance(sim.stable_dt())


def seconds_per_step(sim: Simulation, threads: int, steps: int) -> float:
    numba.set_num_threads(threads)
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.advance(sim.stable_dt())
    return (time.perf_counter() - t0) / steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H-dx", type=int, nargs="+", default=[100, 400])
    ap.add_argument("--threads", type=int, default=2, help="N of 1 -> N")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--set", action="append", default=[], help="a case key, as sphwave run --set")
    a = ap.parse_args()
    print(f"whole steps, cases/standing_wave.yaml {' '.join(a.set)}; {a.rounds} rounds, "
          f"1 and {a.threads} threads in turns on their own copy of the state")
    print(f"| H/dx | particles | s/step, 1 thread (best) | s/step, {a.threads} (best) "
          f"| speed-up, median of rounds | speed-up, best timings | rounds' range |")
    print("|---|---|---|---|---|---|---|")
    for H_dx in a.H_dx:
        case = load_case("cases/standing_wave.yaml", a.set + [f"discretization.H_dx={H_dx}"])
        sims = {}
        for threads in (1, a.threads):     # each its own chunks (one per thread)
            numba.set_num_threads(threads)
            sims[threads] = Simulation(case)
            warm_up(sims[threads], threads)
        steps = max(3, int(1e5 / sims[1].n))
        times = {1: [], a.threads: []}
        for _ in range(a.rounds):
            for threads in (1, a.threads):
                times[threads].append(seconds_per_step(sims[threads], threads, steps))
        ratios = [t1 / tn for t1, tn in zip(times[1], times[a.threads])]
        best1, bestn = min(times[1]), min(times[a.threads])
        print(f"| {H_dx} | {sims[1].n} | {best1:.4g} | {bestn:.4g} | "
              f"{statistics.median(ratios):.3f} | {best1 / bestn:.3f} | "
              f"{min(ratios):.2f} – {max(ratios):.2f} |")


if __name__ == "__main__":
    main()
