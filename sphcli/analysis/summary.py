"""One run's summary for the sweep: decay-rate ratios (both fits), the energy budget, the
vorticity noise index, the clustering index and the first rdf peak, and the arrangement history
(`run_summary`), each part computed independently. `cached_run_summary` keeps the result in
RUN_DIR/summary.json, valid while run.h5 is unchanged: the sweep's workers fill it right after a
run finishes (sphcli.sweep), and the report reads it (sphcli.report) instead of recomputing.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import write_json_atomically
from ..jsonsafe import clean
from ..rundir.layout import SUMMARY_FILE

SUMMARY_VERSION = 5   # 2: wall work, time-integration rest, per-period beta, arrangement history
                      # 3: scheme, diffusion and shifting works, E_k(end)/E_k(0), cost per period
                      # 4: E_k envelope and E_m at the end, the period (docs/method.md §9.7)
                      # 5: the mass centre's rise
FITS = ("ek_maxima", "em_ripple")
# dissipation and phase apart (docs/method.md §9.7): E_k envelope and E_m at the end, the period
DECAY_KEYS = ("envelope_end", "envelope_end_exact", "envelope_ratio", "em_end", "em_end_exact",
              "em_ratio", "period_shift", "period_exact_shift", "period_nonlinear_shift",
              "period_expected_shift", "dycm_dx")
METRIC_KEYS = ("beta_over_lighthill", "beta_over_exact", "Re_eff", "fits", "dEm_frac", "Wnu_frac",
               "numerical_frac", "viscous_share", "noise_index", "clustering", "snapshot_periods",
               "Wwall_frac", "time_integration_frac", "period_drift", "per_period", "q_min_min",
               "clustering_max", "rdf_peak", "inner_share", "Wdiff_frac", "Wshift_frac",
               "ek_ratio", "ek_ratio_exact", "seconds_per_period") + DECAY_KEYS


def scheme_label(case) -> str:
    """The scheme options of a case in a few words ('plain' when all are off or default):
    density diffusion, particle shifting, viscous term and eta^2 (docs/method.md §5), periodic
    sides and no-slip ghosts (§6.4, §6.5), the gradient correction (§5.6). Sun et al.'s shifting (PST) with Antuono's diffusion
    is their δ⁺-SPH; the PST alone says so."""
    d = case.discretization
    parts = []
    delta_plus = (d.shifting.form == "sun2017" and case.diffusion_delta > 0
                  and case.diffusion_form == "antuono")
    if delta_plus:
        parts.append(f"δ⁺-SPH (antuono δ{case.diffusion_delta:g} + PST)")
    elif case.diffusion_delta > 0:
        parts.append(f"{case.diffusion_form} δ{case.diffusion_delta:g}")
    if d.shifting.form != "none" and not delta_plus:
        parts.append(f"PST only ({d.shifting.form})" if case.diffusion_delta == 0
                     else f"PST {d.shifting.form}")
    if d.viscous_term != "monaghan":
        parts.append(d.viscous_term)
    if d.viscous_eta2 != 0.01:
        parts.append(f"η² {d.viscous_eta2:g} h²")
    if d.lateral != "mirror":
        parts.append(f"{d.lateral} sides")
    if d.ghost_velocity != "free_slip":
        parts.append(d.ghost_velocity.replace("_", "-") + " ghosts")
    if d.gradient_correction != "none":
        parts.append(d.gradient_correction.upper())
    if d.wall_repulsion > 0:
        parts.append(f"wall push κ{d.wall_repulsion:g}")
    return " + ".join(parts) or "plain"


def regular_snapshots(run) -> list[tuple[int, float, int]]:
    """The run's snapshots without the last good state of an unstable run."""
    from ..rundir.layout import is_last_good

    return [s for s in run.snapshot_index() if not is_last_good(s[0])]


