"""CLI commands for post-processing: `sphwave analyze energy|vorticity|rdf`, `sphwave kernels`,
`sphwave export`. Thin: parse, call sphcli.analysis / sphcli.export, print with rich.

`sphcli.cli` calls `register(app)`. Errors the user can cause print one line `error: ...` to
stderr and exit with status 2; matplotlib is imported only by the commands that plot.
"""
from __future__ import annotations

import json
import math
from contextlib import nullcontext
from pathlib import Path
from typing import List, Optional

import typer

from .cli_common import fail, stdout_console, warn

console = stdout_console()   # tables never cut in a pipe or a file

FIG_FORMATS = ("png", "pdf", "svg")


def _user_errors():
    """Exception types that are the user's doing (bad path, not a run file, bad snapshot...)."""
    from .analysis import AnalysisError
    from .rundir.runfile import RunFileError

    return (RunFileError, AnalysisError)


# what h5py raises when run.h5 cannot take the stored analysis (read-only, full disk, or a
# damaged /analysis group); the analysis result is still printed
_STORE_ERRORS = (OSError, ValueError, KeyError, TypeError, RuntimeError)


def _why(exc: BaseException) -> str:
    text = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
    return text.strip().splitlines()[0][:200] if text.strip() else type(exc).__name__


def _open(path: Path):
    from .rundir.runfile import open_run

    try:
        run = open_run(path)
        run.case  # validate the embedded case now
        return run
    except _user_errors() as exc:
        fail(str(exc))


def _store_lock(run, what: str):
    """The run directory's writer lock, held while an analysis stores its result in run.h5: with
    another writer at work the command stops at once (one line `error:`, exit 2). A directory
    that cannot be locked (a read-only run) gets none; the result is printed, not stored."""
    from .lock import RunDirLocked, run_dir_lock

    try:
        return run_dir_lock(run.dir, what).acquire()
    except RunDirLocked as exc:
        fail(str(exc))
    except OSError:
        return nullcontext()


def _check_format(fmt: str) -> str:
    fmt = fmt.lower().lstrip(".")
    if fmt not in FIG_FORMATS:
        fail(f"--format {fmt}: choose one of {', '.join(FIG_FORMATS)}")
    return fmt


def _out_dir(out: Optional[Path], default: Path) -> Path:
    d = Path(out) if out is not None else Path(default)
    if d.exists() and not d.is_dir():
        fail(f"--out {d}: exists and is not a directory")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(f"--out {d}: cannot create ({exc.strerror or exc})")
    return d


def _select_snapshots(run, at: List[str]) -> list[int]:
    """Snapshot indices for --at values: periods (e.g. 1, 2.5), 'last' or 'all'; default last."""
    idx = run.snapshot_index()
    if not idx:
        fail(f"{run.file}: holds no readable snapshots" + _unreadable_note(run))
    if not at:
        return [idx[-1][0]]
    out: list[int] = []
    for item in at:
        for tok in str(item).replace(",", " ").split():
            if tok == "all":
                out.extend(i for i, _, _ in idx)
            elif tok == "last":
                out.append(idx[-1][0])
            else:
                try:
                    periods = float(tok)
                except ValueError:
                    fail(f"--at {tok}: not a number of periods (or 'last', 'all')")
                if not math.isfinite(periods):
                    fail(f"--at {tok}: not a finite number of periods")
                try:
                    out.append(run.snapshot_at(periods))
                except _user_errors() as exc:
                    fail(str(exc))
    seen, uniq = set(), []
    for i in out:
        if i not in seen:
            seen.add(i)
            uniq.append(i)
    return uniq


def _unreadable_note(run) -> str:
    bad = run.unreadable_snapshots()
    if not bad:
        return ""
    path, why = next(iter(bad.items()))
    more = f" and {len(bad) - 1} more" if len(bad) > 1 else ""
    return f" ({path} is unreadable: {why}{more})"


def _print_json(obj):
    from .jsonsafe import clean

    typer.echo(json.dumps(clean(obj), indent=2))


def _f(x, fmt="{:.4f}"):
    try:
        return fmt.format(x) if x is not None and math.isfinite(x) else "-"
    except (TypeError, ValueError):
        return str(x)


def _pct(x, digits=3):
    return _f(None if x is None else 100.0 * x, "{:+.%df} %%" % digits)


