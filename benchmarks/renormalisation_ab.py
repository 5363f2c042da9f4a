"""The renormalisation sums (density gradients, correction matrices; docs/method.md §5.2, §5.5)
two ways in one process, in turns: over the fast traversal's runs (what a run uses) and over the
half Verlet list (the pass it replaced, still the shifting's). Prints each pass's median time,
the right-hand side's traversal for scale, the ratio per round, and the largest difference of
the two passes' sums over each column's largest value.

    python benchmarks/renormalisation_ab.py                       # WC2, H/dx 100, 1 thread
    python benchmarks/renormalisation_ab.py --kernel renormalized_gaussian --threads 2
    python benchmarks/renormalisation_ab.py --cpu-time            # CPU time: for a busy host
"""
from __future__ import annotations

import argparse
import statistics
import time

import numba
import numpy as np

from sphcli.case import load_case
from sphcli.solver.pair_sums import RENORMALISATION, symmetric_sums
from sphcli.solver.pairs.runs_sums import runs_sums
from sphcli.solver.simulation import Simulation


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H-dx", type=int, default=100)
    ap.add_argument("--dx-h", type=float, default=0.5)
    ap.add_argument("--kernel", default="wendland_c2")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--calls", type=int, default=10, help="passes per timing")
    ap.add_argument("--cpu-time", action="store_true", help="time.process_time, not wall time")
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    clock = time.process_time if args.cpu_time else time.perf_counter
    sim = Simulation(load_case("cases/standing_wave.yaml", [
        f"discretization.H_dx={args.H_dx}", f"discretization.dx_h={args.dx_h}",
        f"discretization.kernel={args.kernel}",
        "discretization.density_diffusion={form: antuono, delta: 0.1}"]))
    sim.evaluate()
    loop, c, n = sim.loop, sim.c, sim.n
    half_buf = np.zeros((int(loop.offsets[-1]) + 64, RENORMALISATION))
    s_half, s_runs = np.zeros((RENORMALISATION, n)), np.zeros((RENORMALISATION, n))

    def half_list():
        symmetric_sums(sim.F, n, sim.nbr_start, sim.nbr, c.kid, c.h, c.sigma_h4, c.shift_w_dx,
                       c.shift_R, c.shift_n, RENORMALISATION, loop.bounds, loop.offsets,
                       half_buf, s_half)

    def over_runs():
        runs_sums(loop.kernel_form, sim.F, n, sim.nbr_start, sim.nbr, c.kid, c.h, c.sigma_h4,
                  loop.gbounds, loop.goffsets, loop.run_start, loop.run_ranges,
                  loop.has_ghosts, loop.sums_buf, s_runs)

    passes = {"runs": over_runs, "half list": half_list, "rhs traversal": lambda: loop.rhs(sim)}
    for f in passes.values():
        f()
    diff = max(float(np.abs(s_half[k] - s_runs[k]).max() / np.abs(s_half[k]).max())
               for k in range(RENORMALISATION))
    times = {k: [] for k in passes}
    for _ in range(args.rounds):
        for name, f in passes.items():
            start = clock()
            for _ in range(args.calls):
                f()
            times[name].append((clock() - start) / args.calls)
    print(f"{args.kernel}, H/dx {args.H_dx}, dx/h {args.dx_h}, {n} particles, "
          f"{args.threads} thread(s), {'CPU' if args.cpu_time else 'wall'} time, "
          f"medians of {args.rounds} rounds")
    print("| pass | ms |\n|---|---|")
    for name, t in times.items():
        print(f"| {name} | {1e3 * statistics.median(t):.2f} |")
    ratios = [a / b for a, b in zip(times["half list"], times["runs"])]
    print(f"half list / runs per round: {', '.join(f'{r:.2f}' for r in ratios)}; "
          f"median {statistics.median(ratios):.2f}")
    print(f"largest difference of the sums over the column's largest value: {diff:.1e} "
          "(columns that vanish on the lattice read large: both are round-off there)")


if __name__ == "__main__":
    main()
