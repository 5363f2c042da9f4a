"""In-process A/B of variants of the vectorised pair loop's sums/scatter pass, at 0 T and at a
run's last state (the lattice dissolved), by the process CPU time of `_accumulate_pairs_once`
alone on 1 thread: each round is `--slices` slices of `--calls` calls of every variant in turns
(the order rotated), the scratch and the buffer placed anew each round (the loop's speed depends
on where they lie), the states advanced a few steps between rounds. Before timing, every variant
is checked bit for bit against the code's scalar loop (buffers, powers and pair count; -0.0 and
+0.0 told apart), both viscous terms, 1 and 3 chunks, on both states.

    python benchmarks/pairloop_ab.py --run RUN_DIR [--rounds 15] [--variants base copy a b_gather]

RUN_DIR (run.h5 + checkpoint.h5) is only read. Variants (all bit-identical by construction; see
the functions' docstrings):
  base      rhs._accumulate_pairs_once as it is (since this harness's commit: b_gather)
  scalar    the same with vectorise=False: the code's scalar loop
  copy      the vectorised loop before (27f9408: the sums pass skips f == 0 with a branch),
            compiled in this file
  a         branch-free sums: out-of-range pairs (f = 0) added as exact zeros, pairs counted
            with a select; the ghost branch keeps `if f != 0`
  a_ghost   as a, the ghost branch unconditional too
  b_arith   compaction right after the arithmetic pass (rows 0-3 moved down in place, j in row
            4 as int64 bits), then the sums pass over the in-range pairs only
  b_gather  compaction in the gather pass (r2 computed there; j in a 6th scratch row), the
            arithmetic and sums passes over the in-range pairs only (the kept loop's code,
            compiled here without the scalar path beside it)
  b_idx     after the arithmetic pass, the in-range positions compacted into row 4 (one store a
            pair); the sums pass reads the rows at those positions
  f32       b_gather with float32 pair geometry and arithmetic, float64 sums (not bit-identical:
            the check prints its relative error instead)
  rcp32     b_gather with 1/(r^2 + eta^2) from a float32 division and one Newton step in
            float64 (not bit-identical: ~1e-14 relative)
Cost probes (Monaghan's term; they compute something else, so --no-check or read their error
as a check that they ran): b_gather with the square root left out (no_sqrt), the division
replaced by a product (no_div), the whole arithmetic pass left out (no_arith): what each part
of the loop costs.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numba  # noqa: E402
import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

from sphcli.rundir.runfile import open_run  # noqa: E402
from sphcli.solver import rhs  # noqa: E402
from sphcli.solver.constants import VISC_MONAGHAN, VISC_MORRIS  # noqa: E402
from sphcli.solver.rhs import P, SUPPORT_Q2, U, V, VOL, X, Y  # noqa: E402
from sphcli.solver.rhs_vectorised import SCRATCH_ROWS, wc2_block, wc2_grad_factor  # noqa: E402
from sphcli.solver.simulation import Simulation  # noqa: E402


# --------------------------------------------------------------------------------------------
# variants of pairs_of_vectorised (same signature)

@nb.njit(inline="always")
def pairs_copy(i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va,
               Pa, VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, morris, T, buf, ii,
               npair, power, wall):
    """rhs_vectorised.pairs_of_vectorised as of 27f9408, verbatim."""
    k0 = nbr_start[i]
    m = nbr_start[i + 1] - k0
    for t in range(m):
        j = nbr[k0 + t]
        T[0, t] = xi - Xa[j]
        T[1, t] = yi - Ya[j]
        T[2, t] = ui - Ua[j]
        T[3, t] = vi - Va[j]
        T[4, t] = pi_ + Pa[j]
    wc2_block(m, T, r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
    s0 = s1 = s2 = 0.0
    for t in range(m):
        f = T[4, t]
        if f == 0.0:
            continue
        j = nbr[k0 + t]
        vj = VOLa[j]
        s = T[0, t]
        fx = T[1, t]
        fy = T[2, t]
        s0 += s * vj
        s1 += fx * vj
        s2 += fy * vj
        if j < n:
            npair += 2
            jj = o + j - lo
            buf[jj, 0] += s * voli
            buf[jj, 1] -= fx * voli
            buf[jj, 2] -= fy * voli
            power += voli * vj * T[3, t]
        else:
            npair += 1
            rx = xi - Xa[j]
            ry = yi - Ya[j]
            gx = f * rx
            gy = f * ry
            uij = ui - Ua[j]
            vij = vi - Va[j]
            r2 = rx * rx + ry * ry
            if morris:
                w = f * r2 / (r2 + eta2)
                wx = w * uij
                wy = w * vij
            else:
                pij = (uij * rx + vij * ry) / (r2 + eta2)
                wx = pij * gx
                wy = pij * gy
            power += voli * vj * (ui * wx + vi * wy)
            wall -= voli * (Pa[j] * (ui * gx + vi * gy) + pi_ * (Ua[j] * gx + Va[j] * gy)) * vj
    buf[ii, 0] += s0
    buf[ii, 1] += s1
    buf[ii, 2] += s2
    return npair, power, wall


@nb.njit(inline="always")
def ghost_terms(f, xi, yi, ui, vi, pi_, voli, vj, j, Xa, Ya, Ua, Va, Pa, eta2, morris, power,
                wall):
    """A ghost pair's viscous power and wall power, recomputed as the scalar loop does."""
    rx = xi - Xa[j]
    ry = yi - Ya[j]
    gx = f * rx
    gy = f * ry
    uij = ui - Ua[j]
    vij = vi - Va[j]
    r2 = rx * rx + ry * ry
    if morris:
        w = f * r2 / (r2 + eta2)
        wx = w * uij
        wy = w * vij
    else:
        pij = (uij * rx + vij * ry) / (r2 + eta2)
        wx = pij * gx
        wy = pij * gy
    power += voli * vj * (ui * wx + vi * wy)
    wall -= voli * (Pa[j] * (ui * gx + vi * gy) + pi_ * (Ua[j] * gx + Va[j] * gy)) * vj
    return power, wall