def _print_figures(paths):
    for p in paths:
        console.print(f"figure: {p}", highlight=False, soft_wrap=True)


def _short(run) -> str:
    return run.dir.name or str(run.dir)


# ---------------------------------------------------------------------------------------------
def energy(
    runs: List[Path] = typer.Argument(..., help="run directories (or their run.h5)"),
    json_out: bool = typer.Option(False, "--json", help="print the results as JSON"),
    log: bool = typer.Option(False, "--log", help="log scale for E_k/E_k(0)"),
    skip: float = typer.Option(1.0, "--skip", help="periods skipped before the E_m fit"),
    out: Optional[Path] = typer.Option(None, "--out", "-o",
                                       help="figure directory (default: the first run's)"),
    fmt: str = typer.Option("png", "--format", help="figure format: png, pdf, svg"),
    no_plot: bool = typer.Option(False, "--no-plot", help="no figures"),
    arrangement: bool = typer.Option(False, "--arrangement",
                                     help="plot the closest-pair distance q_min and the "
                                          "clustering index under E_k"),
):
    """Decay rate, energy budget and E_k/E_k(0) figure of one or more runs.

    Fits beta both ways of docs/method.md §9.3 (E_k maxima; ln E_m after --skip periods), over the
    whole run and over each period, and reports beta/beta_Lighthill, beta/beta_exact and Re_eff;
    splits E_m(t) - E_m(0) into the works of the viscous term, the walls and the density
    diffusion and the time-integration rest, as fractions of E_m(0) (method.md §9.2).
    """
    from .analysis.energy import analyze_energy, energy_budget

    fmt = _check_format(fmt)
    if not (skip >= 0 and math.isfinite(skip)):
        fail(f"--skip {skip}: must be a finite number of periods >= 0")
    opened = [_open(p) for p in runs]
    if arrangement and no_plot:
        fail("--arrangement draws a figure; it cannot be used with --no-plot")
    if arrangement:
        lacking = [str(r.dir) for r in opened if "q_min" not in r.energy]
        if lacking:
            fail(f"{lacking[0]}: the run file has no arrangement history (/energy/q_min); "
                 "it was written by an older sphwave")
    results = []
    for run in opened:
        try:
            results.append(analyze_energy(run, skip_periods=skip))
        except _user_errors() as exc:
            fail(str(exc))
    figures = []
    if not no_plot:
        from .analysis.plots import plot_energy_budget, plot_energy_decay

        d = _out_dir(out, opened[0].dir)
        suffix = "_log" if log else ""
        maxima = [(r["ek_maxima"]["times"], r["ek_maxima"]["values"]) for r in results]
        try:
            figures.append(plot_energy_decay(opened, d / f"energy_decay{suffix}.{fmt}", log=log,
                                             maxima=maxima, arrangement=arrangement))
            figures.append(plot_energy_budget(opened, [energy_budget(r.energy) for r in opened],
                                              d / f"energy_budget.{fmt}"))
        except OSError as exc:
            fail(f"{d}: cannot write figure ({exc.strerror or exc})")
    if json_out:
        _print_json(dict(runs=results, figures=[str(p) for p in figures]))
        return
    from rich import box
    from rich.table import Table

    from .kernels import KERNELS

    tab = Table(title="Decay rate β (docs/method.md §9.3) against Lighthill and the exact linear "
                      "solution",
                title_style="bold", box=box.SIMPLE_HEAD, padding=(0, 1, 0, 0), pad_edge=False)
    for col in ("run", "kernel", "Re", "H/dx", "dx/h", "periods", "fit", "β/β_L", "β/β_ex",
                "Re_eff"):
        tab.add_column(col, justify="left" if col in ("run", "kernel", "fit") else "right",
                       no_wrap=col != "run")
    for r in results:
        for key, what in (("ek_maxima", "E_k max"), ("em_ripple", "E_m fit")):
            m = r[key]
            first = [Path(r["run"]).name, KERNELS[r["kernel"]].label, _f(r["Re"], "{:g}"),
                     str(r["H_dx"]), f"{r['dx_h']:.3g}", f"{r['periods']:.3g}"]
            tab.add_row(*(first if key == "ek_maxima" else [""] * len(first)), what,
                        _f(m["beta_over_lighthill"]), _f(m["beta_over_exact"]),
                        _f(m["Re_eff"], "{:.1f}"))
    console.print(tab)
    console.print(f"E_k max: ln E_k at its maxima t ≈ nT/2; E_m fit: ln E_m on t > {skip:g} T "
                  "with the ripple model ln E_m = c - β(t + sin 2ωt / 2ω); β_ex: exact "
                  "linear (docs/method.md §3.3); Re_eff = H sqrt(gH) / (β / 4k²)", highlight=False,
                  soft_wrap=False)
    ptab = Table(title="β/β_ex fitted over each period alone (E_k maxima; docs/method.md §9.3)",
                 title_style="bold", box=box.SIMPLE_HEAD, padding=(0, 1, 0, 0), pad_edge=False)
    ptab.add_column("run", min_width=8, overflow="fold")
    ptab.add_column("periods 1, 2, …", overflow="fold")
    ptab.add_column("drift", justify="right", no_wrap=True)
    for r in results:
        values = " ".join(_f(q["ek_maxima_over_exact"], "{:.3f}") for q in r["per_period"])
        drift = _pct(r["period_drift"], 1) if math.isfinite(r["period_drift"]) else "n/a"
        ptab.add_row(Path(r["run"]).name, values or "-",
                     f"[red]{drift}[/]" if r["drifting"] else drift)
    if any(r["per_period"] for r in results):
        console.print(ptab)
    notes = [f"{Path(r['run']).name}: {k}: {r[k]['note']}" for r in results
             for k in ("ek_maxima", "em_ripple") if r[k]["note"]]
    notes += [f"{Path(r['run']).name}: per-period β (E_k maxima) drifts by "
              f"{_pct(r['period_drift'])} (> 5 %): the decay is not yet exponential"
              for r in results if r["drifting"]]
    for n in notes:
        console.print(f"[yellow]note:[/] {n}", highlight=False)
    btab = Table(title="Energy budget at the last output, fractions of E_m(0) "
                       "(docs/method.md §9.2)", title_style="bold", box=box.SIMPLE_HEAD,
                 padding=(0, 1, 0, 0), pad_edge=False)
    for col in ("run", "ΔE_m", "W_ν", "W_wall", "W_diff", "time int.", "non-visc.",
                "W_ν/ΔE_m"):
        btab.add_column(col, justify="right" if col != "run" else "left", no_wrap=col != "run",
                        min_width=8 if col == "run" else None, overflow="fold")
    for r in results:
        b = r["budget"]
        btab.add_row(Path(r["run"]).name,
                     *(_f(100.0 * b[k], "{:+.3f}%") for k in (
                         "dEm_frac", "Wnu_frac", "Wwall_frac", "Wdiff_frac",
                         "time_integration_frac", "numerical_frac")),
                     _f(b["viscous_share"], "{:.4f}"))
    console.print(btab)
    console.print("ΔE_m = E_m - E_m(0); W: works of the viscous term, the walls (ghost pairs) and "
                  "the density diffusion; time int.: the rest; non-visc. = ΔE_m - W_ν",
                  highlight=False)
    _print_figures(figures)


