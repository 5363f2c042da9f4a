"""Tried and dropped (issue 12, item 2: "a branch-free, vectorisable inner loop over neighbour
blocks"): the fluid-fluid pair sums over *contiguous* blocks of cell-sorted particles, against the
kept loop (`rhs.symmetric_rhs`, whose vectorised path gathers each particle's listed partners).

The particles are sorted into square cells (side `--cell` x the search radius 2h + skin, cells
row-major), so that the cells of one cell row within reach of a particle's cell are one contiguous
range of sorted indices. A particle's partners are then a few contiguous ranges (one per cell
row; in its own row only the indices after its own, so each pair is met once), and every
candidate in them is evaluated with a select (f = 0 beyond 2h): no index list, no gather, loads
and the partners' stores contiguous, and LLVM vectorises the loop. The price is the candidates
beyond 2h: 2 - 3 times the pairs within it, against 1.3 times in the Verlet list. Variants:

  rows      one particle against its cell-row ranges
  rows4     up to 4 consecutive sorted particles of one cell row against the union of their
            ranges (the candidates' loads and the partners' stores serve 4 pairs)
  clusters  4 x 4 blocks: clusters of 4 consecutive sorted particles, and a list of the cluster
            pairs whose bounding boxes lie within the radius (the GROMACS-style cluster list)
  rows4-f32 rows4 with the square root and the division in float32 (the sums in float64)

Also the Verlet list itself, in the particles' own order, as runs of consecutive indices (`runs`;
`runs4`: groups of 4 consecutive particles against the union of their runs; `--pad` lengthens
runs to a multiple; `--tail-folding` compiles the variants with LLVM's masked loop tail).

Every variant's per-particle sums, pair count and viscous power are checked against the kept
loop's (fluid pairs only; to 1e-12 of the largest, 1e-5 for f32) before timing. Timing: one
call, the variants in turns, medians over the rounds; on 1 thread by process CPU time, on more
(`--threads`, one chunk per thread with its own accumulator, as the kept loop) by wall time. The
O(n) copy of the fields into sorted order, which such a loop would need at every evaluation, is
timed apart.

    python benchmarks/contiguous_loops.py [--H-dx 100] [--cell 0.5 0.34 0.25] [--rounds 15]
                                          [--threads 1]
"""
from __future__ import annotations

import argparse
import math
import statistics
import time
from functools import partial

import llvmlite.binding as llvm_binding  # noqa: E402
import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

from sphcli.case import load_case  # noqa: E402
from sphcli.solver import rhs  # noqa: E402
from sphcli.solver.neighbours import balanced_bounds, chunk_reach  # noqa: E402
from sphcli.solver.rhs_vectorised import SCRATCH_ROWS  # noqa: E402
from sphcli.solver.simulation import Simulation  # noqa: E402

GROUP = 4          # particles per group (rows4) and per cluster (clusters)
TAIL_FOLDED = "predicate-else-scalar-epilogue"   # LLVM: fold a loop's tail into masked vectors
TAIL_DEFAULT = "scalar-epilogue"                 # LLVM's default: a scalar remainder loop
PAD = 16           # sorted arrays carry this many far-away dummy particles at the end
SORTED_ROWS = (rhs.X, rhs.Y, rhs.U, rhs.V, rhs.P, rhs.VOL)


# -- sorting and ranges -----------------------------------------------------------------------
@nb.njit(cache=True)
def sort_into_cells(X, Y, n, x_lo, y_lo, cell, ncx, ncy, cell_start, perm, cid_sorted):
    """Counting sort of the n fluid particles into cells: perm[k] is the k-th particle in cell
    order, cid_sorted[k] its cell; cell_start has ncx*ncy + 1 entries."""
    cid = np.empty(n, np.int64)
    cell_start[:] = 0
    for j in range(n):
        cx = min(max(int((X[j] - x_lo) / cell), 0), ncx - 1)
        cy = min(max(int((Y[j] - y_lo) / cell), 0), ncy - 1)
        cid[j] = cx + ncx * cy
        cell_start[cid[j] + 1] += 1
    for c in range(ncx * ncy):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    for j in range(n):
        perm[fill[cid[j]]] = j
        cid_sorted[fill[cid[j]]] = cid[j]
        fill[cid[j]] += 1


def row_reach(radius_cells: float) -> np.ndarray:
    """kx[d]: the cells of the row d rows up that may hold a partner lie within kx[d] columns
    (a cell pair is kept when the gap between the cells is below the radius)."""
    kx = []
    d = 0
    while max(d - 1, 0) < radius_cells:
        gap = max(d - 1, 0)
        kx.append(int(math.sqrt(max(radius_cells ** 2 - gap ** 2, 0.0))) + 1)
        d += 1
    return np.array(kx, np.int64)


