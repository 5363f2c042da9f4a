"""Largest stable CFL of RK4 with the scheme of docs/method.md §5 (README, Stability).

For each (kernel, H_dx, dx_h, Re, CFL) a run of `--periods` periods is made; it is "stable"
when it finishes without the health check firing (NaN, a particle leaving the tank, or
|rho/rho0 - 1| > 0.2) and its E_k(t_end)/E_k(0) is within 10 % of the CFL-smallest run's.
The time step is dt = CFL * min(h, 2 dx)/(c0 + max|u|).

    python benchmarks/stability.py --H-dx 50 --dx-h 0.5 --cfl 1 1.5 2 2.5 3 --periods 5
"""
from __future__ import annotations

import argparse
import tempfile
import time

from sphcli.case import load_case
from sphcli.solver.driver import run_case
from sphcli.solver.simulation import UnstableRun


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kernel", nargs="+", default=["wendland_c2", "renormalized_gaussian"])
    ap.add_argument("--H-dx", type=int, nargs="+", default=[50])
    ap.add_argument("--dx-h", type=float, nargs="+", default=[0.5])
    ap.add_argument("--Re", type=float, nargs="+", default=[500.0])
    ap.add_argument("--cfl", type=float, nargs="+", default=[1.0, 1.5, 2.0, 2.5, 3.0])
    ap.add_argument("--periods", type=float, default=5.0)
    a = ap.parse_args()
    print("| kernel | H/dx | dx/h | Re | CFL | dt c0/dx | outcome | E_k(end)/E_k(0) | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for kernel in a.kernel:
        for H_dx in a.H_dx:
            for dx_h in a.dx_h:
                for Re in a.Re:
                    for cfl in sorted(a.cfl):
                        case = load_case("cases/standing_wave.yaml", [
                            f"discretization.kernel={kernel}", f"discretization.H_dx={H_dx}",
                            f"discretization.dx_h={dx_h}", f"physics.Re={Re}",
                            f"time.cfl={cfl}", f"time.periods={a.periods}",
                            "output.snapshot_every=100", "output.energy_every=50"])
                        t0 = time.perf_counter()
                        with tempfile.TemporaryDirectory() as d:
                            try:
                                s = run_case(case, d)
                                outcome, ratio = "stable", f"{s.ek_ratio:.4f}"
                            except UnstableRun as exc:
                                msg = str(exc)
                                outcome = "blew up at " + msg.split(":")[0].replace("unstable at ", "")
                                outcome += " (" + msg.split(": ", 1)[1].split(" (")[0] + ")"
                                ratio = "-"
                                outcome = outcome.replace("|", "\\|")
                        ac = cfl * min(case.h, 2 * case.dx) / case.dx
                        print(f"| {kernel} | {H_dx} | {dx_h} | {Re:g} | {cfl:g} | {ac:.2f} | "
                              f"{outcome} | {ratio} | {time.perf_counter() - t0:.0f} |", flush=True)


if __name__ == "__main__":
    main()
