"""Figures of the analyses (matplotlib, Agg backend, imported lazily: start-up time matters).

Axes use non-dimensional units: time in wave periods t/T (as `--at`, the titles and every
table), x/H, y/H, omega sqrt(H/g), q = r/h, E/E(0). Every function writes one file and returns
its path.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

FORMATS = ("png", "pdf", "svg")


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 100, "savefig.dpi": 150, "font.size": 10,
                         "axes.grid": True, "grid.alpha": 0.3, "legend.fontsize": 8})
    return plt


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


TIME_LABEL = "t / T (wave periods)"


def _fmt_re(re: float) -> str:
    return "inf" if math.isinf(re) else f"{re:g}"


def run_label(case) -> str:
    """Legend text naming kernel, Re, H/dx, dx/h and, when not plain, the scheme of a run."""
    from ..kernels import KERNELS
    from .summary import scheme_label

    d = case.discretization
    scheme = scheme_label(case)
    return (f"{KERNELS[d.kernel].label}, Re {_fmt_re(case.physics.Re)}, "
            f"H/dx {d.H_dx}, dx/h {d.dx_h:.3g}" + ("" if scheme == "plain" else f", {scheme}"))


def plot_energy_decay(runs, path, log: bool = False, maxima=None, arrangement: bool = False) -> Path:
    """E_k/E_k(0) against t/T for all runs, with the Lighthill (method.md §3.1) and exact
    linear (§3.3) curves of each distinct physical set-up (paper figs. 5, 10, 12, 16).

    `runs` is a list of Run objects; `maxima` an optional list (per run) of (times, values) of
    the E_k maxima used by the decay fit, drawn as markers. With `arrangement`, two panels below
    show the closest-pair distance q_min = r_min/h and the clustering index (docs/method.md §8.2).
    """
    from .. import theory

    plt = _plt()
    if arrangement:
        fig, (ax, aq, ac) = plt.subplots(3, 1, figsize=(7.5, 7.6), sharex=True,
                                         gridspec_kw=dict(height_ratios=[3, 1.3, 1.3]))
        for run in runs:
            e = run.energy
            aq.plot(np.asarray(e["t"]) / run.case.period, np.asarray(e["q_min"]), lw=1.0)
            ac.plot(np.asarray(e["t"]) / run.case.period, np.asarray(e["clustering"]), lw=1.0)
        aq.set_ylabel(r"$q_{min} = r_{min}/h$")
        ac.set_ylabel("pairs closer\nthan dx/2")
        ac.set_xlabel(TIME_LABEL)
        aq.set_ylim(bottom=0.0)
    else:
        fig, ax = plt.subplots(figsize=(7.5, 4.2))
    t_max = 0.0
    setups = {}
    for n, run in enumerate(runs):
        case, e = run.case, run.energy
        p = case.physics
        ts = 1.0 / case.period
        ek = np.asarray(e["Ek"])
        if ek.size == 0 or ek[0] <= 0:
            continue
        line, = ax.plot(e["t"] * ts, ek / ek[0], lw=1.2, label=run_label(case))
        if maxima is not None and maxima[n] is not None and len(maxima[n][0]):
            tm, vm = maxima[n]
            ax.plot(np.asarray(tm) * ts, np.asarray(vm) / ek[0], "o", ms=3.5, mfc="none",
                    color=line.get_color())
        t_max = max(t_max, float(e["t"][-1]) * ts)
        key = (p.Re, p.epsilon, p.H, p.g, case.L)
        setups[key] = max(setups.get(key, 0.0), float(e["t"][-1]))
    greys = ("k", "0.5", "#8c564b", "#17becf", "#bcbd22")
    for n, ((re, eps, H, g, L), t_end) in enumerate(setups.items()):
        tt = np.linspace(0.0, t_end, 1200)
        ts = 1.0 / theory.period(H, g, L)
        tag = f" (Re {_fmt_re(re)})" if len(setups) > 1 else ""
        col = greys[n % len(greys)]
        ax.plot(tt * ts, theory.lighthill_ek_ratio(tt, re, eps, H, g, L), "--", color=col,
                lw=0.9, label="Lighthill, eq. (8)" + tag)
        ax.plot(tt * ts, theory.exact_ek_ratio(tt, re, eps, H, g, L), ":", color=col, lw=1.5,
                label="exact linear (Wu et al.)" + tag)
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(r"$E_k / E_k(0)$")
    ax.set_xlim(0.0, t_max if t_max > 0 else None)
    if log:
        ax.set_yscale("log")
        ax.set_ylim(bottom=max(1e-4, ax.get_ylim()[0]))
    else:
        ax.set_ylim(0.0, 1.05)
    ax.set_title("Kinetic energy decay of the viscous standing wave")
    ax.legend(loc="best" if not log else "lower left", ncol=1, framealpha=0.9)
    return _save(fig, path)


def plot_energy_budget(runs, budgets, path) -> Path:
    """E_m - E_m(0) and the works of the viscous term and the walls, all / E_m(0); below, the
    non-viscous part E_m - E_m(0) - W_nu and the time-integration rest (docs/method.md §9.2),
    against t/T. The legends sit beside the axes, off the curves."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True,
                                 gridspec_kw=dict(height_ratios=[3, 2]))
    for run, b in zip(runs, budgets):
        tt = b["t"] / run.case.period
        em0 = b["Em0"]
        lab = run_label(run.case)
        line, = a1.plot(tt, b["dEm"] / em0, lw=1.1, zorder=3, label=lab + r": $E_m - E_m(0)$")
        a1.plot(tt, b["Wnu"] / em0, "-", lw=5, alpha=0.3, color=line.get_color(),
                zorder=2, label=lab + r": $W_\nu$ (viscous work)")
        col = line.get_color()
        a2.plot(tt, 100.0 * b["nonviscous"] / em0, lw=1.2, color=col,
                label=lab + r": $E_m - E_m(0) - W_\nu$")
        for key, style, name in (("Wwall", "--", r"$W_{wall}$"), ("Wdiff", "-.", r"$W_{diff}$"),
                                 ("Wshift", (0, (5, 1, 1, 1)), r"$W_{shift}$")):
            if np.any(b[key] != 0):
                a2.plot(tt, 100.0 * b[key] / em0, linestyle=style, lw=1.0, color=col,
                        label=f"{lab}: {name}")
        a2.plot(tt, 100.0 * b["rest"] / em0, ":", lw=1.2, color=col,
                label=lab + ": time integration")
    a1.set_ylabel(r"energy change $/\,E_m(0)$")
    a1.set_title(r"Energy budget: $E_m(t)-E_m(0) = W_\nu + W_{wall} + W_{diff} + W_{shift} +$ "
                 "time integration", fontsize=9)
    a2.axhline(0.0, color="k", lw=0.6)
    a2.set_ylabel(r"non-viscous part $/\,E_m(0)$ [%]")
    a2.set_xlabel(TIME_LABEL)
    for ax in (a1, a2):     # beside the axes: never on the curves
        ax.legend(framealpha=0.9, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  borderaxespad=0.0)
    return _save(fig, path)


