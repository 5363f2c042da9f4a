"""The sweep report: a Markdown + self-contained HTML document with the run table, the
paper-style figures of WC2 and RGK side by side, and the convergence of the decay-rate error
with H/dx.

Reads only run directories (run.h5) and the sweep's output directory (sphcli.manifest); never
the solver. Each run's figures come from its summary (sphcli.analysis.summary), cached in
RUN_DIR/summary.json, which the sweep's workers fill right after a run finishes.
"""
from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional

from .analysis.summary import FITS, cached_run_summary, regular_snapshots

KERNEL_ORDER = ("wendland_c2", "renormalized_gaussian")


class ReportError(Exception):
    """A report that cannot be built as asked (no sweep directory, no runs); one-line message."""


# ================================================================= collecting a sweep


@dataclass
class Row:
    """One run in the report: manifest entry plus summary (None when the run has no run.h5)."""

    name: str
    dir: Path
    status: str
    error: Optional[str]
    params: dict
    summary: Optional[dict]
    wall_time: Optional[float] = None

    def get(self, key, default=None):
        if self.summary is not None and self.summary.get(key) is not None:
            return self.summary[key]
        short = {"kernel": "discretization.kernel", "Re": "physics.Re", "H_dx": "discretization.H_dx",
                 "dx_h": "discretization.dx_h"}.get(key)
        if short and short in self.params:
            return self.params[short]
        return default

    def metric(self, key: str, fit: str):
        if self.summary is None:
            return None
        if key in ("beta_over_lighthill", "beta_over_exact", "Re_eff"):
            fits = self.summary.get("fits") or {}
            return (fits.get(fit) or {}).get(key)
        return self.summary.get(key)


def collect(sweep_dir: str | Path, progress: Callable[[str], None] | None = None,
            refresh: bool = False) -> tuple[dict, list[Row]]:
    """The manifest (or a stand-in made from the run directories found) and one Row per run."""
    from .rundir.layout import RUN_FILE
    from .rundir.manifest import read_manifest
    from .rundir.runfile import RunFileError

    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise ReportError(f"{sweep_dir}: no such directory" if not sweep_dir.exists()
                          else f"{sweep_dir}: not a directory")
    manifest = read_manifest(sweep_dir)
    if manifest is None:
        dirs = sorted(p.parent for p in sweep_dir.glob(f"*/{RUN_FILE}"))
        if (sweep_dir / RUN_FILE).exists():
            dirs = [sweep_dir]
        if not dirs:
            raise ReportError(f"{sweep_dir}: not a sweep directory (no sweep.json and no run "
                              "directories with run.h5)")
        manifest = dict(sweep=sweep_dir.name, runs=[dict(name=p.name, dir=str(p.relative_to(sweep_dir))
                                                          if p != sweep_dir else ".", params={},
                                                          status=None, error=None) for p in dirs])
    entries = manifest.get("runs") or []
    if not entries:
        raise ReportError(f"{sweep_dir}: the sweep manifest lists no runs")
    rows = []
    for e in entries:
        d = sweep_dir / str(e.get("dir") or e["name"])
        summary = None
        status = e.get("status")
        error = e.get("error")
        if (d / RUN_FILE).exists():
            if progress is not None:
                progress(e["name"])
            try:
                summary = cached_run_summary(d, refresh=refresh)
                rs = summary.get("status")
                if rs == "finished" or status not in ("failed", "lost", "unstable"):
                    status = rs or status
            except RunFileError as exc:
                error = error or str(exc)
                status = status or "unreadable"
        rows.append(Row(name=e["name"], dir=d, status=status or "missing", error=error,
                        params=e.get("params") or {}, summary=summary,
                        wall_time=(summary or {}).get("wall_time") or e.get("wall_time")))
    return manifest, rows


# ================================================================= figures


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _kernel_rank(kernel: str) -> tuple:
    return (KERNEL_ORDER.index(kernel) if kernel in KERNEL_ORDER else len(KERNEL_ORDER), kernel)


def _label(kernel: Optional[str]) -> str:
    from .kernels import KERNELS

    return KERNELS[kernel].label if kernel in KERNELS else str(kernel)