@nb.njit(cache=True)
def group_ranges(n, cid_sorted, ncx, ncy, cell_start, kx, size):
    """Groups of up to `size` consecutive sorted particles of one cell row, and per group and
    row offset d the contiguous candidate range [start, end) of sorted indices (d = 0: from the
    group's first particle on; each particle keeps only the indices after its own)."""
    first = np.empty(n, np.int64)
    count = np.empty(n, np.int64)
    ng = 0
    i = 0
    while i < n:
        row = cid_sorted[i] // ncx
        k = 1
        while k < size and i + k < n and cid_sorted[i + k] // ncx == row:
            k += 1
        first[ng] = i
        count[ng] = k
        ng += 1
        i += k
    rng = np.zeros((ng, kx.size, 2), np.int64)
    for g in range(ng):
        i = first[g]
        row = cid_sorted[i] // ncx
        cx0 = cid_sorted[i] % ncx
        cx1 = cid_sorted[i + count[g] - 1] % ncx
        for d in range(kx.size):
            if row + d >= ncy:
                continue
            a = max(cx0 - kx[d], 0) + ncx * (row + d)
            b = min(cx1 + kx[d], ncx - 1) + ncx * (row + d)
            rng[g, d, 0] = i + 1 if d == 0 else cell_start[a]
            rng[g, d, 1] = cell_start[b + 1]
    return first[:ng].copy(), count[:ng].copy(), rng


@nb.njit(cache=True)
def list_runs(n, start, nbr, gap):
    """The half list's fluid partners of each particle, in the particles' own order (no sort),
    merged into runs of consecutive indices: rng[i, d] = [ja, jb), a gap of up to `gap`
    unlisted indices taken into a run (evaluated, f = 0 beyond 2h). Returns rng with as many
    runs per particle as the most any particle needs (empty runs pad the rest)."""
    width = 0
    for i in range(n):
        js = np.sort(nbr[start[i]:start[i + 1]])
        runs = 0
        last = -(gap + 2)
        for j in js:
            if j - last > gap + 1:
                runs += 1
            last = j
        width = max(width, runs)
    rng = np.zeros((n, max(width, 1), 2), np.int64)
    for i in range(n):
        js = np.sort(nbr[start[i]:start[i + 1]])
        d = -1
        last = -(gap + 2)
        for j in js:
            if j - last > gap + 1:
                d += 1
                rng[i, d, 0] = j
            rng[i, d, 1] = j + 1
            last = j
    return rng


@nb.njit(cache=True)
def group_union_runs(n, rng, size, gap):
    """Groups of `size` consecutive indices and, per group, the union of its particles' runs
    (sorted, merged where they overlap or lie within `gap` of each other)."""
    ng = (n + size - 1) // size
    first = np.arange(0, n, size)
    count = np.minimum(size, n - first)
    width = 0
    D = rng.shape[1]
    runs = np.empty((size * D, 2), np.int64)
    out = np.zeros((ng, size * D, 2), np.int64)
    for g in range(ng):
        m = 0
        for i in range(first[g], first[g] + count[g]):
            for d in range(D):
                if rng[i, d, 1] > rng[i, d, 0]:
                    runs[m, 0] = rng[i, d, 0]
                    runs[m, 1] = rng[i, d, 1]
                    m += 1
        order = np.argsort(runs[:m, 0])
        k = -1
        for t in order:
            a, b = runs[t, 0], runs[t, 1]
            if k >= 0 and a <= out[g, k, 1] + gap:
                out[g, k, 1] = max(out[g, k, 1], b)
            else:
                k += 1
                out[g, k, 0] = a
                out[g, k, 1] = b
        width = max(width, k + 1)
    return first, count, out[:, :max(width, 1)].copy()