def plot_decay_fit(runs, fits, path) -> Path:
    """The fitted decay against the exact one, on a log axis against t/T: each run's E_k/E_k(0)
    (thin), its maxima (markers) and the fitted line exp(c - beta t) through them (docs/method.md
    §9.3 method 1), with the exact linear envelope exp(-beta_exact t) (§3.3) and Lighthill's
    exp(-beta_L t) (§3.1). `fits` holds, per run, the E_k-maxima fit as a dict (DecayFit.to_dict
    with beta_over_exact) or None."""
    from .. import theory

    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 4.4))
    setups = {}
    lowest = [1.0]        # the axis shows the envelopes; the troughs of E_k fall below it
    for run, fit in zip(runs, fits):
        case, e = run.case, run.energy
        t, ek = np.asarray(e["t"], dtype=float), np.asarray(e["Ek"], dtype=float)
        if ek.size == 0 or not ek[0] > 0:
            continue
        line, = ax.plot(t / case.period, ek / ek[0], lw=0.6, alpha=0.45)
        col = line.get_color()
        label = run_label(case)
        if fit is not None and len(fit["times"]) >= 2 and math.isfinite(fit["beta"]):
            tm, vm = np.asarray(fit["times"]), np.asarray(fit["values"]) / ek[0]
            c = float(np.mean(np.log(vm) + fit["beta"] * tm))
            ax.plot(tm / case.period, vm, "o", ms=4, mfc="none", color=col)
            tt = np.array([0.0, t[-1]])
            ax.plot(tt / case.period, np.exp(c - fit["beta"] * tt), "-", lw=1.4, color=col,
                    label=f"{label}: fit, β/β_exact = {fit['beta_over_exact']:.4f}")
            lowest += [float(vm.min()), float(np.exp(c - fit["beta"] * t[-1]))]
        else:
            line.set_label(f"{label}: no fit (fewer than two E_k maxima)")
        p = case.physics
        key = (p.Re, p.H, p.g, case.L)
        setups[key] = max(setups.get(key, 0.0), float(t[-1]) / case.period)
    for (re, H, g, L), periods in setups.items():
        T = theory.period(H, g, L)
        tt = np.linspace(0.0, periods * T, 200)
        tag = f" (Re {_fmt_re(re)})" if len(setups) > 1 else ""
        ax.plot(tt / T, np.exp(-theory.exact_beta(re, H, g, L) * tt), "k--", lw=1.1,
                label=r"exact linear $e^{-\beta_{exact} t}$" + tag)
        lowest.append(float(np.exp(-theory.lighthill_beta(re, H, g, L) * tt[-1])))
        ax.plot(tt / T, np.exp(-theory.lighthill_beta(re, H, g, L) * tt), ":", color="0.45",
                lw=1.1, label=r"Lighthill $e^{-\beta_L t}$" + tag)
    ax.set_yscale("log")
    ax.set_ylim(0.8 * min(lowest), 1.08)
    ax.set_xlim(0.0, None)
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(r"$E_k / E_k(0)$")
    ax.set_title("Decay rate: the fit through the E_k maxima against the exact linear decay",
                 fontsize=9)
    ax.legend(framealpha=0.9, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0),
              borderaxespad=0.0)
    return _save(fig, path)