# ---------------------------------------------------------------------------------------------
def vorticity(
    run_path: Path = typer.Argument(..., metavar="RUN", help="run directory (or its run.h5)"),
    at: List[str] = typer.Option([], "--at", help="snapshot time(s) in periods, e.g. "
                                 "--at 1 --at 3 or --at 1,3; 'last' or 'all' (default last)"),
    uncorrected: bool = typer.Option(False, "--uncorrected",
                                     help="plain SPH gradient (no first-order correction)"),
    vmax: Optional[float] = typer.Option(None, "--vmax", help="colour-scale limit of "
                                         "omega sqrt(H/g) (default: 99.5th percentile of |omega|)"),
    json_out: bool = typer.Option(False, "--json", help="print the results as JSON"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="figure directory (default: the run's)"),
    fmt: str = typer.Option("png", "--format", help="figure format: png, pdf, svg"),
    no_plot: bool = typer.Option(False, "--no-plot", help="no figures"),
):
    """Vorticity field, noise index and figure at the chosen snapshots.

    First-order corrected SPH gradient with free-slip ghosts (docs/method.md §7), stored in
    /analysis/vorticity/NNNNNN of run.h5.
    """
    from .analysis.vorticity import analyze_vorticity, store_vorticity

    fmt = _check_format(fmt)
    if vmax is not None and not (vmax > 0 and math.isfinite(vmax)):
        fail(f"--vmax {vmax}: must be a positive number")
    run = _open(run_path)
    with _store_lock(run, "sphwave analyze vorticity") if not uncorrected else nullcontext():
        indices = _select_snapshots(run, at)
        d = None if no_plot else _out_dir(out, run.dir)
        rows, figures = [], []
        for i in indices:
            try:
                res = analyze_vorticity(run, i, corrected=not uncorrected)
            except _user_errors() as exc:
                fail(str(exc))
            stored = None
            if not uncorrected:
                try:
                    stored = store_vorticity(run, res)
                except _STORE_ERRORS as exc:
                    warn(f"{run.file}: vorticity not stored ({_why(exc)})")
            if d is not None:
                from .analysis.plots import plot_vorticity

                tag = "_uncorrected" if uncorrected else ""
                try:
                    figures.append(plot_vorticity(
                        res["snapshot"], res["omega"], run.case,
                        d / f"vorticity{tag}_{i:06d}.{fmt}", vmax=vmax,
                        title_extra=" (uncorrected)" if uncorrected else ""))
                except OSError as exc:
                    fail(f"{d}: cannot write figure ({exc.strerror or exc})")
            row = {k: v for k, v in res.items() if k not in ("omega", "snapshot")}
            row["stored"] = stored
            rows.append(row)
        if json_out:
            _print_json(dict(run=str(run.dir), snapshots=rows, figures=[str(p) for p in figures]))
            return
        from rich.table import Table

        from rich import box

        tab = Table(title=f"Vorticity, {_short(run)} ({'plain' if uncorrected else 'corrected'} "
                          "gradient, ghosts included)", title_style="bold", box=box.SIMPLE_HEAD)
        for col in ("t/T", "noise N_ω", "rms ω bulk", "max |ω| surface", "P_ν/P_D", "singular"):
            tab.add_column(col, justify="right")
        for r in rows:
            tab.add_row(_f(r["periods"], "{:.3g}"), _f(r["noise_index"], "{:.3e}"),
                        _f(r["bulk_rms"], "{:.3e}"), _f(r["surface_max"], "{:.3e}"),
                        _f(r.get("P_ratio"), "{:.4f}"), str(r["n_singular"]))
        console.print(tab)
        console.print(f"ω in units of sqrt(g/H); bulk = deeper than "
                      f"{rows[0]['layer_depth']:.3g} H = max(2h, 5δ), δ = sqrt(2ν/ω) the viscous "
                      "surface layer; noise N_ω = rms(ω - S[ω]) over the bulk / (k u_rms), S the "
                      "kernel (Shepard) average, u_rms = sqrt(2E_m/M): ~1e-3 clean, ≳ 1e-2 noisy; "
                      "P_ν/P_D: viscous-term power over -2μ∫D:D dV from the corrected gradients",
                      highlight=False)
        stored = [r["stored"] for r in rows if r["stored"]]
        if stored:
            console.print(f"stored in {run.file}: /analysis/vorticity/ "
                          + " ".join(n.rsplit("/", 1)[-1] for n in stored), highlight=False)
        _print_figures(figures)


