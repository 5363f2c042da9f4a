"""Start-up time (cold and warm numba cache) and peak memory per particle.

Start-up: wall time of `sphwave run cases/smoke.yaml` for a handful of steps, in a fresh process,
once with an empty numba cache (NUMBA_CACHE_DIR pointed at a new folder: compile everything)
and then with that cache warm. Memory: peak resident set size (`/usr/bin/time -v`, or
resource.getrusage of the child) of a short run at each H/dx, divided by the particle count.

    python benchmarks/startup_memory.py --H-dx 100 200 400
"""
from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time


def run_cli(args, env) -> tuple[float, int]:
    """(wall seconds, peak RSS in bytes) of one `sphwave` process."""
    t0 = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    res = subprocess.run([sys.executable, "-m", "sphcli.cli", *args], env=env,
                         capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"failed: {' '.join(args)}\n{res.stderr}")
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return wall, max(peak, before) * 1024


def peak_rss_time_v(args, env) -> int | None:
    if not shutil.which("/usr/bin/time"):
        return None
    res = subprocess.run(["/usr/bin/time", "-v", sys.executable, "-m", "sphcli.cli", *args],
                         env=env, capture_output=True, text=True)
    for line in res.stderr.splitlines():
        if "Maximum resident set size" in line:
            return int(line.split(":")[1]) * 1024
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H-dx", type=int, nargs="+", default=[100, 200, 400])
    ap.add_argument("--dx-h", type=float, default=0.5)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "numba-cache"))
        short = ["run", "cases/smoke.yaml", "-q", "--set", "time.periods=0.002"]
        cold, _ = run_cli(short + ["--out", os.path.join(tmp, "cold")], env)
        # compile what a few steps do not reach (the one-pass list rebuild, ...), so that no
        # JIT compilation is counted in the start-up or the memory below
        run_cli(["run", "cases/smoke.yaml", "-q", "--set", "time.periods=0.3",
                 "--out", os.path.join(tmp, "paths")], env)
        warm = [run_cli(short + ["--out", os.path.join(tmp, f"warm{i}")], env)[0] for i in range(3)]
        print("| start-up (smoke case, a few steps, fresh process) | seconds |")
        print("|---|---|")
        print(f"| cold numba cache (compiles the solver) | {cold:.1f} |")
        print(f"| warm numba cache (median of 3) | {sorted(warm)[1]:.2f} |")
        print()
        base = peak_rss_time_v(short + ["--out", os.path.join(tmp, "base")], env)
        print(f"interpreter + numba + smoke case (200 particles): {base / 2**20:.0f} MiB")
        print()
        print("| H/dx | dx/h | particles | peak RSS (MiB) | bytes per particle | "
              "bytes per particle above the smoke run |")
        print("|---|---|---|---|---|---|")
        for n in a.H_dx:
            args = ["run", "cases/standing_wave.yaml", "-q", "--out", os.path.join(tmp, f"m{n}"),
                    "--set", f"discretization.H_dx={n}", "--set", f"discretization.dx_h={a.dx_h}",
                    "--set", "time.periods=0.002", "--set", "output.snapshot_every=100"]
            rss = peak_rss_time_v(args, env)
            particles = 2 * n * n
            print(f"| {n} | {a.dx_h} | {particles} | {rss / 2**20:.0f} | {rss / particles:.0f} | "
                  f"{(rss - base) / particles:.0f} |", flush=True)


if __name__ == "__main__":
    main()
