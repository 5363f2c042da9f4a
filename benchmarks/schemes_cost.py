"""Cost of the scheme options per wave period, same run: plain, Antuono density diffusion,
delta+-SPH particle shifting and both, for WC2 and RGK, timed in turns (every set-up once per
round, medians over the rounds), as ratios to the plain scheme of the same kernel.

    python benchmarks/schemes_cost.py --H-dx 100 --threads 1 --cpu-time
"""
from __future__ import annotations

import argparse
import statistics
import time

import numba

from sphcli.case import load_case
from sphcli.solver.simulation import Simulation

SCHEMES = {
    "plain": [],
    "antuono δ0.1": ["discretization.density_diffusion={form: antuono, delta: 0.1}"],
    "shifting sun2017": ["discretization.shifting={form: sun2017}"],
    "both": ["discretization.density_diffusion={form: antuono, delta: 0.1}",
             "discretization.shifting={form: sun2017}"],
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--H-dx", type=int, default=100)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--kernels", nargs="+", default=["wendland_c2", "renormalized_gaussian"])
    ap.add_argument("--cpu-time", action="store_true", help="process CPU time (1 thread)")
    a = ap.parse_args()
    clock = time.process_time if a.cpu_time else time.perf_counter
    numba.set_num_threads(a.threads)
    sims = {}
    for kernel in a.kernels:
        for name, sets in SCHEMES.items():
            case = load_case("cases/standing_wave.yaml", [f"discretization.H_dx={a.H_dx}",
                                                          f"discretization.kernel={kernel}", *sets])
            sim = Simulation(case)
            for _ in range(2):
                sim.advance(sim.stable_dt())             # warm-up and JIT
            sims[kernel, name] = (sim, [])
    for _ in range(a.rounds):
        for sim, times in sims.values():
            t0 = clock()
            for _ in range(a.steps):
                sim.advance(sim.stable_dt())
            times.append((clock() - t0) / a.steps)
    print(f"H/dx {a.H_dx}, {a.threads} thread(s), {'CPU' if a.cpu_time else 'wall'} time, "
          f"medians of {a.rounds} rounds of {a.steps} steps")
    print("| kernel | scheme | s per step | s per period | × plain |")
    print("|---|---|---|---|---|")
    for (kernel, name), (sim, times) in sims.items():
        per_step = statistics.median(times)
        plain = statistics.median(sims[kernel, "plain"][1])
        steps_per_period = sim.case.period / sim.stable_dt()
        print(f"| {kernel} | {name} | {per_step:.4g} | {per_step * steps_per_period:.3g} | "
              f"{per_step / plain:.2f} |")


if __name__ == "__main__":
    main()