def run_summary(run_dir: str | Path) -> dict:
    """The report's figures for one run directory, each part computed independently (a part that
    fails leaves None and a note): decay rates by both fits of docs/method.md §9.3 (β/β_L,
    β/β_exact, Re_eff; the flat keys are the E_k-maxima fit), the energy budget split at the last
    output (fractions of E_m(0)), the vorticity noise index and the clustering index at the last
    regular snapshot."""
    from ..rundir.runfile import open_run

    run = open_run(run_dir)
    case = run.case
    p, d = case.physics, case.discretization
    a = run.attrs
    t = run.energy.get("t")
    out: dict[str, Any] = dict(
        run=str(run.dir), name=run.dir.name, status=str(a.get("status", "")), kernel=d.kernel,
        Re=p.Re, H_dx=d.H_dx, dx_h=d.dx_h, epsilon=p.epsilon, n_fluid=case.n_fluid,
        steps=a.get("steps"), wall_time=a.get("wall_time"), periods=case.time.periods,
        periods_run=float(t[-1] / case.period) if t is not None and len(t) else None,
        scheme=scheme_label(case), notes=[])
    if out["wall_time"] and out["periods_run"]:
        out["seconds_per_period"] = float(out["wall_time"]) / out["periods_run"]
    for k in METRIC_KEYS:
        out.setdefault(k, None)
    try:
        from .energy import analyze_energy

        e = analyze_energy(run)
        out["fits"] = {f: {k: e[f].get(k) for k in ("beta", "beta_over_lighthill", "beta_over_exact",
                                                    "Re_eff", "n_points", "note")} for f in FITS}
        for k in ("beta_over_lighthill", "beta_over_exact", "Re_eff"):
            out[k] = e["ek_maxima"].get(k)
        out["beta_lighthill"], out["beta_exact"] = e.get("beta_lighthill"), e.get("beta_exact")
        for k in ("dEm_frac", "Wnu_frac", "numerical_frac", "viscous_share", "Wwall_frac",
                  "time_integration_frac", "Wdiff_frac", "Wshift_frac"):
            out[k] = e["budget"].get(k)
        out["ek_ratio"] = e.get("Ek_final_ratio")
        from .. import theory

        out["ek_ratio_exact"] = float(theory.exact_ek_ratio(
            float(t[-1]), p.Re, p.epsilon, p.H, p.g, case.L))
        out["period_drift"] = e.get("period_drift")
        from .decay_measures import decay_measures

        decay = decay_measures(run)
        out.update({k: decay.get(k) for k in DECAY_KEYS})
        out["per_period"] = [q.get("ek_maxima_over_exact") for q in e.get("per_period", [])]
        qm = np.asarray(run.energy.get("q_min", []), dtype=float)
        cl = np.asarray(run.energy.get("clustering", []), dtype=float)
        if qm.size and np.isfinite(qm).any():
            out["q_min_min"] = float(np.nanmin(qm))
            out["clustering_max"] = float(np.nanmax(cl))
        from .energy import unstable_message

        if unstable_message(e):
            out["notes"].append(unstable_message(e))
        for f in FITS:
            if e[f].get("note"):
                out["notes"].append(f"{f}: {e[f]['note']}")
    except Exception as exc:
        out["notes"].append(f"energy analysis failed: {type(exc).__name__}: {exc}")
    snaps = regular_snapshots(run)
    if snaps:
        idx, ts, _ = snaps[-1]
        out["snapshot_periods"] = ts / case.period
        try:
            from .vorticity import analyze_vorticity

            out["noise_index"] = analyze_vorticity(run, idx)["noise_index"]
        except Exception as exc:
            out["notes"].append(f"vorticity analysis failed: {type(exc).__name__}: {exc}")
        try:
            from . import AnalysisError
            from .rdf import analyze_rdf

            try:
                rdf = analyze_rdf(run, idx)
            except AnalysisError:
                rdf = analyze_rdf(run, idx, all_particles=True)
                out["notes"].append("clustering over all particles (none lie 2h from walls and surface)")
            out["clustering"] = rdf["clustering"]
            out["inner_share"] = rdf["inner_share"]
            ring = (rdf["q"] > 0.75 * d.dx_h) & (rdf["q"] < 1.25 * d.dx_h)   # first lattice ring
            out["rdf_peak"] = float(np.nanmax(rdf["rho_r"][ring])) if ring.any() else None
        except Exception as exc:
            out["notes"].append(f"rdf analysis failed: {type(exc).__name__}: {exc}")
    else:
        out["notes"].append("no snapshots")
    return clean(out)


def _fingerprint(run_dir: Path) -> dict | None:
    from ..rundir.layout import RUN_FILE

    try:
        st = (Path(run_dir) / RUN_FILE).stat()
    except OSError:
        return None
    return dict(size=st.st_size, mtime_ns=st.st_mtime_ns, version=SUMMARY_VERSION)


def read_cached_summary(run_dir: str | Path) -> dict | None:
    """RUN_DIR/summary.json's summary when run.h5 has not changed since it was written, else None."""
    run_dir = Path(run_dir)
    fp = _fingerprint(run_dir)
    if fp is None:
        return None
    try:
        cached = json.loads((run_dir / SUMMARY_FILE).read_text())
        if cached.get("fingerprint") == fp:
            return cached["summary"]
    except (OSError, ValueError, KeyError, AttributeError):
        pass
    return None


def cached_run_summary(run_dir: str | Path, refresh: bool = False) -> dict:
    """run_summary(run_dir), from RUN_DIR/summary.json when run.h5 has not changed since."""
    run_dir = Path(run_dir)
    if not refresh:
        cached = read_cached_summary(run_dir)
        if cached is not None:
            return cached
    fp = _fingerprint(run_dir)
    path = run_dir / SUMMARY_FILE
    s = run_summary(run_dir)
    if fp is not None and fp == _fingerprint(run_dir):
        try:                # crash-safe; a read-only run directory just keeps no cache
            write_json_atomically(path, dict(fingerprint=fp, summary=s))
        except OSError:
            pass
    return s