@nb.njit(cache=True)
def pad_runs(rng, multiple, limit):
    """Each run [ja, jb) lengthened to a multiple of `multiple` (the vector loop then never
    enters its scalar remainder), overlapping runs merged; ends capped at `limit`. The added
    candidates are masked as any other (j > i, r < 2h), so every pair is still met once."""
    out = np.zeros_like(rng)
    width = 0
    for g in range(rng.shape[0]):
        k = -1
        for d in range(rng.shape[1]):
            a, b = rng[g, d, 0], rng[g, d, 1]
            if b <= a:
                continue
            b = min(a + multiple * ((b - a + multiple - 1) // multiple), limit)
            if k >= 0 and a < out[g, k, 1]:
                out[g, k, 1] = max(out[g, k, 1], b)
            else:
                k += 1
                out[g, k, 0] = a
                out[g, k, 1] = b
        width = max(width, k + 1)
    return out[:, :max(width, 1)].copy()


@nb.njit(cache=True)
def cluster_list(S, nc, x_lo, y_lo, cell, ncx, ncy, cell_start, radius):
    """CSR list of the clusters cj >= ci (cluster c = sorted particles 4c .. 4c+3) whose
    bounding boxes lie within `radius` of cluster ci's."""
    box = np.empty((nc, 4))
    for c in range(nc):
        box[c, 0] = box[c, 1] = S[0, GROUP * c]
        box[c, 2] = box[c, 3] = S[1, GROUP * c]
        for t in range(1, GROUP):
            x, y = S[0, GROUP * c + t], S[1, GROUP * c + t]
            if x < 1e8:                                   # not a dummy
                box[c, 0] = min(box[c, 0], x)
                box[c, 1] = max(box[c, 1], x)
                box[c, 2] = min(box[c, 2], y)
                box[c, 3] = max(box[c, 3], y)
    start = np.zeros(nc + 1, np.int64)
    out = np.empty(64 * nc, np.int32)
    seen = np.full(nc, -1, np.int64)
    pos = 0
    r2 = radius * radius
    for ci in range(nc):
        start[ci] = pos
        cx0 = max(int((box[ci, 0] - radius - x_lo) / cell), 0)
        cx1 = min(int((box[ci, 1] + radius - x_lo) / cell), ncx - 1)
        cy0 = max(int((box[ci, 2] - radius - y_lo) / cell), 0)
        cy1 = min(int((box[ci, 3] + radius - y_lo) / cell), ncy - 1)
        for cy in range(cy0, cy1 + 1):
            a = cell_start[cx0 + ncx * cy]
            b = cell_start[cx1 + 1 + ncx * cy]
            for cj in range(max(a // GROUP, ci), (b - 1) // GROUP + 1 if b > a else 0):
                if seen[cj] == ci:
                    continue
                seen[cj] = ci
                gx = max(box[cj, 0] - box[ci, 1], box[ci, 0] - box[cj, 1], 0.0)
                gy = max(box[cj, 2] - box[ci, 3], box[ci, 2] - box[cj, 3], 0.0)
                if gx * gx + gy * gy < r2:
                    out[pos] = cj
                    pos += 1
    start[nc] = pos
    return start, out[:pos].copy()


# -- the pair arithmetic (the kept loop's expressions; Monaghan's viscous term) ---------------
def make_pair_terms(f32: bool):
    @nb.njit(inline="always")
    def pair_terms(xi, yi, ui, vi, pi_, xj, yj, uj, vj, pj, ok, r2_support, inv_h, sigma_h4,
                   kvisc, eta2):
        """(u_ij.gradW, force x, force y, pi_ij u_ij.gradW, 1 if within 2h) of one candidate;
        0 beyond 2h or where not ok (rhs.symmetric_rhs's pair terms)."""
        rx = xi - xj
        ry = yi - yj
        r2 = rx * rx + ry * ry
        if f32:
            q = np.float64(math.sqrt(np.float32(r2))) * inv_h
            inv_r2 = np.float64(np.float32(1.0) / np.float32(r2 + eta2))
        else:
            q = math.sqrt(r2) * inv_h
            inv_r2 = 1.0 / (r2 + eta2)
        a = 1.0 - 0.5 * q
        inside = ok & (r2 < r2_support)
        f = sigma_h4 * (-5.0 * a * a * a)        # kernels.grad_factor, Wendland C2
        f = f if inside else 0.0
        gx = f * rx
        gy = f * ry
        uij = ui - uj
        vij = vi - vj
        s = uij * gx + vij * gy
        pij = (uij * rx + vij * ry) * inv_r2
        ps = pi_ + pj
        return (s, kvisc * (pij * gx) - ps * gx, kvisc * (pij * gy) - ps * gy, pij * s,
                1 if inside else 0)
    return pair_terms


PAIR_TERMS = {False: make_pair_terms(False), True: make_pair_terms(True)}


def make_fixed_block_loop(width: int):
    """`rows` over blocks of exactly `width` candidates (a compile-time trip count, so that the
    candidate loop is one vector body without a scalar remainder): block d of particle i covers
    [ja, ja + width), the candidates from ja + length on masked (f = 0)."""
    terms = PAIR_TERMS[False]
    fm = {"reassoc", "contract", "nsz"}

    @nb.njit(fastmath=fm, parallel=True)
    def fixed_blocks(S, blk, bounds, acc, out, r2s, inv_h, sigma_h4, kvisc, eta2):
        XS, YS, US, VS, PS, WS = S[0], S[1], S[2], S[3], S[4], S[5]
        for ch in nb.prange(bounds.size - 1):
            A0 = acc[ch, 0]
            A1 = acc[ch, 1]
            A2 = acc[ch, 2]
            acc[ch] = 0.0
            power = 0.0
            pairs = 0
            for i in range(bounds[ch], bounds[ch + 1]):
                xi, yi, ui, vi, pi_, wi = XS[i], YS[i], US[i], VS[i], PS[i], WS[i]
                s0 = s1 = s2 = pw = 0.0
                cnt = 0
                for d in range(blk.shape[1]):
                    ja, ln = blk[i, d, 0], blk[i, d, 1]
                    if ln == 0:
                        break
                    xs = XS[ja:ja + width]
                    ys = YS[ja:ja + width]
                    us = US[ja:ja + width]
                    vs = VS[ja:ja + width]
                    ps = PS[ja:ja + width]
                    ws = WS[ja:ja + width]
                    B0 = A0[ja:ja + width]
                    B1 = A1[ja:ja + width]
                    B2 = A2[ja:ja + width]
                    for t in range(width):
                        s, fx, fy, p, c = terms(xi, yi, ui, vi, pi_, xs[t], ys[t], us[t], vs[t],
                                                ps[t], t < ln, r2s, inv_h, sigma_h4, kvisc, eta2)
                        wj = ws[t]
                        s0 += s * wj
                        s1 += fx * wj
                        s2 += fy * wj
                        pw += p * wj
                        cnt += c
                        B0[t] += s * wi
                        B1[t] -= fx * wi
                        B2[t] -= fy * wi
                A0[i] += s0
                A1[i] += s1
                A2[i] += s2
                power += wi * pw
                pairs += 2 * cnt
            out[ch, 0] = kvisc * power
            out[ch, 1] = pairs

    return fixed_blocks


def runs_to_blocks(rng: np.ndarray, width: int) -> np.ndarray:
    """The runs [ja, jb) cut into blocks of at most `width`: blk[i, d] = (ja, length)."""
    per = np.where(rng[:, :, 1] > rng[:, :, 0], -(-(rng[:, :, 1] - rng[:, :, 0]) // width), 0)
    blk = np.zeros((rng.shape[0], max(int(per.sum(1).max()), 1), 2), np.int64)
    for i in range(rng.shape[0]):
        d = 0
        for ja, jb in rng[i]:
            while jb > ja:
                blk[i, d] = ja, min(width, jb - ja)
                ja += width
                d += 1
    return blk


def make_loops(f32: bool):
    """The three variants' loops, with the float64 or float32 square root and division. Each
    runs its groups in chunks under prange (one per thread, each with its own accumulator
    acc[chunk]): inside a parallel region LLVM vectorises the candidate loop, outside one the
    same loop stays scalar (numba 0.68, checked with inspect_asm)."""
    terms = PAIR_TERMS[f32]
    fm = {"reassoc", "contract", "nsz"}     # lets LLVM vectorise the sums over a range

    @nb.njit(fastmath=fm, parallel=True)
    def rows(S, first, rng, bounds, acc, out, r2s, inv_h, sigma_h4, kvisc, eta2):
        XS, YS, US, VS, PS, WS = S[0], S[1], S[2], S[3], S[4], S[5]
        for ch in nb.prange(bounds.size - 1):
            A0 = acc[ch, 0]
            A1 = acc[ch, 1]
            A2 = acc[ch, 2]
            acc[ch] = 0.0
            power = 0.0
            pairs = 0
            for g in range(bounds[ch], bounds[ch + 1]):
                i = first[g]
                xi, yi, ui, vi, pi_, wi = XS[i], YS[i], US[i], VS[i], PS[i], WS[i]
                s0 = s1 = s2 = pw = 0.0
                cnt = 0
                for d in range(rng.shape[1]):
                    ja, jb = rng[g, d, 0], rng[g, d, 1]
                    if jb <= ja:
                        continue
                    xs = XS[ja:jb]
                    ys = YS[ja:jb]
                    us = US[ja:jb]
                    vs = VS[ja:jb]
                    ps = PS[ja:jb]
                    ws = WS[ja:jb]
                    B0 = A0[ja:jb]
                    B1 = A1[ja:jb]
                    B2 = A2[ja:jb]
                    for t in range(jb - ja):
                        s, fx, fy, p, c = terms(xi, yi, ui, vi, pi_, xs[t], ys[t], us[t], vs[t],
                                                ps[t], True, r2s, inv_h, sigma_h4, kvisc, eta2)
                        wj = ws[t]
                        s0 += s * wj
                        s1 += fx * wj
                        s2 += fy * wj
                        pw += p * wj
                        cnt += c
                        B0[t] += s * wi
                        B1[t] -= fx * wi
                        B2[t] -= fy * wi
                A0[i] += s0
                A1[i] += s1
                A2[i] += s2
                power += wi * pw
                pairs += 2 * cnt
            out[ch, 0] = kvisc * power
            out[ch, 1] = pairs

    @nb.njit(inline="always")
    def block4(XS, YS, US, VS, PS, WS, i0, k, rows_of, ja, jb, A0, A1, A2, acc_i,
               r2s, inv_h, sigma_h4, kvisc, eta2):
        """Up to 4 particles i0 .. i0+k-1 against the candidates [ja, jb) (with rows_of, the
        group's own row or cluster, only the j > i); adds their sums to acc_i[4, 4] and the
        partners' to A0-A2; returns the pairs within 2h. The four particles' bodies are unrolled
        by hand, each with its own scalar sums: sixteen scalars that LLVM can keep in vector
        registers across the vectorised candidate loop."""
        i1, i2, i3 = i0 + min(1, k - 1), i0 + min(2, k - 1), i0 + min(3, k - 1)
        x0, y0, u0, v0, p0, w0 = XS[i0], YS[i0], US[i0], VS[i0], PS[i0], WS[i0]
        x1, y1, u1, v1, p1 = XS[i1], YS[i1], US[i1], VS[i1], PS[i1]
        x2, y2, u2, v2, p2 = XS[i2], YS[i2], US[i2], VS[i2], PS[i2]
        x3, y3, u3, v3, p3 = XS[i3], YS[i3], US[i3], VS[i3], PS[i3]
        w1 = WS[i1] if k > 1 else 0.0
        w2 = WS[i2] if k > 2 else 0.0
        w3 = WS[i3] if k > 3 else 0.0
        xs = XS[ja:jb]
        ys = YS[ja:jb]
        us = US[ja:jb]
        vs = VS[ja:jb]
        ps = PS[ja:jb]
        ws = WS[ja:jb]
        B0 = A0[ja:jb]
        B1 = A1[ja:jb]
        B2 = A2[ja:jb]
        a00 = a01 = a02 = q0 = a10 = a11 = a12 = q1 = 0.0
        a20 = a21 = a22 = q2 = a30 = a31 = a32 = q3 = 0.0
        cnt = 0
        for t in range(jb - ja):
            j = ja + t
            xj, yj, uj, vj, pj, wj = xs[t], ys[t], us[t], vs[t], ps[t], ws[t]
            s, fx, fy, p, c = terms(x0, y0, u0, v0, p0, xj, yj, uj, vj, pj,
                                    (not rows_of) | (j > i0), r2s, inv_h, sigma_h4, kvisc, eta2)
            a00 += s * wj
            a01 += fx * wj
            a02 += fy * wj
            q0 += p * wj
            cnt += c
            sj, fxj, fyj = s * w0, fx * w0, fy * w0
            s, fx, fy, p, c = terms(x1, y1, u1, v1, p1, xj, yj, uj, vj, pj,
                                    (k > 1) & ((not rows_of) | (j > i1)), r2s, inv_h, sigma_h4,
                                    kvisc, eta2)
            a10 += s * wj
            a11 += fx * wj
            a12 += fy * wj
            q1 += p * wj
            cnt += c
            sj += s * w1
            fxj += fx * w1
            fyj += fy * w1
            s, fx, fy, p, c = terms(x2, y2, u2, v2, p2, xj, yj, uj, vj, pj,
                                    (k > 2) & ((not rows_of) | (j > i2)), r2s, inv_h, sigma_h4,
                                    kvisc, eta2)
            a20 += s * wj
            a21 += fx * wj
            a22 += fy * wj
            q2 += p * wj
            cnt += c
            sj += s * w2
            fxj += fx * w2
            fyj += fy * w2
            s, fx, fy, p, c = terms(x3, y3, u3, v3, p3, xj, yj, uj, vj, pj,
                                    (k > 3) & ((not rows_of) | (j > i3)), r2s, inv_h, sigma_h4,
                                    kvisc, eta2)
            a30 += s * wj
            a31 += fx * wj
            a32 += fy * wj
            q3 += p * wj
            cnt += c
            sj += s * w3
            fxj += fx * w3
            fyj += fy * w3
            B0[t] += sj
            B1[t] -= fxj
            B2[t] -= fyj
        acc_i[0, 0] += a00
        acc_i[0, 1] += a01
        acc_i[0, 2] += a02
        acc_i[0, 3] += q0
        acc_i[1, 0] += a10
        acc_i[1, 1] += a11
        acc_i[1, 2] += a12
        acc_i[1, 3] += q1
        acc_i[2, 0] += a20
        acc_i[2, 1] += a21
        acc_i[2, 2] += a22
        acc_i[2, 3] += q2
        acc_i[3, 0] += a30
        acc_i[3, 1] += a31
        acc_i[3, 2] += a32
        acc_i[3, 3] += q3
        return cnt

    @nb.njit(inline="always")
    def add_group_sums(A0, A1, A2, WS, acc_i, i0, k):
        """Add the group's own sums (acc_i) to its particles' rows; return their viscous power
        / kvisc."""
        power = 0.0
        for r in range(k):
            A0[i0 + r] += acc_i[r, 0]
            A1[i0 + r] += acc_i[r, 1]
            A2[i0 + r] += acc_i[r, 2]
            power += WS[i0 + r] * acc_i[r, 3]
        return power

    @nb.njit(fastmath=fm, parallel=True)
    def rows4(S, first, count, rng, bounds, acc, out, r2s, inv_h, sigma_h4, kvisc, eta2,
              mask_all=False):
        """mask_all: every range keeps only the j after each particle's own (not just the
        group's own row, d = 0): the union runs of `runs4`."""
        XS, YS, US, VS, PS, WS = S[0], S[1], S[2], S[3], S[4], S[5]
        for ch in nb.prange(bounds.size - 1):
            A0 = acc[ch, 0]
            A1 = acc[ch, 1]
            A2 = acc[ch, 2]
            acc[ch] = 0.0
            acc_i = np.zeros((4, 4))
            power = 0.0
            pairs = 0
            for g in range(bounds[ch], bounds[ch + 1]):
                i0, k = first[g], count[g]
                acc_i[:] = 0.0
                for d in range(rng.shape[1]):
                    ja, jb = rng[g, d, 0], rng[g, d, 1]
                    if jb > ja:
                        pairs += 2 * block4(XS, YS, US, VS, PS, WS, i0, k, mask_all or d == 0, ja, jb, A0,
                                            A1, A2, acc_i, r2s, inv_h, sigma_h4, kvisc, eta2)
                power += add_group_sums(A0, A1, A2, WS, acc_i, i0, k)
            out[ch, 0] = kvisc * power
            out[ch, 1] = pairs

    @nb.njit(fastmath=fm, parallel=True)
    def clusters(S, cstart, clist, bounds, acc, out, r2s, inv_h, sigma_h4, kvisc, eta2):
        XS, YS, US, VS, PS, WS = S[0], S[1], S[2], S[3], S[4], S[5]
        for ch in nb.prange(bounds.size - 1):
            A0 = acc[ch, 0]
            A1 = acc[ch, 1]
            A2 = acc[ch, 2]
            acc[ch] = 0.0
            acc_i = np.zeros((4, 4))
            power = 0.0
            pairs = 0
            for ci in range(bounds[ch], bounds[ch + 1]):
                i0 = GROUP * ci
                acc_i[:] = 0.0
                for kk in range(cstart[ci], cstart[ci + 1]):
                    j0 = GROUP * clist[kk]
                    pairs += 2 * block4(XS, YS, US, VS, PS, WS, i0, GROUP, clist[kk] == ci, j0,
                                        j0 + GROUP, A0, A1, A2, acc_i, r2s, inv_h, sigma_h4,
                                        kvisc, eta2)
                power += add_group_sums(A0, A1, A2, WS, acc_i, i0, GROUP)
            out[ch, 0] = kvisc * power
            out[ch, 1] = pairs

    return rows, rows4, clusters


# -- the harness ------------------------------------------------------------------------------
def fluid_half_list(sim):
    """The simulation's half list without its ghost pairs (the variants sum fluid pairs only)."""
    n, start, nbr = sim.n, sim.nbr_start, sim.nbr
    keep = nbr[:start[n]] < n
    kept_before = np.concatenate(([0], np.cumsum(keep)))
    counts = kept_before[start[1:]] - kept_before[start[:-1]]
    new_start = np.zeros(n + 1, np.int64)
    new_start[1:] = np.cumsum(counts)
    return new_start, nbr[:start[n]][keep].copy()


def call_rows(S, first, rng, bounds, acc, res, scalars, loops):
    loops[0](S, first, rng, bounds, acc, res, *scalars)


def call_rows4(S, first, count, rng, bounds, acc, res, scalars, loops):
    loops[1](S, first, count, rng, bounds, acc, res, *scalars)


def call_clusters(S, cstart, clist, bounds, acc, res, scalars, loops):
    loops[2](S, cstart, clist, bounds, acc, res, *scalars)


def chunks_by_work(work: np.ndarray, chunks: int) -> np.ndarray:
    """Bounds splitting the items into `chunks` contiguous ranges of about equal summed work."""
    cum = np.zeros(work.size + 1, np.int64)
    cum[1:] = np.cumsum(work)
    return balanced_bounds(cum, chunks)


def timer(threads: int):
    """Process CPU time on 1 thread (robust to a busy host), wall time on more."""
    clock = time.process_time if threads == 1 else time.perf_counter

    def timed(fn) -> float:
        t0 = clock()
        fn()
        return clock() - t0
    return timed


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default="cases/standing_wave.yaml")
    ap.add_argument("--H-dx", type=int, default=100)
    ap.add_argument("--cell", type=float, nargs="+", default=[0.5, 0.34, 0.25],
                    help="cell side / search radius (2h + skin)")
    ap.add_argument("--steps", type=int, default=5, help="steps taken before the state is used")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--gap", type=int, nargs="+", default=[0, 1, 2],
                    help="runs variant: unlisted indices a run may bridge")
    ap.add_argument("--tail-folding", action="store_true",
                    help="compile the variants' loops with LLVM's masked tail (the kept loop "
                         "as it is)")
    ap.add_argument("--pad", type=int, nargs="*", default=[4, 8, 16],
                    help="runs variants with each run lengthened to a multiple of these")
    ap.add_argument("--block-width", type=int, nargs="*", default=[4, 8, 12, 16],
                    help="runs variant in fixed-width blocks of these many candidates")
    ap.add_argument("--threads", type=int, default=1,
                    help="numba threads, one chunk each (timed by wall clock when > 1)")
    args = ap.parse_args(argv)
    nb.set_num_threads(args.threads)
    T = args.threads

    case = load_case(args.case, [f"discretization.H_dx={args.H_dx}"])
    sim = Simulation(case)
    if case.discretization.kernel != "wendland_c2" or case.discretization.viscous_term != "monaghan":
        raise SystemExit("contiguous_loops.py: the variants are written for Wendland C2 and "
                         "Monaghan's viscous term")
    dt = sim.stable_dt()
    for _ in range(args.steps):
        sim.advance(dt)
    sim._prepare_pair_sums()
    n, F, c, pc = sim.n, sim.F, sim.c, sim.pc
    r2s, inv_h = rhs.SUPPORT_Q2 * c.h * c.h, 1.0 / c.h

    # the kept loop on the fluid pairs
    start, nbr = fluid_half_list(sim)
    bounds = balanced_bounds(start, T)
    reach = np.zeros(T, np.int64)
    chunk_reach(n, start, nbr, bounds, reach)
    offsets = np.zeros(T + 1, np.int64)
    offsets[1:] = np.cumsum(reach - bounds[:-1])
    buf = np.zeros((offsets[-1] + 64, 3))
    scratch = np.zeros((T, SCRATCH_ROWS, int(np.diff(start).max()) + 16))
    out = [np.zeros(n) for _ in range(3)]
    kept_args = (F, n, start, nbr, pc, sim.GR, *out, bounds, offsets, buf, np.zeros((T, 2)),
                 scratch)
    pairs_ref, power_ref = rhs.symmetric_rhs(*kept_args)[:2]
    rho = F[rhs.RHO, :n]
    ref = np.array([out[0] / rho, out[1] * rho, (out[2] + c.g) * rho])   # the plain sums

    radius = sim.band
    x_lo, y_lo = -radius, -c.H - radius
    perm = np.zeros(n, np.int64)
    cid_sorted = np.zeros(n, np.int64)
    S = np.zeros((len(SORTED_ROWS), n + PAD))
    S[0, n:] = 1e9 * np.arange(1, PAD + 1)            # dummies: far apart and far away

    def to_sorted():
        for k, row in enumerate(SORTED_ROWS):
            S[k, :n] = F[row, :n][perm]

    print(f"H/dx {args.H_dx}, {n} fluid particles, {T} thread(s); half list {start[n] / n:.1f} "
          f"pairs/particle, {pairs_ref / 2 / n:.1f} within 2h")
    print("| variant | cell / radius | candidates/particle | ms per pass | kept / variant |")
    print("|---|---|---|---|---|")
    timed = {"kept": lambda: rhs.symmetric_rhs(*kept_args)}
    meta = {"kept": ("", f"{start[n] / n:.1f} listed")}
    if args.tail_folding:                 # LLVM's masked tail for the variants' loops only
        llvm_binding.set_option("", f"-prefer-predicate-over-epilogue={TAIL_FOLDED}")
    loops = {False: make_loops(False), True: make_loops(True)}
    for cell_frac in args.cell:
        cell = cell_frac * radius
        ncx = int((c.L + 2 * radius) / cell) + 1
        ncy = int((float(F[rhs.Y, :n].max()) + radius - y_lo) / cell) + 1
        cell_start = np.zeros(ncx * ncy + 1, np.int64)
        sort_into_cells(F[rhs.X], F[rhs.Y], n, x_lo, y_lo, cell, ncx, ncy, cell_start, perm,
                        cid_sorted)
        to_sorted()
        kx = row_reach(1.0 / cell_frac)
        S_c = S.copy()
        first1, _, rng1 = group_ranges(n, cid_sorted, ncx, ncy, cell_start, kx, 1)
        first4, count4, rng4 = group_ranges(n, cid_sorted, ncx, ncy, cell_start, kx, GROUP)
        nc = (n + GROUP - 1) // GROUP
        cstart, clist = cluster_list(S_c, nc, x_lo, y_lo, cell, ncx, ncy, cell_start, radius)
        acc = np.zeros((T, 3, n + PAD))           # one chunk per thread
        res = np.zeros((T, 2))
        width1 = np.clip(rng1[:, :, 1] - rng1[:, :, 0], 0, None).sum(1)
        width4 = np.clip(rng4[:, :, 1] - rng4[:, :, 0], 0, None).sum(1) * count4
        b1, b4 = chunks_by_work(width1, T), chunks_by_work(width4, T)
        bc = chunks_by_work(np.diff(cstart), T)
        scalars = (r2s, inv_h, pc.sigma_h4, pc.kvisc, pc.eta2)
        variants = {
            "rows": (partial(call_rows, S_c, first1, rng1, b1, acc, res, scalars),
                     int(width1.sum())),
            "rows4": (partial(call_rows4, S_c, first4, count4, rng4, b4, acc, res, scalars),
                      int(width4.sum())),
            "clusters": (partial(call_clusters, S_c, cstart, clist, bc, acc, res, scalars),
                         clist.size * GROUP * GROUP),
        }
        for name, (call, cand) in variants.items():
            for f32 in (False, True) if name == "rows4" else (False,):
                label = f"{name}{'-f32' if f32 else ''} @ {cell_frac}"
                call(loops[f32])
                power, pairs = res[:, 0].sum(), int(res[:, 1].sum())
                sums = np.zeros((3, n))
                sums[:, perm] = acc[:, :, :n].sum(axis=0)
                err = np.abs(sums - ref).max(axis=1) / np.abs(ref).max(axis=1)
                tol = 1e-5 if f32 else 1e-12
                if pairs != pairs_ref or err.max() > tol or abs(power - power_ref) > tol * abs(power_ref):
                    raise SystemExit(f"{label}: differs from the kept loop (pairs {pairs} / "
                                     f"{pairs_ref}, sums {err.max():.2e}, power {power} / {power_ref})")
                timed[label] = (lambda call=call, f32=f32: call(loops[f32]))
                meta[label] = (f"{cell_frac}", f"{cand / n:.1f}" + (f" (error {err.max():.1e})" if f32 else ""))
    # the Verlet list itself as runs of consecutive indices, in the particles' own order
    S_own = np.zeros((len(SORTED_ROWS), n + PAD))
    S_own[0, n:] = 1e9 * np.arange(1, PAD + 1)
    for k, row in enumerate(SORTED_ROWS):
        S_own[k, :n] = F[row, :n]
    first_own = np.arange(n, dtype=np.int64)
    acc = np.zeros((T, 3, n + PAD))
    res = np.zeros((T, 2))
    scalars = (r2s, inv_h, pc.sigma_h4, pc.kvisc, pc.eta2)
    for gap in args.gap:
        rng_own = list_runs(n, start, nbr, gap)
        width = np.clip(rng_own[:, :, 1] - rng_own[:, :, 0], 0, None).sum(1)
        nruns = int((rng_own[:, :, 1] > rng_own[:, :, 0]).sum())
        b_own = chunks_by_work(width, T)
        call = partial(call_rows, S_own, first_own, rng_own, b_own, acc, res, scalars)
        label = f"runs, gap {gap}"
        call(loops[False])
        power, pairs = res[:, 0].sum(), int(res[:, 1].sum())
        sums = acc[:, :, :n].sum(axis=0)
        err = np.abs(sums - ref).max(axis=1) / np.abs(ref).max(axis=1)
        if pairs != pairs_ref or err.max() > 1e-12 or abs(power - power_ref) > 1e-12 * abs(power_ref):
            raise SystemExit(f"{label}: differs from the kept loop (pairs {pairs} / "
                             f"{pairs_ref}, sums {err.max():.2e}, power {power} / {power_ref})")
        timed[label] = (lambda call=call: call(loops[False]))
        meta[label] = ("", f"{width.sum() / n:.1f} ({nruns / n:.1f} runs)")
        f4, c4, r4 = group_union_runs(n, rng_own, GROUP, gap)
        for mult in args.pad:
            rp = pad_runs(rng_own, mult, n + PAD)
            r4p = pad_runs(r4, mult, n + PAD)
            for lab, fn, arg, work in (
                    (f"runs, gap {gap}, padded to {mult}", loops[False][0],
                     (S_own, first_own, rp), np.clip(rp[:, :, 1] - rp[:, :, 0], 0, None).sum(1)),
                    (f"runs4, gap {gap}, padded to {mult}", loops[False][1],
                     (S_own, f4, c4, r4p), np.clip(r4p[:, :, 1] - r4p[:, :, 0], 0, None).sum(1) * c4)):
                bb = chunks_by_work(work, T)
                extra = (True,) if fn is loops[False][1] else ()
                cp = partial(fn, *arg, bb, acc, res, *scalars, *extra)
                cp()
                power, pairs = res[:, 0].sum(), int(res[:, 1].sum())
                sums = acc[:, :, :n].sum(axis=0)
                err = np.abs(sums - ref).max(axis=1) / np.abs(ref).max(axis=1)
                if pairs != pairs_ref or err.max() > 1e-12 or abs(power - power_ref) > 1e-12 * abs(power_ref):
                    raise SystemExit(f"{lab}: differs from the kept loop (pairs {pairs} / "
                                     f"{pairs_ref}, sums {err.max():.2e}, power {power} / {power_ref})")
                timed[lab] = cp
                meta[lab] = ("", f"{work.sum() / n:.1f}")
        w4 = np.clip(r4[:, :, 1] - r4[:, :, 0], 0, None).sum(1) * c4
        b_4 = chunks_by_work(w4, T)
        call4 = partial(loops[False][1], S_own, f4, c4, r4, b_4, acc, res, *scalars, True)
        label4 = f"runs4 (groups of {GROUP}), gap {gap}"
        call4()
        power, pairs = res[:, 0].sum(), int(res[:, 1].sum())
        sums = acc[:, :, :n].sum(axis=0)
        err = np.abs(sums - ref).max(axis=1) / np.abs(ref).max(axis=1)
        if pairs != pairs_ref or err.max() > 1e-12 or abs(power - power_ref) > 1e-12 * abs(power_ref):
            raise SystemExit(f"{label4}: differs from the kept loop (pairs {pairs} / "
                             f"{pairs_ref}, sums {err.max():.2e}, power {power} / {power_ref})")
        timed[label4] = call4
        meta[label4] = ("", f"{w4.sum() / n:.1f} ({(r4[:, :, 1] > r4[:, :, 0]).sum() / f4.size:.1f} runs a group)")
        for bw in args.block_width if gap == args.gap[0] else ():
            blk = runs_to_blocks(rng_own, bw)
            nblk = int((blk[:, :, 1] > 0).sum())
            fixed = make_fixed_block_loop(bw)
            b_blk = chunks_by_work((blk[:, :, 1] > 0).sum(1), T)
            callb = partial(fixed, S_own, blk, b_blk, acc, res, *scalars)
            labelb = f"runs in blocks of {bw}, gap {gap}"
            callb()
            power, pairs = res[:, 0].sum(), int(res[:, 1].sum())
            sums = acc[:, :, :n].sum(axis=0)
            err = np.abs(sums - ref).max(axis=1) / np.abs(ref).max(axis=1)
            if pairs != pairs_ref or err.max() > 1e-12 or abs(power - power_ref) > 1e-12 * abs(power_ref):
                raise SystemExit(f"{labelb}: differs from the kept loop (pairs {pairs} / "
                                 f"{pairs_ref}, sums {err.max():.2e}, power {power} / {power_ref})")
            timed[labelb] = callb
            meta[labelb] = ("", f"{nblk * bw / n:.1f} ({nblk / n:.1f} blocks)")
    if args.tail_folding:
        llvm_binding.set_option("", f"-prefer-predicate-over-epilogue={TAIL_DEFAULT}")
        later = make_loops(False)[1]          # compiled after the reset: the check that it took
        call_l = partial(later, S_own, f4, c4, r4, b_4, acc, res, *scalars, True)
        call_l()
        timed["runs4, compiled after the option's reset"] = call_l
        meta["runs4, compiled after the option's reset"] = ("", "")
    timed["copy into sorted order"] = to_sorted
    meta["copy into sorted order"] = ("", "")
    names = list(timed)
    clock = timer(T)
    times = {k: [] for k in names}
    for r in range(args.rounds):
        for k in names[r % len(names):] + names[:r % len(names)]:
            times[k].append(clock(timed[k]))
    kept = statistics.median(times["kept"])
    for k in names:
        t = statistics.median(times[k])
        print(f"| {k} | {meta[k][0]} | {meta[k][1]} | {1e3 * t:.2f} | {kept / t:.2f} |")


if __name__ == "__main__":
    main()