# ---------------------------------------------------------------------------------------------
def rdf(
    run_path: Path = typer.Argument(..., metavar="RUN", help="run directory (or its run.h5)"),
    at: List[str] = typer.Option([], "--at", help="snapshot time(s) in periods, 'last' or 'all' "
                                 "(default last)"),
    all_particles: bool = typer.Option(False, "--all", help="sample every fluid particle "
                                       "(default: only those > 2h from walls and surface)"),
    dq: float = typer.Option(0.01, "--dq", help="bin width in q = r/h"),
    json_out: bool = typer.Option(False, "--json", help="print the results as JSON"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="figure directory (default: the run's)"),
    fmt: str = typer.Option("png", "--format", help="figure format: png, pdf, svg"),
    no_plot: bool = typer.Option(False, "--no-plot", help="no figures"),
):
    """Radial particle density function and clustering index at the chosen snapshots.

    docs/method.md §8.1, compared with the initial lattice; clustering index = share of pairs
    closer than dx/2.
    """
    from .analysis.rdf import analyze_rdf, lattice_reference, store_rdf

    fmt = _check_format(fmt)
    if not (0.0 < dq <= 0.5):
        fail(f"--dq {dq}: must be in (0, 0.5]")
    run = _open(run_path)
    with _store_lock(run, "sphwave analyze rdf"):
        indices = _select_snapshots(run, at)
        d = None if no_plot else _out_dir(out, run.dir)
        ref = lattice_reference(run.case, all_particles, dq=dq)
        rows, figures = [], []
        for i in indices:
            try:
                res = analyze_rdf(run, i, all_particles=all_particles, dq=dq)
            except _user_errors() as exc:
                fail(str(exc))
            try:
                res["stored"] = store_rdf(run, res)
            except _STORE_ERRORS as exc:
                res["stored"] = None
                warn(f"{run.file}: rdf not stored ({_why(exc)})")
            if d is not None:
                from .analysis.plots import plot_rdf

                tag = "_all" if all_particles else ""
                try:
                    figures.append(plot_rdf(res, ref, run.case, d / f"rdf{tag}_{i:06d}.{fmt}"))
                except OSError as exc:
                    fail(f"{d}: cannot write figure ({exc.strerror or exc})")
            rows.append(res)
        if json_out:
            keep = ("index", "t", "periods", "step", "n_samples", "n_pairs", "clustering",
                    "inner_share", "all_particles", "dq", "q", "rho_r")
            _print_json(dict(run=str(run.dir), lattice_clustering=ref["clustering"],
                             snapshots=[{k: r[k] for k in keep} for r in rows],
                             figures=[str(p) for p in figures]))
            return
        from rich.table import Table

        from rich import box

        tab = Table(title=f"Radial particle density, {_short(run)} "
                          f"({'all particles' if all_particles else 'samples > 2h from walls and surface'})",
                    title_style="bold", box=box.SIMPLE_HEAD)
        for col in ("t/T", "samples", "pairs/sample", "clustering", "peak ρ_r", "lattice peak"):
            tab.add_column(col, justify="right")
        for r in rows:
            tab.add_row(_f(r["periods"], "{:.3g}"), str(r["n_samples"]),
                        _f(r["n_pairs"] / max(r["n_samples"], 1), "{:.2f}"),
                        _f(r["clustering"], "{:.3e}"), _f(float(r["rho_r"].max()), "{:.3g}"),
                        _f(float(ref["rho_r"].max()), "{:.3g}"))
        console.print(tab)
        where = f"; stored in {run.file}: /analysis/rdf" if any(r["stored"] for r in rows) else ""
        console.print("clustering = share of the pairs within 2h closer than dx/2 (0 for the initial "
                      f"lattice){where}", highlight=False)
        _print_figures(figures)