def _fmt_re(x) -> str:
    if x is None:
        return "-"
    return "inf" if isinstance(x, float) and math.isinf(x) else f"{x:g}"


def _safe(text: str) -> str:
    import re

    return re.sub(r"[^A-Za-z0-9._-]+", "-", text)


def groups(rows: list[Row], swept: list[str]) -> list[tuple[str, str, list[Row]]]:
    """Runs that differ only in the kernel, for the side-by-side figures: (title, file tag, rows
    in kernel order)."""
    from .rundir.naming import run_name_part

    out: dict[tuple, list[Row]] = {}
    for r in rows:
        if r.summary is None:
            continue
        if swept:
            key = tuple((k, json.dumps(r.params.get(k))) for k in swept if k != "discretization.kernel")
        else:
            key = (("Re", r.get("Re")), ("H_dx", r.get("H_dx")), ("dx_h", r.get("dx_h")))
        out.setdefault(key, []).append(r)
    result = []
    for _key, rs in out.items():
        rs.sort(key=lambda r: _kernel_rank(r.get("kernel")))
        r0 = rs[0]
        title = f"Re {_fmt_re(r0.get('Re'))}, H/dx {r0.get('H_dx')}, dx/h {r0.get('dx_h'):.3g}"
        extra = [f"{k.split('.')[-1]} {r0.params.get(k)}" for k in swept
                 if k not in ("discretization.kernel", "physics.Re", "discretization.H_dx",
                              "discretization.dx_h")]
        if extra:
            title += ", " + ", ".join(extra)
        if swept:
            tag = "_".join(run_name_part(k, r0.params.get(k)) for k in swept
                           if k != "discretization.kernel") or "all"
        else:
            tag = "_".join(run_name_part(k, r0.get(k.split(".")[-1])) for k in
                           ("physics.Re", "discretization.H_dx", "discretization.dx_h"))
        result.append((title, tag, rs))
    return result


def _common_snapshot(runs) -> list[Optional[int]]:
    """For runs shown side by side: the snapshot of each at the latest time all of them reached."""
    lasts = []
    for run in runs:
        s = regular_snapshots(run)
        lasts.append(s[-1][1] / run.case.period if s else None)
    have = [t for t in lasts if t is not None]
    if not have:
        return [None] * len(runs)
    t_common = min(have)
    out = []
    for run in runs:
        s = regular_snapshots(run)
        if not s:
            out.append(None)
            continue
        best = min(s, key=lambda x: abs(x[1] / run.case.period - t_common))
        out.append(best[0])
    return out


def pair_figures(title: str, tag: str, rows: list[Row], fig_dir: Path) -> dict:
    """Energy decay of the group's runs (one plot, theory overlaid), and each run's vorticity field
    and radial particle density at a common time, in kernel order (WC2, RGK, ...)."""
    from .analysis import plots
    from .analysis.energy import analyze_energy
    from .rundir.runfile import open_run

    runs = [open_run(r.dir) for r in rows]
    res: dict[str, Any] = dict(title=title, rows=rows, energy=None, vorticity=[], rdf=[], notes=[])
    try:
        maxima = []
        for run in runs:
            try:
                e = analyze_energy(run)["ek_maxima"]
                maxima.append((e["times"], e["values"]))
            except Exception:
                maxima.append(None)
        res["energy"] = plots.plot_energy_decay(runs, fig_dir / f"energy_{tag}.png", maxima=maxima)
    except Exception as exc:
        res["notes"].append(f"energy figure failed: {type(exc).__name__}: {exc}")
    snaps = _common_snapshot(runs)
    for row, run, idx in zip(rows, runs, snaps):
        vfig = rfig = None
        if idx is not None:
            try:
                from .analysis.vorticity import analyze_vorticity

                v = analyze_vorticity(run, idx)
                vfig = plots.plot_vorticity(v["snapshot"], v["omega"], run.case,
                                            fig_dir / f"vorticity_{_safe(row.name)}.png")
            except Exception as exc:
                res["notes"].append(f"{row.name}: vorticity figure failed: {type(exc).__name__}: {exc}")
            try:
                from .analysis import AnalysisError
                from .analysis.rdf import analyze_rdf, lattice_reference

                allp = False
                try:
                    rd = analyze_rdf(run, idx)
                except AnalysisError:
                    allp = True
                    rd = analyze_rdf(run, idx, all_particles=True)
                ref = lattice_reference(run.case, all_particles=allp)
                rfig = plots.plot_rdf(rd, ref, run.case, fig_dir / f"rdf_{_safe(row.name)}.png")
            except Exception as exc:
                res["notes"].append(f"{row.name}: rdf figure failed: {type(exc).__name__}: {exc}")
        res["vorticity"].append(vfig)
        res["rdf"].append(rfig)
    return res


