"""sphwave beside PySPH 1.0b2 on the same case and machine, in one go.

Runs the project's PySPH case of the standing wave (`benchmarks/pysph_standing_wave.py`: PySPH's
WCSPH with OpenMP, Wendland C2 at dx/h = 0.5, PEC, dt = 0.25 h/c0; its docstring gives the
scheme) and sphwave at the same H/dx, in turns, then prints fluid particle right-hand-side
evaluations per second for both and their ratio. PySPH is looked for in $PYSPH_VENV (default
~/.venv-pysph); without it only sphwave is timed and the PySPH row is skipped with a one-line
message. Install it with
    bash benchmarks/install_pysph.sh            # or: make pysph
(plain `pip install pysph==1.0b2` no longer builds on Python 3.11 with numpy 2; the script says why).
The first PySPH run also generates and compiles its extension (a minute or so, outside the timing).

    python benchmarks/peers.py --H-dx 100 --periods 0.1 --threads 2 --rounds 3
    python benchmarks/peers.py --integrator rk4 kdk@1.2      # (the default) each beside PySPH
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASE = Path(__file__).resolve().with_name("pysph_standing_wave.py")


def pysph_python(venv: Path) -> Path | None:
    """PySPH's python in `venv`, or None after a one-line 'skipped' message."""
    py = venv / "bin" / "python"
    if not py.exists():
        print(f"PySPH: skipped (no {py}; install PySPH 1.0b2 with `make pysph`)")
        return None
    return py


def run_pysph(py: Path, H_dx: int, periods: float, threads: int) -> dict | None:
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, OMP_NUM_THREADS=str(threads))
        cmd = [str(py), str(CASE), "--openmp", "--disable-output", "-d", d, "--H-dx", str(H_dx),
               "--periods", str(periods)]
        res = subprocess.run(cmd, capture_output=True, text=True, env=env)
        if res.returncode != 0:
            print("PySPH: failed:", res.stderr.strip().splitlines()[-1:])
            return None
        r = json.loads(Path(d, "result.json").read_text())
    evals = r["particle_steps_per_s"]            # PySPH's integrator: one RHS per step
    period_s = r["T"] / r["dt"] * r["n_fluid"] / evals
    return dict(code="PySPH 1.0b2 (PEC, dt = 0.25 h/c0)", evals=evals,
                pairs=r["pair_interactions_per_s"], period_s=period_s)


def run_sphwave(H_dx: int, periods: float, threads: int, integrator: str = "rk4") -> dict:
    """One sphwave run; integrator 'rk4', or with a CFL 'kdk@1.2' (default: the case's)."""
    import numba

    from sphcli.case import load_case
    from sphcli.solver.driver import run_case

    numba.set_num_threads(threads)
    warm = load_case("cases/standing_wave.yaml", ["discretization.H_dx=10", "time.periods=0.05"])
    with tempfile.TemporaryDirectory() as d:
        run_case(warm, d)                          # JIT / cache load outside the timing
    name, _, cfl = integrator.partition("@")
    case = load_case("cases/standing_wave.yaml", [f"discretization.H_dx={H_dx}",
                                                  f"time.periods={periods}",
                                                  "output.snapshot_every=100",
                                                  f"time.integrator={name}"]
                     + ([f"time.cfl={cfl}"] if cfl else []))
    with tempfile.TemporaryDirectory() as d:
        s = run_case(case, d)
    t = case.time
    dt = f"dt = {t.cfl * min(case.h, 2 * case.dx) / case.dx:g} dx/c0"
    return dict(code=f"sphwave ({t.integrator.upper()}, {dt})", evals=s.evaluations_per_s,
                pairs=s.pairs_per_s, period_s=s.wall_time / periods)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H-dx", type=int, default=100)
    ap.add_argument("--periods", type=float, default=0.1)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3,
                    help="sphwave and PySPH run in turns this many times; medians are quoted")
    ap.add_argument("--integrator", nargs="+", default=["rk4", "kdk@1.2"],
                    help="sphwave's integrators, each run in turn: rk4, kdk, or with a CFL kdk@1.2")
    ap.add_argument("--pysph-venv", default=os.environ.get("PYSPH_VENV",
                                                           str(Path.home() / ".venv-pysph")))
    a = ap.parse_args()
    t0 = time.time()
    py = pysph_python(Path(a.pysph_venv))
    ours, peers = {k: [] for k in a.integrator}, []
    for _ in range(a.rounds):                  # in turns, so that machine noise hits both alike
        for k in a.integrator:
            ours[k].append(run_sphwave(a.H_dx, a.periods, a.threads, k))
        if py is not None:
            peer = run_pysph(py, a.H_dx, a.periods, a.threads)
            if peer is None:
                py = None                      # failed: its message is printed, go on without
            else:
                peers.append(peer)

    def median_row(rows):
        return {k: (statistics.median(r[k] for r in rows) if k != "code" else rows[0][k])
                for k in rows[0]}

    rows = [median_row(v) for v in ours.values()] + ([median_row(peers)] if peers else [])
    print(f"H/dx = {a.H_dx}, dx/h = 0.5, WC2, {a.threads} threads, {a.periods} periods per run, "
          + (f"medians of {a.rounds} runs each, taken in turns" if len(peers) in (0, a.rounds)
           else f"medians of {a.rounds} sphwave and {len(peers)} PySPH runs"))
    print("| code | fluid particle-evaluations/s | pair interactions/s | one period (s) |")
    print("|---|---|---|---|")
    for r in rows:
        print(f"| {r['code']} | {r['evals']:.3g} | {r['pairs']:.3g} | {r['period_s']:.3g} |")
    for k, runs in (ours.items() if peers else ()):
        mine, peer = median_row(runs), rows[-1]
        each = ", ".join(f"{p['period_s'] / o['period_s']:.2f}" for o, p in zip(runs, peers))
        print(f"ratio sphwave ({k}) / PySPH: {mine['evals'] / peer['evals']:.2f}x per full "
              f"evaluation, {peer['period_s'] / mine['period_s']:.2f}x per wave period (each "
              f"round: {each})")
    print(f"({time.time() - t0:.0f} s)", file=sys.stderr)

if __name__ == "__main__":
    main()
