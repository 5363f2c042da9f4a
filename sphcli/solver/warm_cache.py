"""Compile the fast traversal's variants into numba's cache ahead of use, several at a time.

Each variant of the runs traversal (sphcli.solver.pairs.runs: the pass, the kernel's form,
density diffusion on or off, the gradient correction) is compiled once, by a child process, the
first time a run needs it: a minute or more each, one after another. This compiles a chosen set
at once, `--jobs` processes side by side, each building a tiny tank of its option set and
evaluating its passes once; later runs (and the test suite) load them from the cache.

    python -m sphcli.solver.warm_cache [--jobs N] [--all]

Without --all, the option sets the test suite uses; with it, every kernel form x diffusion x
correction (with KDK: both passes).
"""
from __future__ import annotations

import argparse
import itertools
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

from .constants import CORRECTIONS

ANTUONO = "discretization.density_diffusion={form: antuono, delta: 0.1}"
KDK = ["time.integrator=kdk", "time.cfl=1.2"]
RGK = "discretization.kernel=renormalized_gaussian"
ANY_KERNEL = "discretization.kernel=cubic_spline"       # the traversal that reads the kernel id


def _correction(name: str) -> list[str]:
    return [f"discretization.gradient_correction={name}"] if name != "none" else []


# the option sets of the test suite's variants (tests/test_pair_equivalence.py and the others)
SUITE = [KDK, [ANTUONO] + KDK, _correction("rkgc"), _correction("ccsph") + KDK, [RGK] + KDK,
         [RGK, ANTUONO] + KDK, [RGK, ANTUONO] + _correction("rkgc") + KDK, [ANY_KERNEL]]


def every_variant() -> list[list[str]]:
    """Every kernel form x diffusion x correction, with KDK (both passes)."""
    return [[k for k in (kernel, diffusion) if k] + _correction(corr) + KDK
            for kernel, diffusion, corr in itertools.product(("", RGK, ANY_KERNEL),
                                                             ("", ANTUONO), CORRECTIONS)]


def _warm_one(sets: list[str]) -> None:
    """In this process: a tiny tank with `sets`, both passes and the renormalisation sums
    evaluated once."""
    from ..case import case_from_dict
    from .simulation import Simulation

    case = case_from_dict({"discretization": {"H_dx": 8}}, sets)
    sim = Simulation(case)
    sim.evaluate()
    if case.time.integrator == "kdk":
        sim.evaluate_continuity()
    sim.loop.renormalisation(sim)      # the kernel form's renormalisation sums, any options


def warm(option_sets: list[list[str]], jobs: int) -> list[tuple[list[str], float, int, str]]:
    """Compile the variants of each option set, `jobs` child processes at a time; returns
    (option set, seconds, exit status, the last line of its error output) per set."""
    def one(sets):
        start = time.perf_counter()
        child = subprocess.run([sys.executable, "-m", f"{__package__}.warm_cache", "--one", *sets],
                               capture_output=True, text=True)
        last = (child.stderr.strip().splitlines() or [""])[-1]
        return sets, time.perf_counter() - start, child.returncode, last

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        return list(pool.map(one, option_sets))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2, help="compilations side by side")
    ap.add_argument("--all", action="store_true", help="every variant, not the suite's")
    ap.add_argument("--one", nargs="*", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one is not None:
        _warm_one(args.one)
        return 0
    start = time.perf_counter()
    results = warm(every_variant() if args.all else SUITE, args.jobs)
    for sets, seconds, status, last in results:
        print(f"{seconds:7.1f} s  {'ok' if status == 0 else f'failed ({status}): {last}'}  "
              f"{' '.join(sets) or '(default)'}", flush=True)
    print(f"{time.perf_counter() - start:.1f} s in all, {args.jobs} at a time")
    return 0 if all(r[2] == 0 for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