def convergence_series(rows: list[Row], fit: str) -> list[dict]:
    """|β/β_exact - 1| against H/dx per (kernel, Re, dx/h) over finished runs, with the fitted
    order p of err ~ (H/dx)^-p (least squares in log-log; needs two or more resolutions)."""
    series: dict[tuple, dict] = {}
    for r in rows:
        if r.status != "finished":
            continue
        ratio = r.metric("beta_over_exact", fit)
        hdx = r.get("H_dx")
        if ratio is None or hdx is None or not math.isfinite(ratio):
            continue
        err = abs(ratio - 1.0)
        if err <= 0:
            continue
        key = (r.get("kernel"), r.get("Re"), r.get("dx_h"))
        s = series.setdefault(key, dict(kernel=key[0], Re=key[1], dx_h=key[2], points={}))
        s["points"][int(hdx)] = err
    out = []
    for key in sorted(series, key=lambda k: (_kernel_rank(k[0]), k[1] or 0, -(k[2] or 0))):
        s = series[key]
        pts = sorted(s["points"].items())
        s["H_dx"] = [p[0] for p in pts]
        s["error"] = [p[1] for p in pts]
        s["order"] = None
        if len(pts) >= 2:
            import numpy as np

            x = np.log(np.array(s["H_dx"], dtype=float))
            y = np.log(np.array(s["error"]))
            slope = np.polyfit(x, y, 1)[0]
            s["order"] = float(-slope)
        del s["points"]
        out.append(s)
    return out


def plot_convergence(series: list[dict], path: Path, fit: str) -> Optional[Path]:
    """Log-log |β/β_exact - 1| against H/dx, one line per (kernel, Re, dx/h), fitted order in the legend."""
    usable = [s for s in series if len(s["H_dx"]) >= 2]
    if not usable:
        return None
    import numpy as np

    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    markers = "osD^vP*X"
    for n, s in enumerate(usable):
        lab = (f"{_label(s['kernel'])}, Re {_fmt_re(s['Re'])}, dx/h {s['dx_h']:.3g}: "
               f"order {s['order']:.2f}")
        line, = ax.loglog(s["H_dx"], s["error"], marker=markers[n % len(markers)], lw=1.2, label=lab)
        h = np.array(s["H_dx"], dtype=float)
        c = np.exp(np.mean(np.log(s["error"]) + s["order"] * np.log(h)))
        hh = np.geomspace(h.min(), h.max(), 20)
        ax.loglog(hh, c * hh ** (-s["order"]), ":", lw=0.8, color=line.get_color())
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    ticks = sorted({h for s in usable for h in s["H_dx"]})
    ax.set_xticks(ticks)
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("H / dx")
    ax.set_ylabel(r"$|\beta_{SPH} / \beta_{exact} - 1|$")
    ax.set_title(f"Convergence of the decay-rate error ({'E_k maxima' if fit == 'ek_maxima' else 'E_m'} fit)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, framealpha=0.9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight", dpi=130)
    plt.close(fig)
    return path


# ================================================================= the documents


def _f(x, fmt="{:.4f}") -> str:
    try:
        return fmt.format(x) if x is not None and math.isfinite(x) else "-"
    except (TypeError, ValueError):
        return str(x)


def _pct(x) -> str:
    return _f(None if x is None else 100.0 * x, "{:+.3f} %")