def vorticity_scale(omega, case) -> float:
    """The colour-scale limit of a vorticity field: the 99.5th percentile of |omega| sqrt(H/g)
    (1 for a field without vorticity)."""
    p = case.physics
    w = np.abs(np.asarray(omega)) * math.sqrt(p.H / p.g)
    vmax = float(np.percentile(w, 99.5)) if w.size else 1.0
    return vmax if vmax > 0 and math.isfinite(vmax) else 1.0


def plot_vorticity(snap, omega, case, path, vmax: float | None = None, title_extra: str = "") -> Path:
    """Particles coloured by omega sqrt(H/g) on the symmetric scale [-vmax, vmax] (default:
    vorticity_scale) (paper figs. 6, 7, 13, 14)."""
    plt = _plt()
    p = case.physics
    w = np.asarray(omega) * math.sqrt(p.H / p.g)
    vmax = vorticity_scale(omega, case) if vmax is None else vmax
    aspect = case.L / (1.2 * p.H)
    fig, ax = plt.subplots(figsize=(8.0, 8.0 / aspect * 0.95 + 0.6))
    # markers about one lattice spacing across (axes ~6.4 in wide for the tank length)
    dx_pt = 6.4 * 72.0 * case.dx / case.L
    s = float(np.clip((1.15 * dx_pt) ** 2, 0.02, 80.0))
    ax.set_facecolor("0.82")   # zero vorticity is white: the grey shows the fluid's outline
    order = np.argsort(np.abs(w))    # strongest on top
    sc = ax.scatter(snap["x"][order] / p.H, snap["y"][order] / p.H, c=w[order], s=s,
                    cmap="RdBu_r", vmin=-vmax, vmax=vmax, linewidths=0, rasterized=True)
    ax.set_aspect("equal")
    ax.set_xlim(0.0, case.L / p.H)
    ax.set_ylim(-1.0, 0.2 * 1.0)
    ax.grid(False)
    ax.set_xlabel("x / H")
    ax.set_ylabel("y / H")
    ax.set_title(f"{run_label(case)}, t = {snap['t'] / case.period:.3g} T{title_extra}")
    cb = fig.colorbar(sc, ax=ax, shrink=0.85, pad=0.02, extend="both")
    cb.set_label(r"$\omega\,\sqrt{H/g}$")
    return _save(fig, path)