# ---------------------------------------------------------------------------------------------
def kernels(
    plot: bool = typer.Option(False, "--plot", help="figures of W, W'' (fig. 1) and the "
                              "Fourier transforms (fig. 2)"),
    kernel: List[str] = typer.Option([], "--kernel", "-k", help="kernels to plot "
                                     "(default: wendland_c2 and renormalized_gaussian)"),
    json_out: bool = typer.Option(False, "--json", help="print the table as JSON"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="figure directory (default: .)"),
    fmt: str = typer.Option("png", "--format", help="figure format: png, pdf, svg"),
):
    """Table of kernel properties; --plot for W, W'' and the Fourier transforms.

    docs/method.md §4: normalisation, W(0), zero of W'', second moment, lattice neighbours,
    spectra.
    """
    from .analysis.kernelprops import kernel_table
    from .kernels import KERNELS

    fmt = _check_format(fmt)
    names = kernel or ["wendland_c2", "renormalized_gaussian"]
    for n in names:
        if n not in KERNELS:
            fail(f"--kernel {n}: unknown kernel; choose one of {', '.join(KERNELS)}")
    table = kernel_table()
    figures = []
    if plot:
        from .analysis.plots import plot_kernels, plot_spectra

        d = _out_dir(out, Path("."))
        try:
            figures.append(plot_kernels(names, d / f"kernels.{fmt}"))
            cross = table["crossover_wc2_rgk"] if set(names) >= {"wendland_c2",
                                                                 "renormalized_gaussian"} else None
            figures.append(plot_spectra(names, d / f"kernel_spectra.{fmt}", crossover=cross))
        except OSError as exc:
            fail(f"{d}: cannot write figure ({exc.strerror or exc})")
    if json_out:
        _print_json(dict(table, figures=[str(p) for p in figures]))
        return
    from rich.table import Table

    from rich import box

    tab = Table(title="Kernels in 2D, support 2h, W = σ/h² w(q) (docs/method.md §4)", title_style="bold",
                box=box.SIMPLE_HEAD, padding=(0, 1, 0, 0), pad_edge=False)
    for col in ("kernel", "σ", "∫W dA", "W(0)h²", "W''=0 at", "∫q²W", "Ŵ(k_n=1)", "Ŵ<0 at"):
        tab.add_column(col, justify="left" if col == "kernel" else "right")
    for r in table["kernels"]:
        tab.add_row(r["label"], f"{r['sigma']:.7f}", f"{r['normalisation']:.7f}",
                    f"{r['W0']:.6f}", f"{r['d2w_zero']:.7f}", f"{r['second_moment']:.4f}",
                    f"{r['spectrum_k1']:.2e}", _f(r["spectrum_sign_change"], "{:.3f}"))
    console.print(tab)
    r0 = table["kernels"][0]
    console.print("kernels: " + ", ".join(f"{r['label']} = {r['name']}" for r in table["kernels"]),
                  highlight=False)
    console.print(f"W''=0 at: W'' < 0 below this q; ∫q²W: second moment in h²; Ŵ<0 at: first "
                  f"k_n = κh/2π where the Fourier transform changes sign; |Ŵ_RGK| < Ŵ_WC2 for "
                  f"k_n > {table['crossover_wc2_rgk']:.4f}", highlight=False)
    console.print(f"lattice neighbours (0 < q < 2, every kernel): {r0['neighbours_0_5']} at "
                  f"dx/h = 0.5 (h = 2dx), {r0['neighbours_0_222']} at dx/h = 0.222 (h = 4.5dx)",
                  highlight=False)
    _print_figures(figures)