@nb.njit(inline="always")
def pairs_a(i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va,
            Pa, VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, morris, T, buf, ii,
            npair, power, wall):
    """Branch-free sums: beyond the support f = +0.0, so s, fx, fy and the power term are
    +-0.0, and x + (+-0.0) == x for every x the sums can hold (they start at +0.0 and a sum
    of finite terms from +0.0 is never -0.0). The pair count takes a select."""
    k0 = nbr_start[i]
    m = nbr_start[i + 1] - k0
    for t in range(m):
        j = nbr[k0 + t]
        T[0, t] = xi - Xa[j]
        T[1, t] = yi - Ya[j]
        T[2, t] = ui - Ua[j]
        T[3, t] = vi - Va[j]
        T[4, t] = pi_ + Pa[j]
    wc2_block(m, T, r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
    s0 = s1 = s2 = 0.0
    for t in range(m):
        f = T[4, t]
        inr = f != 0.0
        j = nbr[k0 + t]
        vj = VOLa[j]
        s = T[0, t]
        fx = T[1, t]
        fy = T[2, t]
        s0 += s * vj
        s1 += fx * vj
        s2 += fy * vj
        if j < n:
            npair += 2 if inr else 0
            jj = o + j - lo
            buf[jj, 0] += s * voli
            buf[jj, 1] -= fx * voli
            buf[jj, 2] -= fy * voli
            power += voli * vj * T[3, t]
        elif inr:
            npair += 1
            power, wall = ghost_terms(f, xi, yi, ui, vi, pi_, voli, vj, j, Xa, Ya, Ua, Va, Pa,
                                      eta2, morris, power, wall)
    buf[ii, 0] += s0
    buf[ii, 1] += s1
    buf[ii, 2] += s2
    return npair, power, wall


@nb.njit(inline="always")
def pairs_a_ghost(i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va,
                  Pa, VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, morris, T, buf, ii,
                  npair, power, wall):
    """As pairs_a, the ghost pair's terms unconditional too (exact zeros for f = 0)."""
    k0 = nbr_start[i]
    m = nbr_start[i + 1] - k0
    for t in range(m):
        j = nbr[k0 + t]
        T[0, t] = xi - Xa[j]
        T[1, t] = yi - Ya[j]
        T[2, t] = ui - Ua[j]
        T[3, t] = vi - Va[j]
        T[4, t] = pi_ + Pa[j]
    wc2_block(m, T, r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
    s0 = s1 = s2 = 0.0
    for t in range(m):
        f = T[4, t]
        inr = f != 0.0
        j = nbr[k0 + t]
        vj = VOLa[j]
        s = T[0, t]
        fx = T[1, t]
        fy = T[2, t]
        s0 += s * vj
        s1 += fx * vj
        s2 += fy * vj
        if j < n:
            npair += 2 if inr else 0
            jj = o + j - lo
            buf[jj, 0] += s * voli
            buf[jj, 1] -= fx * voli
            buf[jj, 2] -= fy * voli
            power += voli * vj * T[3, t]
        else:
            npair += 1 if inr else 0
            power, wall = ghost_terms(f, xi, yi, ui, vi, pi_, voli, vj, j, Xa, Ya, Ua, Va, Pa,
                                      eta2, morris, power, wall)
    buf[ii, 0] += s0
    buf[ii, 1] += s1
    buf[ii, 2] += s2
    return npair, power, wall


@nb.njit(inline="always")
def pairs_b_arith(i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va,
                  Pa, VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, morris, T, buf, ii,
                  npair, power, wall):
    """Compaction after the arithmetic pass: rows 0-3 of the in-range pairs moved down in
    place (write always, advance by f != 0), j in row 4 (as int64 bits); the sums pass runs
    over those only, in the same order. A ghost pair's f is recomputed from (rx, ry)."""
    k0 = nbr_start[i]
    m = nbr_start[i + 1] - k0
    for t in range(m):
        j = nbr[k0 + t]
        T[0, t] = xi - Xa[j]
        T[1, t] = yi - Ya[j]
        T[2, t] = ui - Ua[j]
        T[3, t] = vi - Va[j]
        T[4, t] = pi_ + Pa[j]
    wc2_block(m, T, r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
    TI = T.view(np.int64)
    w = 0
    for t in range(m):
        f = T[4, t]
        T[0, w] = T[0, t]
        T[1, w] = T[1, t]
        T[2, w] = T[2, t]
        T[3, w] = T[3, t]
        TI[4, w] = nbr[k0 + t]
        w += 1 if f != 0.0 else 0
    s0 = s1 = s2 = 0.0
    for t in range(w):
        j = TI[4, t]
        vj = VOLa[j]
        s = T[0, t]
        fx = T[1, t]
        fy = T[2, t]
        s0 += s * vj
        s1 += fx * vj
        s2 += fy * vj
        if j < n:
            npair += 2
            jj = o + j - lo
            buf[jj, 0] += s * voli
            buf[jj, 1] -= fx * voli
            buf[jj, 2] -= fy * voli
            power += voli * vj * T[3, t]
        else:
            npair += 1
            rx = xi - Xa[j]
            ry = yi - Ya[j]
            f = wc2_grad_factor(rx * rx + ry * ry, inv_h, sigma_h4)
            power, wall = ghost_terms(f, xi, yi, ui, vi, pi_, voli, vj, j, Xa, Ya, Ua, Va, Pa,
                                      eta2, morris, power, wall)
    buf[ii, 0] += s0
    buf[ii, 1] += s1
    buf[ii, 2] += s2
    return npair, power, wall


def compacted_pairs(arithmetic):
    """Compaction in the gather pass (T has 6 rows: j in row 5 as int64 bits): only the
    in-range pairs reach the arithmetic and sums passes, in the same order. With
    `arithmetic` = wc2_block this is the kept loop's code (variant b_gather); the cost probes
    below put another arithmetic pass in its place."""

    @nb.njit(inline="always")
    def pairs(i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va,
              Pa, VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, morris, T, buf, ii,
              npair, power, wall):
        k0 = nbr_start[i]
        m = nbr_start[i + 1] - k0
        TI = T.view(np.int64)
        w = 0
        for t in range(m):
            j = nbr[k0 + t]
            rx = xi - Xa[j]
            ry = yi - Ya[j]
            T[0, w] = rx
            T[1, w] = ry
            T[2, w] = ui - Ua[j]
            T[3, w] = vi - Va[j]
            T[4, w] = pi_ + Pa[j]
            TI[5, w] = j
            w += 1 if rx * rx + ry * ry < r2_support else 0
        arithmetic(w, T, r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
        s0 = s1 = s2 = 0.0
        for t in range(w):
            j = TI[5, t]
            vj = VOLa[j]
            s = T[0, t]
            fx = T[1, t]
            fy = T[2, t]
            s0 += s * vj
            s1 += fx * vj
            s2 += fy * vj
            if j < n:
                npair += 2
                jj = o + j - lo
                buf[jj, 0] += s * voli
                buf[jj, 1] -= fx * voli
                buf[jj, 2] -= fy * voli
                power += voli * vj * T[3, t]
            else:
                npair += 1
                power, wall = ghost_terms(T[4, t], xi, yi, ui, vi, pi_, voli, vj, j, Xa, Ya, Ua,
                                          Va, Pa, eta2, morris, power, wall)
        buf[ii, 0] += s0
        buf[ii, 1] += s1
        buf[ii, 2] += s2
        return npair, power, wall

    return pairs


# Cost probes: the kept loop with one part of its arithmetic pass changed or left out, to
# measure what that part costs (ninth sitting, README "Performance"). Monaghan's term only
# (the default case); not results: no_sqrt, no_div and no_arith compute something else.
PROBE_NO_SQRT, PROBE_NO_DIV, PROBE_RCP32, PROBE_NO_ARITH = range(4)


def probe_block(probe):
    """wc2_block's Monaghan branch with `probe` applied (a compile-time constant here)."""

    @nb.njit(inline="always")
    def block(m, T, r2_support, inv_h, sigma_h4, kvisc, eta2, morris):
        if probe == PROBE_NO_ARITH:             # the pass left out: gather and sums alone
            return
        for t in range(m):
            rx = T[0, t]
            ry = T[1, t]
            uij = T[2, t]
            vij = T[3, t]
            ps = T[4, t]
            r2 = rx * rx + ry * ry
            if probe == PROBE_NO_SQRT:          # q^2 in place of q
                a = 1.0 - 0.5 * (r2 * inv_h)
                f = sigma_h4 * (-5.0 * a * a * a)
            else:
                f = wc2_grad_factor(r2, inv_h, sigma_h4)
            f = f if r2 < r2_support else 0.0
            gx = f * rx
            gy = f * ry
            s = uij * gx + vij * gy
            d = r2 + eta2
            if probe == PROBE_NO_DIV:           # a product in place of the quotient
                pij = (uij * rx + vij * ry) * d
            elif probe == PROBE_RCP32:          # float32 reciprocal, one Newton step in float64
                y = np.float64(np.float32(1.0) / np.float32(d))
                pij = (uij * rx + vij * ry) * (y * (2.0 - d * y))
            else:
                pij = (uij * rx + vij * ry) / d
            T[0, t] = s
            T[1, t] = kvisc * (pij * gx) - ps * gx
            T[2, t] = kvisc * (pij * gy) - ps * gy
            T[3, t] = pij * s
            T[4, t] = f

    return block


@nb.njit(inline="always")
def pairs_b_idx(i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va,
                Pa, VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, morris, T, buf, ii,
                npair, power, wall):
    """An index list instead of moved data: after the arithmetic pass, the positions t of the
    in-range pairs are compacted into row 4 in place (one store a pair, write always, advance
    by f != 0); the sums pass reads rows 0-3 at those positions. 5 rows; a ghost pair's f is
    recomputed from (rx, ry)."""
    k0 = nbr_start[i]
    m = nbr_start[i + 1] - k0
    for t in range(m):
        j = nbr[k0 + t]
        T[0, t] = xi - Xa[j]
        T[1, t] = yi - Ya[j]
        T[2, t] = ui - Ua[j]
        T[3, t] = vi - Va[j]
        T[4, t] = pi_ + Pa[j]
    wc2_block(m, T, r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
    TI = T.view(np.int64)
    w = 0
    for t in range(m):
        f = T[4, t]
        TI[4, w] = t
        w += 1 if f != 0.0 else 0
    s0 = s1 = s2 = 0.0
    for k in range(w):
        t = TI[4, k]
        j = nbr[k0 + t]
        vj = VOLa[j]
        s = T[0, t]
        fx = T[1, t]
        fy = T[2, t]
        s0 += s * vj
        s1 += fx * vj
        s2 += fy * vj
        if j < n:
            npair += 2
            jj = o + j - lo
            buf[jj, 0] += s * voli
            buf[jj, 1] -= fx * voli
            buf[jj, 2] -= fy * voli
            power += voli * vj * T[3, t]
        else:
            npair += 1
            rx = xi - Xa[j]
            ry = yi - Ya[j]
            f = wc2_grad_factor(rx * rx + ry * ry, inv_h, sigma_h4)
            power, wall = ghost_terms(f, xi, yi, ui, vi, pi_, voli, vj, j, Xa, Ya, Ua, Va, Pa,
                                      eta2, morris, power, wall)
    buf[ii, 0] += s0
    buf[ii, 1] += s1
    buf[ii, 2] += s2
    return npair, power, wall


@nb.njit(inline="always")
def pairs_f32(i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va,
              Pa, VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, morris, T, buf, ii,
              npair, power, wall):
    """float32 pair geometry, float64 sums (issue 12's option): b_gather with a float32
    scratch (j in row 5 as int32 bits), the differences rounded to float32 in the gather pass
    and the arithmetic pass in float32 (twice the lanes of a vector register); the sums, the
    scatter and the ghost terms in float64. Not bit-identical (run with --no-check; the
    relative change of the sums is printed)."""
    k0 = nbr_start[i]
    m = nbr_start[i + 1] - k0
    TI = T.view(np.int32)
    w = 0
    for t in range(m):
        j = nbr[k0 + t]
        rx = xi - Xa[j]
        ry = yi - Ya[j]
        T[0, w] = rx
        T[1, w] = ry
        T[2, w] = ui - Ua[j]
        T[3, w] = vi - Va[j]
        T[4, w] = pi_ + Pa[j]
        TI[5, w] = j
        w += 1 if rx * rx + ry * ry < r2_support else 0
    ih = np.float32(inv_h)
    sh = np.float32(sigma_h4)
    kv = np.float32(kvisc)
    e2 = np.float32(eta2)
    half = np.float32(0.5)
    one = np.float32(1.0)
    five = np.float32(-5.0)
    for t in range(w):
        rx = T[0, t]
        ry = T[1, t]
        uij = T[2, t]
        vij = T[3, t]
        ps = T[4, t]
        r2 = rx * rx + ry * ry
        a = one - half * (np.sqrt(r2) * ih)
        f = sh * (five * a * a * a)
        gx = f * rx
        gy = f * ry
        sp = uij * gx + vij * gy
        if morris:
            wm = f * r2 / (r2 + e2)
            T[1, t] = kv * (wm * uij) - ps * gx
            T[2, t] = kv * (wm * vij) - ps * gy
            T[3, t] = wm * (uij * uij + vij * vij)
        else:
            pij = (uij * rx + vij * ry) / (r2 + e2)
            T[1, t] = kv * (pij * gx) - ps * gx
            T[2, t] = kv * (pij * gy) - ps * gy
            T[3, t] = pij * sp
        T[0, t] = sp
        T[4, t] = f
    s0 = s1 = s2 = 0.0
    for t in range(w):
        j = TI[5, t]
        vj = VOLa[j]
        s = np.float64(T[0, t])
        fx = np.float64(T[1, t])
        fy = np.float64(T[2, t])
        s0 += s * vj
        s1 += fx * vj
        s2 += fy * vj
        if j < n:
            npair += 2
            jj = o + j - lo
            buf[jj, 0] += s * voli
            buf[jj, 1] -= fx * voli
            buf[jj, 2] -= fy * voli
            power += voli * vj * np.float64(T[3, t])
        else:
            npair += 1
            power, wall = ghost_terms(np.float64(T[4, t]), xi, yi, ui, vi, pi_, voli, vj, j, Xa,
                                      Ya, Ua, Va, Pa, eta2, morris, power, wall)
    buf[ii, 0] += s0
    buf[ii, 1] += s1
    buf[ii, 2] += s2
    return npair, power, wall


def make_loop(pairs_fn):
    """`rhs._accumulate_pairs_once`'s vectorised path with `pairs_fn` in place of
    pairs_of_vectorised (the scalar path is not needed here: WC2, no diffusion)."""

    @nb.njit(parallel=True, fastmath=False)
    def loop(F, n, nbr_start, nbr, pc, GR, bounds, offsets, buf, power_chunk, scratch):
        sigma_h4, h = pc.sigma_h4, pc.h
        kvisc, viscous_term, eta2 = pc.kvisc, pc.viscous_term, pc.eta2
        Xa = F[X]
        Ya = F[Y]
        Ua = F[U]
        Va = F[V]
        Pa = F[P]
        VOLa = F[VOL]
        r2_support = SUPPORT_Q2 * h * h
        inv_h = 1.0 / h
        pairs = 0
        for c in nb.prange(bounds.size - 1):
            lo, o = bounds[c], offsets[c]
            buf[o:offsets[c + 1], :] = 0.0
            npair = 0
            power = 0.0
            wall = 0.0
            T = scratch[c]
            for i in range(lo, bounds[c + 1]):
                xi, yi, ui, vi, pi_, voli = Xa[i], Ya[i], Ua[i], Va[i], Pa[i], VOLa[i]
                ii = o + i - lo
                npair, power, wall = pairs_fn(
                    i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va, Pa,
                    VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, viscous_term == VISC_MORRIS,
                    T, buf, ii, npair, power, wall)
            power_chunk[c, 0] = kvisc * power
            power_chunk[c, 1] = wall
            pairs += npair
        return pairs

    return loop


VARIANTS = {
    "base": (rhs._accumulate_pairs_once, SCRATCH_ROWS),
    "scalar": (rhs._accumulate_pairs_once, SCRATCH_ROWS),   # the code's scalar loop
    "copy": (make_loop(pairs_copy), 5),
    "a": (make_loop(pairs_a), 5),
    "a_ghost": (make_loop(pairs_a_ghost), 5),
    "b_arith": (make_loop(pairs_b_arith), 5),
    "b_gather": (make_loop(compacted_pairs(wc2_block)), 6),
    "b_idx": (make_loop(pairs_b_idx), 5),
    "f32": (make_loop(pairs_f32), 6, np.float32),
    "no_sqrt": (make_loop(compacted_pairs(probe_block(PROBE_NO_SQRT))), 6),
    "no_div": (make_loop(compacted_pairs(probe_block(PROBE_NO_DIV))), 6),
    "rcp32": (make_loop(compacted_pairs(probe_block(PROBE_RCP32))), 6),
    "no_arith": (make_loop(compacted_pairs(probe_block(PROBE_NO_ARITH))), 6),
}


APPROXIMATE = {"f32", "rcp32", "no_sqrt", "no_div", "no_arith"}   # not bit-identical by design:
# the check prints their error


def call(name, sim, pc, buf, pw, scratch):
    fn = VARIANTS[name][0]
    if name == "scalar":
        pc = pc._replace(vectorise=False)
    return fn(sim.F, sim.n, sim.nbr_start, sim.nbr, pc, sim.GR, sim.bounds, sim.offsets, buf, pw,
              scratch)


def scratch_for(sim, name, rng=None):
    """A zeroed scratch like sim.scratch with the variant's rows (and dtype); with rng, at a random 8-byte offset
    (the loop's speed depends on where its arrays lie, by up to 1.6x in some processes: each
    round samples another placement)."""
    rows = VARIANTS[name][1]
    shape = (sim.scratch.shape[0], rows, sim.scratch.shape[2])
    dtype = VARIANTS[name][2] if len(VARIANTS[name]) > 2 else np.float64
    if rng is None:
        return np.zeros(shape, dtype)
    off = int(rng.integers(0, 512))
    return np.zeros(off + int(np.prod(shape)), dtype)[off:].reshape(shape)


def bits(a):
    return np.ascontiguousarray(a).view(np.uint64)


def check(sim, names, label):
    """Every variant against the code's scalar loop and its vectorised loop, bit for bit."""
    from tests.test_pair_loops import force_chunks  # noqa: PLC0415
    saved = sim.power_chunk, sim.bounds, sim.offsets, sim.buf, sim.scratch
    bad = []
    for chunks in (1, 3):
        force_chunks(sim, chunks)
        for visc in (VISC_MONAGHAN, VISC_MORRIS):
            pc = sim.pc._replace(viscous_term=visc)
            ref = {}
            for vec in (False, True):
                buf, pw = np.zeros_like(sim.buf), np.zeros_like(sim.power_chunk)
                p = rhs._accumulate_pairs_once(sim.F, sim.n, sim.nbr_start, sim.nbr,
                                               pc._replace(vectorise=vec), sim.GR, sim.bounds,
                                               sim.offsets, buf, pw, sim.scratch)
                ref[vec] = p, bits(buf), bits(pw)
            for name in ["scalar-vs-vectorised"] + names:
                if name == "scalar-vs-vectorised":
                    got = ref[True]
                else:
                    buf, pw = np.zeros_like(sim.buf), np.zeros_like(sim.power_chunk)
                    p = call(name, sim, pc, buf, pw, scratch_for(sim, name))
                    if name in APPROXIMATE:           # not bit-identical by design: how far off
                        ref_buf = ref[False][1].view(np.float64).reshape(buf.shape)
                        rel = np.abs(buf - ref_buf).max(axis=0) / np.abs(ref_buf).max(axis=0)
                        ref_pw = ref[False][2].view(np.float64).reshape(pw.shape)
                        print(f"  {name} at {label}, {chunks} chunk(s), viscous {visc}: max "
                              f"|change| / max |sum| per column {np.array2string(rel, precision=2)}"
                              f", powers {np.array2string(pw / ref_pw - 1, precision=2)}")
                        continue
                    got = p, bits(buf), bits(pw)
                same = (got[0] == ref[False][0] and np.array_equal(got[1], ref[False][1])
                        and np.array_equal(got[2], ref[False][2]))
                if not same:
                    bad.append((name, chunks, visc))
    sim.power_chunk, sim.bounds, sim.offsets, sim.buf, sim.scratch = saved
    print(f"bit-identity at {label}: " + ("all variants identical to the scalar loop "
                                          "(1 and 3 chunks, Monaghan and Morris)" if not bad
                                          else f"DIFFERENT: {bad}"), flush=True)
    return not bad


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", required=True)
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--slices", type=int, default=8, help="slices per round")
    ap.add_argument("--calls", type=int, default=4, help="loop calls per variant per slice")
    ap.add_argument("--seed", type=int, default=None, help="placement of the per-round arrays")
    ap.add_argument("--no-check", action="store_true", help="skip the bit-identity check")
    ap.add_argument("--advance", type=int, default=3, help="steps between rounds")
    ap.add_argument("--variants", nargs="+", default=["base", "copy", "a", "b_arith", "b_gather"])
    a = ap.parse_args()
    numba.set_num_threads(1)
    run = open_run(a.run)
    case, ck = run.case, run.checkpoint()
    sims = {}
    for label, state in (("0 T", None), ("20 T", ck["state"])):
        sim = Simulation(case, state=state)
        rb = sim.rebuilds
        while sim.rebuilds < rb + 2:
            sim.advance(sim.stable_dt())
        sims[label] = sim
    names = [v for v in a.variants if v not in ("base", "scalar")]
    for label, sim in sims.items():
        if not a.no_check:
            check(sim, names, label)
    pcs = {label: sim.pc for label, sim in sims.items()}
    times = {(lab, v): [] for lab in sims for v in a.variants}
    order = list(a.variants)
    stats = {}
    for label, sim in sims.items():
        k0, k1 = sim.nbr_start[0], sim.nbr_start[sim.n]
        owner = np.repeat(np.arange(sim.n), np.diff(sim.nbr_start[:sim.n + 1]))
        j = sim.nbr[k0:k1].astype(np.int64)
        dx = sim.F[X, owner] - sim.F[X, j]
        dy = sim.F[Y, owner] - sim.F[Y, j]
        inr = dx * dx + dy * dy < SUPPORT_Q2 * sim.c.h ** 2
        flips = np.count_nonzero(inr[1:] != inr[:-1]) / inr.size
        stats[label] = (k1 - k0, inr.mean(), flips)
    print(f"{case.name}: {sims['0 T'].n} fluid particles, 1 thread, {a.slices} x {a.calls} "
          f"calls per variant per round, {a.rounds} rounds, process CPU time, numba {numba.__version__}")
    for label, (nst, frac, flips) in stats.items():
        print(f"  {label}: {nst} stored pairs, {frac:.3f} within 2h, in/out changes per stored "
              f"pair {flips:.3f}")
    rng = np.random.default_rng(a.seed)
    for r in range(a.rounds):
        order = order[1:] + order[:1]                     # rotate who goes first
        for label, sim in sims.items():
            pc = pcs[label]
            scr = {v: scratch_for(sim, v, rng) for v in a.variants}
            off = int(rng.integers(0, 512))
            buf = np.zeros(off + sim.buf.size)[off:].reshape(sim.buf.shape)
            pw = np.zeros_like(sim.power_chunk)
            acc = dict.fromkeys(a.variants, 0.0)
            for sl in range(a.slices):                    # variants in turns, slice by slice
                for v in order[sl % len(order):] + order[:sl % len(order)]:
                    call(v, sim, pc, buf, pw, scr[v])     # warm the caches alike
                    t0 = time.process_time()
                    for _ in range(a.calls):
                        call(v, sim, pc, buf, pw, scr[v])
                    acc[v] += time.process_time() - t0
            for v in a.variants:
                times[label, v].append(acc[v] / (a.calls * a.slices))
        print(f"round {r + 1}: " + "; ".join(
            f"{lab} " + " ".join(f"{v} {1e3 * times[lab, v][-1]:.2f}" for v in a.variants)
            for lab in sims) + " ms", flush=True)
        for sim in sims.values():
            for _ in range(a.advance):
                sim.advance(sim.stable_dt())
    print("\n| variant | state | loop time per call, ms (median) | min – max | "
          "speed vs base (median of per-round ratios) | min – max |")
    print("|---|---|---|---|---|---|")
    for v in a.variants:
        for lab in sims:
            ts = times[lab, v]
            rs = [b / t for b, t in zip(times[lab, "base"], ts)]
            print(f"| {v} | {lab} | {1e3 * statistics.median(ts):.2f} | "
                  f"{1e3 * min(ts):.2f} – {1e3 * max(ts):.2f} | {statistics.median(rs):.3f} | "
                  f"{min(rs):.3f} – {max(rs):.3f} |")
    print("\n20 T / 0 T loop-speed ratio (median of per-round ratios t0/t20):")
    for v in a.variants:
        rs = [t0 / t20 for t0, t20 in zip(times["0 T", v], times["20 T", v])]
        print(f"  {v}: {statistics.median(rs):.3f} ({min(rs):.3f} – {max(rs):.3f})")


if __name__ == "__main__":
    main()