def plot_rdf(result, reference, case, path) -> Path:
    """rho_r(q) of a snapshot against the initial lattice's spikes (paper figs. 8, 9, 11, 15, 17)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    q0, r0 = reference["q"], reference["rho_r"]
    nz = r0 > 0
    ax.vlines(q0[nz], 0.0, r0[nz], color="0.6", lw=2.5, label="initial lattice", zorder=1)
    ax.step(result["q"], result["rho_r"], where="mid", lw=1.1, color="C3", zorder=2,
            label=f"t = {result['periods']:.3g} T")
    ax.axhline(1.0, color="k", lw=0.6, ls=":", label="uniform random")
    ax.set_xlim(0.0, 2.0)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel(r"$q = r/h$")
    ax.set_ylabel(r"$\rho_r(q)$")
    which = "all particles" if result.get("all_particles") else "samples > 2h from walls and surface"
    ax.set_title(f"Radial particle density, {run_label(case)}\n"
                 f"{which}; clustering index {result['clustering']:.3g}", fontsize=9)
    ax.legend(framealpha=0.9)
    return _save(fig, path)


def plot_kernels(names, path) -> Path:
    """W(q) h^2 and W''(q) h^4 of each kernel (paper fig. 1), zeros of W'' marked."""
    from ..kernels import KERNELS, Kernel

    plt = _plt()
    q = np.linspace(0.0, 2.0, 801)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.0, 3.8))
    for m, n in enumerate(names):
        k = Kernel(n)
        lab = KERNELS[n].label
        line, = a1.plot(q, k.sigma * k.w(q), lw=1.4, label=lab)
        a2.plot(q, k.sigma * k.d2w(q), lw=1.4, color=line.get_color(), label=lab)
        z = k.second_derivative_zero()
        if math.isfinite(z):
            a2.plot([z], [0.0], "o", ms=4, color=line.get_color())
            a2.annotate(f"{lab}: W'' = 0 at q = {z:.4g}", (z, 0.0), textcoords="offset points",
                        xytext=(12, -14 - 12 * m), fontsize=8, color=line.get_color())
    a2.axhline(0.0, color="k", lw=0.6)
    a1.set_xlabel("q = r/h")
    a2.set_xlabel("q = r/h")
    a1.set_ylabel(r"$W\,h^2$")
    a2.set_ylabel(r"$W''\,h^4$")
    a1.set_title("kernel")
    a2.set_title("second derivative (W'' < 0: tensile-unstable band)")
    a1.legend()
    a2.legend()
    fig.tight_layout()
    return _save(fig, path)


def plot_spectra(names, path, crossover: float | None = None, k_max: float = 3.0) -> Path:
    """|W^(k_n)| on a log axis, k_n = kappa h/(2 pi) in [0, 3] (method.md §4.4, paper fig. 2);
    negative lobes drawn dashed."""
    from ..kernels import KERNELS
    from .kernelprops import spectrum

    plt = _plt()
    kn = np.linspace(0.0, k_max, 601)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for n in names:
        f = spectrum(n, kn)
        pos = np.where(f > 0, f, np.nan)
        neg = np.where(f < 0, -f, np.nan)
        line, = ax.plot(kn, pos, lw=1.4, label=KERNELS[n].label)
        if np.isfinite(neg).any():
            ax.plot(kn, neg, "--", lw=1.2, color=line.get_color(),
                    label=KERNELS[n].label + r" ($\hat W < 0$)")
    if crossover is not None and math.isfinite(crossover):
        ax.axvline(crossover, color="0.4", lw=0.8, ls=":")
        ax.annotate(f"crossover k_n = {crossover:.4g}", (crossover, 0.3), textcoords="offset points",
                    xytext=(5, 0), fontsize=8)
    ax.set_yscale("log")
    ax.set_ylim(1e-8, 1.5)
    ax.set_xlim(0.0, k_max)
    ax.set_xlabel(r"$k_n = \kappa h / 2\pi$")
    ax.set_ylabel(r"$|\hat W(k_n)|$")
    ax.set_title("Fourier transforms of the kernels")
    ax.legend(framealpha=0.9)
    return _save(fig, path)


def plot_close_pairs(rows, case, path) -> Path:
    """Where particles pair up over time (method.md §8.3): the close pairs' midpoints in the
    tank, coloured by t/T, and each wall's nearest particle with the count of close pairs."""
    plt = _plt()
    H, L = case.physics.H, case.L
    fig, (ax, at) = plt.subplots(1, 2, figsize=(12.0, 4.2), gridspec_kw={"width_ratios": [1.6, 1]})
    ax.plot([0, 0, L / H, L / H], [0, -1, -1, 0], color="k", lw=1.0)
    tmax = max(r["periods"] for r in rows) or 1.0
    xm = np.concatenate([r["xm"] for r in rows]) / H
    ym = np.concatenate([r["ym"] for r in rows]) / H
    tm = np.concatenate([np.full(r["xm"].size, r["periods"]) for r in rows])
    if xm.size:
        late_first = np.argsort(-tm, kind="stable")     # the first pairs drawn over the later
        xm, ym, tm = xm[late_first], ym[late_first], tm[late_first]
        sc = ax.scatter(xm, ym, c=tm, s=6, cmap="viridis", vmin=0.0, vmax=tmax)
        fig.colorbar(sc, ax=ax, label="t / T", shrink=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x / H")
    ax.set_ylabel("y / H")
    ax.set_title(f"Pairs closer than {rows[0]['within']:g} dx\n{run_label(case)}", fontsize=9)
    t = [r["periods"] for r in rows]
    for key, style in (("bottom", "-"), ("left", "--"), ("right", ":")):
        at.plot(t, [r[key] for r in rows], ls=style, color="C0", label=f"nearest to {key} wall")
    at.axhline(0.0, color="k", lw=0.6)
    at.set_xlabel(TIME_LABEL)
    at.set_ylabel("distance / dx (lattice: 0.5)")
    an = at.twinx()
    an.plot(t, [r["n_close"] for r in rows], color="C3", lw=1.2, label="close pairs")
    an.set_ylabel("close pairs", color="C3")
    an.grid(False)
    lines = at.get_legend_handles_labels()[0] + an.get_legend_handles_labels()[0]
    at.legend(lines, [h.get_label() for h in lines], loc="upper center", ncol=2,
              bbox_to_anchor=(0.5, -0.16), framealpha=0.9)     # below the axes, off the curves
    return _save(fig, path)
