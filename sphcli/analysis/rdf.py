"""Radial particle density function (Robinson) and a clustering index (docs/method.md §8.1).

    N_p(b)   = sum_{i in S} sum_{j != i} 1[q_ij in bin b],    q_ij = |r_ij| / h < 2
    rho_r(b) = N_p(b) / (|S| n0 A_b h^2),   A_b = pi (q_hi^2 - q_lo^2) = 2 pi q_b dq,   n0 = 1/dx^2

rho_r -> 1 for a uniform random set; a lattice gives spikes at q = (dx/h) sqrt(n) with
4, 4, 4, 8, 4, 4, 8, 8, ... neighbours per particle (n = 1, 2, 4, 5, 8, 9, 10, 13, ...);
the ring at exactly q = 2 lies outside the support and is not counted.
Bins are centred on multiples of dq (the first is [0, dq/2]) so that lattice rings at
q = (dx/h)*integer never fall on a bin edge.

Clustering index C = share of the pairs within 2h (i in S) that are closer than dx/2, half the
initial spacing: 0 for the lattice and for healthy runs, growing when particles pair up (the
paper's Fig. 17, RGK at dx/h = 0.222).
"""
from __future__ import annotations

import math

import numpy as np

from .geometry import interior_mask
from .pairs import pair_chunks

Q_MAX = 2.0


def bin_edges(dq: float, q_max: float = Q_MAX) -> np.ndarray:
    """Edges 0, dq/2, 3dq/2, ..., q_max: bins centred on k*dq (method.md §8.1 bins of width dq)."""
    nb = int(math.floor(q_max / dq - 0.5 + 1e-9))
    edges = np.concatenate([[0.0], (np.arange(nb + 1) + 0.5) * dq])
    edges = edges[edges < q_max - 1e-12]
    return np.append(edges, q_max)


def radial_density(x, y, h: float, n0: float, samples=None, dq: float = 0.01, dx: float | None = None,
                   q_max: float = Q_MAX) -> dict:
    """rho_r(q) of method.md §8.1 for sample particles `samples` (index array or mask; default all).

    Pairs are counted with every other particle in (x, y). Returns q (bin centres), edges,
    rho_r, counts (N_p per sample particle per bin), n_samples, n_pairs and, when dx is given,
    the clustering index (share of pairs with r < dx/2).
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if samples is None:
        samples = np.arange(x.size)
    samples = np.asarray(samples)
    if samples.dtype == bool:
        samples = np.nonzero(samples)[0]
    edges = bin_edges(dq, q_max)
    counts = np.zeros(edges.size - 1)
    n_pairs = 0
    n_close = 0
    radius = q_max * h
    for _start, _m, _i, _j, _rx, _ry, r in pair_chunks(x, y, samples, radius):
        q = r / h
        q = q[q < q_max * (1.0 - 1e-9)]      # the kernel support 0 <= q < 2 (W(2h) = 0)
        counts += np.histogram(q, bins=edges)[0]
        n_pairs += q.size
        if dx is not None:
            n_close += int(np.count_nonzero(q * h < 0.5 * dx))
    ns = int(samples.size)
    area = math.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        rho_r = counts / (ns * n0 * area * h * h) if ns else np.full_like(counts, np.nan)
        per = counts / ns if ns else np.full_like(counts, np.nan)
    q_c = 0.5 * (edges[1:] + edges[:-1])
    q_c[0] = 0.0
    out = dict(q=q_c, edges=edges, rho_r=rho_r, counts=per, n_samples=ns, n_pairs=int(n_pairs),
               dq=dq)
    if dx is not None:
        out["clustering"] = n_close / n_pairs if n_pairs else float("nan")
    return out


def sample_mask(snap: dict, case, all_particles: bool = False) -> np.ndarray:
    """method.md §8.1 samples: particles farther than 2h from walls and free surface (or all)."""
    if all_particles:
        return np.ones(snap["x"].size, dtype=bool)
    return interior_mask(snap["x"], snap["y"], case.L, case.physics.H, case.dx, 2.0 * case.h)


def lattice_reference(case, all_particles: bool = False, dq: float = 0.01) -> dict:
    """rho_r of the initial Cartesian lattice (method.md §1), same sampling rule, for comparison."""
    from ..solver.lattice import lattice_positions

    x, y = lattice_positions(case.nx, case.ny, case.dx)
    snap = dict(x=x, y=y)
    return radial_density(x, y, case.h, 1.0 / case.dx ** 2, sample_mask(snap, case, all_particles),
                          dq=dq, dx=case.dx)


def analyze_rdf(run, index: int, all_particles: bool = False, dq: float = 0.01) -> dict:
    """rho_r(q) and clustering index of snapshot `index` (method.md §8.1)."""
    case = run.case
    snap = run.snapshot(index)
    mask = sample_mask(snap, case, all_particles)
    if not mask.any():
        from . import AnalysisError

        raise AnalysisError(f"{run.file}: no particles farther than 2h from walls and surface "
                            "in this snapshot; use --all")
    res = radial_density(snap["x"], snap["y"], case.h, 1.0 / case.dx ** 2, mask, dq=dq, dx=case.dx)
    res.update(index=index, t=snap["t"], periods=snap["t"] / case.period, step=snap["step"],
               all_particles=all_particles)
    # weight below the first lattice ring (q < dx/h / 2): the clustering signal of Fig. 17
    below = res["q"] < 0.5 * case.discretization.dx_h
    res["inner_share"] = float(res["counts"][below].sum() / max(res["counts"].sum(), 1e-300))
    return res


def store_rdf(run, result: dict) -> str:
    """Write q and rho_r to run.h5 /analysis/rdf/NNNNNN (attrs t, clustering, samples)."""
    from ..rundir.layout import snapshot_name
    from ..rundir.writer import store_analysis

    return store_analysis(run.file, f"analysis/rdf/{snapshot_name(result['index'])}",
                          {"q": result["q"], "rho_r": result["rho_r"]},
                          {k: result[k] for k in ("t", "clustering", "n_samples",
                                                  "all_particles", "dq")})