def format_seconds(s) -> str:
    if s is None or not math.isfinite(s):
        return "-"
    if s < 60:
        return f"{s:.1f} s"
    if s < 3600:
        return f"{s / 60:.1f} min"
    return f"{s / 3600:.2f} h"


TABLE_COLUMNS = ("run", "status", "kernel", "Re", "H/dx", "dx/h", "particles", "β/β_L", "β/β_exact",
                 "Re_eff", "viscous W_ν/E_m(0)", "numerical/E_m(0)", "walls W_wall/E_m(0)",
                 "β drift per period", "vorticity noise N_ω", "clustering", "first rdf peak",
                 "min q_min", "max clustering", "wall time")


def table_rows(rows: list[Row], fit: str) -> list[list[str]]:
    out = []
    for r in rows:
        dxh = r.get("dx_h")
        out.append([
            r.name, r.status, _label(r.get("kernel")) if r.get("kernel") else "-",
            _fmt_re(r.get("Re")), str(r.get("H_dx", "-")), _f(dxh, "{:.3g}"),
            str(r.get("n_fluid", "-")),
            _f(r.metric("beta_over_lighthill", fit)), _f(r.metric("beta_over_exact", fit)),
            _f(r.metric("Re_eff", fit), "{:.1f}"), _pct(r.metric("Wnu_frac", fit)),
            _pct(r.metric("numerical_frac", fit)), _pct(r.get("Wwall_frac")),
            _pct(r.get("period_drift")), _f(r.metric("noise_index", fit), "{:.3e}"),
            _f(r.metric("clustering", fit), "{:.3e}"), _f(r.get("rdf_peak"), "{:.1f}"),
            _f(r.get("q_min_min"), "{:.3f}"), _f(r.get("clustering_max"), "{:.3e}"),
            format_seconds(r.wall_time)])
    return out


FIT_TEXT = {"ek_maxima": "least squares of ln E_k at its maxima t ≈ nT/2 (docs/method.md §9.3 method 1)",
            "em_ripple": "ln E_m on t > T with the ripple model (docs/method.md §9.3 method 2)"}

LEGEND = ("β/β_L, β/β_exact: fitted decay rate over Lighthill's and over the exact linear one "
          "(docs/method.md §3); Re_eff = H sqrt(gH) / (β / 4k²); viscous W_ν, numerical "
          "(= E_m - E_m(0) - W_ν) and walls W_wall (the part of it the ghost walls did): the "
          "energy budget at the last output, as fractions of E_m(0) (method.md §9.2); β drift: the "
          "largest change of the per-period β from the first period's (method.md §9.3); N_ω: rms "
          "vorticity below the viscous surface layer over k u_rms, clustering: share of the "
          "pairs within 2h closer than dx/2, and the first rdf peak (lattice: the value at t = 0), "
          "all at the last snapshot (t/T in the notes where it is not the end); min q_min and max "
          "clustering: over the whole run's history (method.md §8.2).")


@dataclass
class Report:
    markdown: Path
    html: Path
    figures: list[Path]
    rows: list[Row]
    convergence: list[dict]
    notes: list[str] = field(default_factory=list)


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _img_md(path: Optional[Path], base: Path, alt: str) -> str:
    if path is None:
        return "(no figure)"
    return f"![{alt}]({Path(os.path.relpath(path, base)).as_posix()})"


def _img_html(path: Optional[Path], alt: str) -> str:
    if path is None:
        return "<p class='none'>(no figure)</p>"
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f"<img alt='{html.escape(alt)}' src='data:image/png;base64,{data}'>"