# ---------------------------------------------------------------------------------------------
def export(
    run_path: Path = typer.Argument(..., metavar="RUN", help="run directory (or its run.h5)"),
    fmt: str = typer.Option("vtu", "--format", help="export format (vtu)"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="output directory "
                                       "(default: RUN/vtu)"),
    at: List[str] = typer.Option([], "--at", help="only these snapshot times in periods "
                                 "(default: all)"),
):
    """Write one VTU per snapshot and a .pvd time series for ParaView.

    Point data x, y, u, v, velocity, rho, p, m, and vorticity where `analyze vorticity`
    stored it.
    """
    from .export import VTU_DIR, export_run

    if fmt.lower() != "vtu":
        fail(f"--format {fmt}: choose vtu")
    run = _open(run_path)
    indices = _select_snapshots(run, at) if at else None
    if indices is None and not run.snapshot_index():
        fail(f"{run.file}: holds no readable snapshots" + _unreadable_note(run))
    if indices is None:
        for path, why in run.unreadable_snapshots().items():
            warn(f"{path}: unreadable snapshot skipped ({why})")
    d = _out_dir(out, run.dir / VTU_DIR)
    try:
        res = export_run(run.dir, d, indices=indices)
    except _user_errors() as exc:
        fail(str(exc))
    except OSError as exc:
        fail(f"{d}: cannot write ({exc.strerror or exc})")
    console.print(f"wrote {len(res['files'])} VTU files "
                  f"({len(res['with_vorticity'])} with vorticity) to {d}", highlight=False,
                  soft_wrap=True)
    console.print(f"collection: {res['pvd']}", highlight=False, soft_wrap=True)


# ---------------------------------------------------------------------------------------------
def register(app: typer.Typer) -> None:
    """Add `analyze energy|vorticity|rdf`, `kernels` and `export` to the sphwave app."""
    analyze = typer.Typer(no_args_is_help=True, add_completion=False,
                          help="Analyse run files: energy decay and budget, vorticity, rdf.")
    analyze.command("energy")(energy)
    analyze.command("vorticity")(vorticity)
    analyze.command("rdf")(rdf)
    app.add_typer(analyze, name="analyze")
    app.command("kernels")(kernels)
    app.command("export")(export)