def build_report(sweep_dir: str | Path, out: str | Path | None = None, fit: str = "ek_maxima",
                 figures: bool = True, progress: Callable[[str], None] | None = None,
                 refresh: bool = False) -> Report:
    """Write OUT/report.md (figures in OUT/figures) and OUT/report.html (figures embedded);
    OUT defaults to SWEEP_DIR/report."""
    if fit not in FITS:
        raise ReportError(f"--fit {fit}: choose one of {', '.join(FITS)}")
    sweep_dir = Path(sweep_dir)
    manifest, rows = collect(sweep_dir, progress, refresh=refresh)
    out_dir = Path(out) if out is not None else sweep_dir / "report"
    fig_dir = out_dir / "figures"
    try:
        fig_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f"{out_dir}: cannot create ({exc.strerror or exc})") from None
    swept = list(manifest.get("swept_keys") or [])
    notes: list[str] = []
    pairs = []
    figs: list[Path] = []
    if figures:
        for title, tag, rs in groups(rows, swept):
            if progress is not None:
                progress(f"figures: {title}")
            pf = pair_figures(title, tag, rs, fig_dir)
            pairs.append(pf)
            notes.extend(pf["notes"])
            figs.extend(p for p in [pf["energy"], *pf["vorticity"], *pf["rdf"]] if p is not None)
    conv = convergence_series(rows, fit)
    conv_fig = plot_convergence(conv, fig_dir / "convergence.png", fit) if figures else None
    if conv_fig is not None:
        figs.append(conv_fig)
    for r in rows:
        if r.error:
            notes.append(f"{r.name} ({r.status}): {r.error}")
        if r.summary:
            for n in r.summary.get("notes") or []:
                notes.append(f"{r.name}: {n}")
            sp, pr = r.summary.get("snapshot_periods"), r.summary.get("periods")
            if sp is not None and pr is not None and abs(sp - pr) > 1e-6 * max(1.0, pr):
                notes.append(f"{r.name}: N_ω and clustering at t = {sp:.3g} T (last snapshot)")

    title = f"sphwave sweep report: {manifest.get('sweep', sweep_dir.name)}"
    counts: dict[str, int] = {}
    for r in rows:
        counts[r.status] = counts.get(r.status, 0) + 1
    status_line = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
    created = _dt.datetime.now().isoformat(timespec="seconds")
    tab = table_rows(rows, fit)

    # ---- markdown
    md = [f"# {title}", "",
          f"{len(rows)} runs ({status_line}); sweep directory `{sweep_dir}`"
          + (f", sweep file `{manifest['source']}`" if manifest.get("source") else "")
          + f"; report written {created}.", "",
          f"Decay rate β: {FIT_TEXT[fit]}.", "", "## Runs", "",
          "| " + " | ".join(TABLE_COLUMNS) + " |",
          "|" + "|".join("---" if i < 3 else "---:" for i in range(len(TABLE_COLUMNS))) + "|"]
    md += ["| " + " | ".join(_md_escape(c) for c in row) + " |" for row in tab]
    md += ["", LEGEND, ""]
    if pairs:
        md += ["## WC2 and RGK side by side", ""]
        for pf in pairs:
            labels = [_label(r.get("kernel")) for r in pf["rows"]]
            md += [f"### {pf['title']}", "", _img_md(pf["energy"], out_dir, "kinetic energy decay"), "",
                   "| " + " | ".join(labels) + " |", "|" + "|".join(":---:" for _ in labels) + "|",
                   "| " + " | ".join(_img_md(p, out_dir, f"vorticity {lab}")
                                     for p, lab in zip(pf["vorticity"], labels)) + " |",
                   "| " + " | ".join(_img_md(p, out_dir, f"radial particle density {lab}")
                                     for p, lab in zip(pf["rdf"], labels)) + " |", ""]
    md += ["## Convergence of the decay-rate error with H/dx", ""]
    if conv_fig is not None:
        md += [_img_md(conv_fig, out_dir, "convergence"), ""]
    if conv:
        md += ["| kernel | Re | dx/h | H/dx | \\|β/β_exact - 1\\| | fitted order |",
               "|---|---:|---:|---|---|---:|"]
        for s in conv:
            md.append(f"| {_label(s['kernel'])} | {_fmt_re(s['Re'])} | {s['dx_h']:.3g} | "
                      f"{', '.join(map(str, s['H_dx']))} | "
                      f"{', '.join(f'{e:.3g}' for e in s['error'])} | {_f(s['order'], '{:.2f}')} |")
        md.append("")
    if not any(len(s["H_dx"]) >= 2 for s in conv):
        md += ["No (kernel, Re, dx/h) series has finished runs at two or more resolutions: "
               "no order fitted.", ""]
    if notes:
        md += ["## Notes", ""] + [f"- {_md_escape(n)}" for n in notes] + [""]
    md_path = out_dir / "report.md"
    md_path.write_text("\n".join(md))

    # ---- html
    e = html.escape
    h = ["<!DOCTYPE html><html><head><meta charset='utf-8'>", f"<title>{e(title)}</title>",
         "<style>body{font-family:sans-serif;margin:2em;max-width:1500px}"
         "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 6px}"
         "th{background:#eee}td.n{text-align:right}.pair{display:flex;gap:1em;flex-wrap:wrap}"
         ".pair figure{margin:0;flex:1 1 45%}.pair img,.one img{max-width:100%}"
         "figcaption{font-weight:bold;text-align:center}.none{color:#888}"
         "tr.failed td,tr.unstable td,tr.lost td{background:#fdd}</style></head><body>",
         f"<h1>{e(title)}</h1>",
         f"<p>{len(rows)} runs ({e(status_line)}); sweep directory <code>{e(str(sweep_dir))}</code>"
         + (f", sweep file <code>{e(str(manifest['source']))}</code>" if manifest.get("source") else "")
         + f"; report written {e(created)}.</p>",
         f"<p>Decay rate β: {e(FIT_TEXT[fit])}.</p>", "<h2>Runs</h2><table><tr>"
         + "".join(f"<th>{e(c)}</th>" for c in TABLE_COLUMNS) + "</tr>"]
    for r, row in zip(rows, tab):
        h.append(f"<tr class='{e(r.status)}'>" + "".join(
            f"<td{' class=n' if i >= 3 else ''}>{e(c)}</td>" for i, c in enumerate(row)) + "</tr>")
    h += ["</table>", f"<p>{e(LEGEND)}</p>"]
    if pairs:
        h.append("<h2>WC2 and RGK side by side</h2>")
        for pf in pairs:
            labels = [_label(r.get("kernel")) for r in pf["rows"]]
            h += [f"<h3>{e(pf['title'])}</h3>", f"<div class='one'>{_img_html(pf['energy'], 'energy')}</div>"]
            for kind in ("vorticity", "rdf"):
                h.append("<div class='pair'>" + "".join(
                    f"<figure><figcaption>{e(lab)}: {e(r.name)}</figcaption>{_img_html(p, kind)}</figure>"
                    for p, lab, r in zip(pf[kind], labels, pf["rows"])) + "</div>")
    h.append("<h2>Convergence of the decay-rate error with H/dx</h2>")
    if conv_fig is not None:
        h.append(f"<div class='one'>{_img_html(conv_fig, 'convergence')}</div>")
    if conv:
        h.append("<table><tr><th>kernel</th><th>Re</th><th>dx/h</th><th>H/dx</th>"
                 "<th>|β/β_exact - 1|</th><th>fitted order</th></tr>")
        for s in conv:
            h.append(f"<tr><td>{e(_label(s['kernel']))}</td><td class=n>{e(_fmt_re(s['Re']))}</td>"
                     f"<td class=n>{s['dx_h']:.3g}</td><td>{e(', '.join(map(str, s['H_dx'])))}</td>"
                     f"<td>{e(', '.join(f'{x:.3g}' for x in s['error']))}</td>"
                     f"<td class=n>{e(_f(s['order'], '{:.2f}'))}</td></tr>")
        h.append("</table>")
    if not any(len(s["H_dx"]) >= 2 for s in conv):
        h.append("<p>No (kernel, Re, dx/h) series has finished runs at two or more resolutions: "
                 "no order fitted.</p>")
    if notes:
        h.append("<h2>Notes</h2><ul>" + "".join(f"<li>{e(n)}</li>" for n in notes) + "</ul>")
    h.append("</body></html>")
    html_path = out_dir / "report.html"
    html_path.write_text("\n".join(h))
    return Report(markdown=md_path, html=html_path, figures=figs, rows=rows, convergence=conv,
                  notes=notes)
