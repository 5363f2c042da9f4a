"""The full right-hand side over runs of consecutive particle indices (`solver.pair_scheme: runs`;
docs/method.md §5.5, README "Performance"): the sums of sphcli.solver.rhs.symmetric_rhs, each
pair once, for Wendland C2 without density diffusion, either viscous term.

Particles that are neighbours in space are mostly neighbours in index too (the lattice is laid
down row by row, and the particles stay near their start), so the fluid partners in the half
Verlet list of a group of GROUP consecutive fluid particles, merged, form a few runs [ja, jb) of
consecutive indices (~5 of ~10 each at dx/h 0.5). The loop takes each group against its runs:
contiguous loads of the partners' fields, the GROUP particles' pair terms per partner, contiguous
stores of the partners' sums: LLVM vectorises it, and it is compiled with the loop's tail folded
into masked vector instructions (`tail_folded`; a run is too short for a scalar remainder).

Each candidate j of a run counts for particle i only if j > i (a fluid pair belongs to its
smaller index, as in the half list) and r_ij < 2h. A j within 2h of i with j > i is in i's
Verlet list (radius 2h + skin), hence in the group's runs: every pair is met exactly once, and
candidates that came from another member's list add exact zeros. Ghost pairs are taken from the
Verlet list, as in the symmetric loop. The sums are the same as the symmetric loop's to
round-off (in another order: tests/test_pair_runs.py).
"""
import math
from contextlib import contextmanager

import llvmlite.binding as llvm
import numba as nb
import numpy as np

from .cached_compile import compile_in_child
from .constants import VISC_MORRIS
from .neighbours import close_segment_gaps
from .rhs import P, RHO, SUPPORT_Q2, U, V, VOL, X, Y, slice_row
from .rhs_vectorised import wc2_grad_factor

GROUP = 4
# The loop's partial sums may be reassociated (vectorised sums over a run) and contracted
# (FMA): the sums differ from the symmetric loop's in the last bits only.
_FAST = {"reassoc", "contract", "nsz"}


@contextmanager
def tail_folded():
    """LLVM's loop vectoriser folds a loop's remainder into masked vector instructions for the
    functions compiled inside this block (the option is reset after: every other loop keeps
    LLVM's default scalar remainder, which suits them better)."""
    llvm.set_option("", "-prefer-predicate-over-epilogue=predicate-else-scalar-epilogue")
    try:
        yield
    finally:
        llvm.set_option("", "-prefer-predicate-over-epilogue=scalar-epilogue")


# -- the runs --------------------------------------------------------------------------------
_ONE = np.uint64(1)


@nb.njit(cache=True, inline="always")
def _bit_position(b):
    """The position of the single set bit of the uint64 b (exact: a power of two is a float)."""
    return int(math.log2(float(b)))


@nb.njit(cache=True, inline="always")
def _merged_runs(g, n, nbr_start, nbr, bits, words, runs, pos, limit):
    """The fluid partners of group g's particles merged into runs [ja, jb) of consecutive
    indices, in ascending order, written to runs[pos:limit] (as many as fit); returns (number of runs,
    whether the group has ghost partners). The partners are set as bits of `bits` (one per
    fluid particle, all zero between calls), the words touched listed in `words` and sorted
    (a dozen), and the runs read off those words: no sort of the partners themselves."""
    nw = 0
    ghosts = False
    for i in range(g * GROUP, min(g * GROUP + GROUP, n)):
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr[k]
            if j >= n:
                ghosts = True
                continue
            w = j >> 6
            if bits[w] == 0:
                words[nw] = w
                nw += 1
            bits[w] |= _ONE << np.uint64(j & 63)
    for t in range(1, nw):                     # insertion sort of the few words
        v = words[t]
        u = t - 1
        while u >= 0 and words[u] > v:
            words[u + 1] = words[u]
            u -= 1
        words[u + 1] = v
    count = 0
    end = -2                                   # one past the last run
    for t in range(nw):
        w = words[t]
        x = bits[w]
        bits[w] = np.uint64(0)
        base = w << 6
        while x != 0:
            low = x & (~x + _ONE)              # the lowest set bit: a run starts there
            y = x + low                        # the run cleared, the bit after it set
            after = y & (~y + _ONE)            # 0 if the run reaches the word's top bit
            ja = base + _bit_position(low)
            jb = base + (64 if after == 0 else _bit_position(after))
            if ja != end:                      # not the continuation from the word before
                count += 1
                if pos + count - 1 < limit:
                    runs[pos + count - 1, 0] = ja
            end = jb
            if pos + count - 1 < limit:
                runs[pos + count - 1, 1] = jb
            x = y & ~after
    return count, ghosts


@nb.njit(cache=True, parallel=True)
def count_runs(n, nbr_start, nbr, gbounds, bits, words, run_start, has_ghosts):
    """run_start[g + 1] = the number of runs of group g (the caller takes the prefix sums);
    has_ghosts[g] = 1 if any particle of group g has ghost partners. Chunk c (a range of
    groups, gbounds) works in bits[c] (zero) and words[c]."""
    for c in nb.prange(gbounds.size - 1):
        nowhere = np.empty((0, 2), np.int32)     # counted only: nothing written
        for g in range(gbounds[c], gbounds[c + 1]):
            count, ghosts = _merged_runs(g, n, nbr_start, nbr, bits[c], words[c], nowhere, 0, 0)
            run_start[g + 1] = count
            has_ghosts[g] = 1 if ghosts else 0


@nb.njit(cache=True, parallel=True)
def fill_runs(n, nbr_start, nbr, gbounds, bits, words, run_start, runs, reach):
    """runs[run_start[g]:run_start[g + 1]] = group g's runs; reach[c] = one past the largest
    particle index chunk c reaches (its own particles' end at least)."""
    for c in nb.prange(gbounds.size - 1):
        hi = min(gbounds[c + 1] * GROUP, n)
        for g in range(gbounds[c], gbounds[c + 1]):
            _merged_runs(g, n, nbr_start, nbr, bits[c], words[c], runs, run_start[g],
                         run_start[g + 1])
            if run_start[g + 1] > run_start[g]:
                hi = max(hi, runs[run_start[g + 1] - 1, 1])
        reach[c] = hi


@nb.njit(cache=True, parallel=True)
def fill_runs_in_segments(n, nbr_start, nbr, gbounds, bits, words, seg_start, run_start, runs,
                          has_ghosts, reach):
    """One-pass build when the run counts are roughly known (every rebuild after the first):
    chunk c writes its groups' runs one after the other into runs[seg_start[c]:seg_start[c+1]],
    then the segments are closed up into one CSR (what `count_runs` + `fill_runs` give).
    Returns False, leaving the caller to build in two passes, if a chunk did not fit."""
    chunks = gbounds.size - 1
    seg_end = np.empty(chunks, np.int64)
    for c in nb.prange(chunks):
        pos = seg_start[c]
        hi = min(gbounds[c + 1] * GROUP, n)
        for g in range(gbounds[c], gbounds[c + 1]):
            run_start[g] = pos
            count, ghosts = _merged_runs(g, n, nbr_start, nbr, bits[c], words[c], runs, pos,
                                         seg_start[c + 1])
            has_ghosts[g] = 1 if ghosts else 0
            pos += count
            if count > 0 and pos <= seg_start[c + 1]:
                hi = max(hi, runs[pos - 1, 1])
        seg_end[c] = pos
        reach[c] = hi
    for c in range(chunks):
        if seg_end[c] > seg_start[c + 1]:
            return False
    whole_runs = runs.view(np.int64).reshape(runs.shape[0])   # a run (ja, jb) as one entry
    run_start[gbounds[chunks]] = close_segment_gaps(whole_runs, run_start, gbounds, seg_start,
                                                    seg_end)
    return True


# -- the pair loop ---------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def _viscous(f, rx, ry, r2, uij, vij, gx, gy, eta2, morris):
    """The viscous term's pair vector w (times kvisc V_j in the sums) and u_ij.w, method.md
    §5.1: Morris et al. 1997 (r.grad W / (r^2 + eta^2)) u_ij, or Monaghan's pi_ij grad W."""
    if morris:
        w = f * r2 / (r2 + eta2)
        return w * uij, w * vij, w * (uij * uij + vij * vij)
    pij = (uij * rx + vij * ry) / (r2 + eta2)
    return pij * gx, pij * gy, pij * (uij * gx + vij * gy)


@nb.njit(cache=True, inline="always")
def _pair_terms(xi, yi, ui, vi, pi_, xj, yj, uj, vj, pj, ok, r2_support, inv_h, sigma_h4,
                kvisc, eta2, morris):
    """One pair's (u_ij.gradW, force x, force y, viscous power / kvisc, 1 within 2h), all 0
    beyond 2h or where not ok: the terms of rhs._accumulate_pairs_once, method.md §5.1."""
    rx = xi - xj
    ry = yi - yj
    r2 = rx * rx + ry * ry
    inside = ok & (r2 < r2_support)
    f = wc2_grad_factor(r2, inv_h, sigma_h4)
    f = f if inside else 0.0
    gx = f * rx                             # grad_i W_ij
    gy = f * ry
    uij = ui - uj
    vij = vi - vj
    s = uij * gx + vij * gy
    wx, wy, pw = _viscous(f, rx, ry, r2, uij, vij, gx, gy, eta2, morris)
    ps = pi_ + pj
    return s, kvisc * wx - ps * gx, kvisc * wy - ps * gy, pw, 1 if inside else 0


@nb.njit(cache=True, inline="always")
def _group_against_run(Xa, Ya, Ua, Va, Pa, VOLa, i0, k, ja, jb, B0, B1, B2, acc_i, r2_support,
                       inv_h, sigma_h4, kvisc, eta2, morris):
    """The up to GROUP particles i0 .. i0+k-1 against the candidates [ja, jb): their sums into
    acc_i (GROUP x 4: u.gradW, force x, force y, viscous power, each times V_j), the partners'
    into B0-B2 (the chunk's rows from ja on); returns the pairs within 2h. The four particles'
    bodies are written out, each with its own scalar sums, so that LLVM keeps the sixteen sums
    in vector registers across the vectorised candidate loop."""
    i1, i2, i3 = i0 + min(1, k - 1), i0 + min(2, k - 1), i0 + min(3, k - 1)
    x0, y0, u0, v0, p0, w0 = Xa[i0], Ya[i0], Ua[i0], Va[i0], Pa[i0], VOLa[i0]
    x1, y1, u1, v1, p1 = Xa[i1], Ya[i1], Ua[i1], Va[i1], Pa[i1]
    x2, y2, u2, v2, p2 = Xa[i2], Ya[i2], Ua[i2], Va[i2], Pa[i2]
    x3, y3, u3, v3, p3 = Xa[i3], Ya[i3], Ua[i3], Va[i3], Pa[i3]
    w1 = VOLa[i1] if k > 1 else 0.0
    w2 = VOLa[i2] if k > 2 else 0.0
    w3 = VOLa[i3] if k > 3 else 0.0
    xs = Xa[ja:jb]
    ys = Ya[ja:jb]
    us = Ua[ja:jb]
    vs = Va[ja:jb]
    ps = Pa[ja:jb]
    ws = VOLa[ja:jb]
    a00 = a01 = a02 = q0 = a10 = a11 = a12 = q1 = 0.0
    a20 = a21 = a22 = q2 = a30 = a31 = a32 = q3 = 0.0
    cnt = 0
    for t in range(jb - ja):
        j = ja + t
        xj, yj, uj, vj, pj, wj = xs[t], ys[t], us[t], vs[t], ps[t], ws[t]
        s, fx, fy, p, c = _pair_terms(x0, y0, u0, v0, p0, xj, yj, uj, vj, pj, j > i0,
                                      r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
        a00 += s * wj
        a01 += fx * wj
        a02 += fy * wj
        q0 += p * wj
        cnt += c
        sj, fxj, fyj = s * w0, fx * w0, fy * w0
        s, fx, fy, p, c = _pair_terms(x1, y1, u1, v1, p1, xj, yj, uj, vj, pj, (k > 1) & (j > i1),
                                      r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
        a10 += s * wj
        a11 += fx * wj
        a12 += fy * wj
        q1 += p * wj
        cnt += c
        sj += s * w1
        fxj += fx * w1
        fyj += fy * w1
        s, fx, fy, p, c = _pair_terms(x2, y2, u2, v2, p2, xj, yj, uj, vj, pj, (k > 2) & (j > i2),
                                      r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
        a20 += s * wj
        a21 += fx * wj
        a22 += fy * wj
        q2 += p * wj
        cnt += c
        sj += s * w2
        fxj += fx * w2
        fyj += fy * w2
        s, fx, fy, p, c = _pair_terms(x3, y3, u3, v3, p3, xj, yj, uj, vj, pj, (k > 3) & (j > i3),
                                      r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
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


@nb.njit(cache=True, parallel=True, fastmath=_FAST)
def _accumulate_runs(F, n, nbr_start, nbr, pc, gbounds, goffsets, run_start, runs, has_ghosts,
                     bufc, power_chunk):
    """Chunk c (groups gbounds[c] .. gbounds[c + 1]) owns the columns goffsets[c] ..
    goffsets[c + 1] of bufc (rows: u_ij.gradW V, force x V, force y V), one per particle from
    its first one on; power_chunk[c] = (P_nu, P_wall). Returns the directed interactions within
    2h, counted as rhs.gather_rhs counts them."""
    h, sigma_h4 = pc.h, pc.sigma_h4
    kvisc, eta2, morris = pc.kvisc, pc.eta2, pc.viscous_term == VISC_MORRIS
    Xa = F[X]     # one view per statement (see sphcli.solver.integrator)
    Ya = F[Y]
    Ua = F[U]
    Va = F[V]
    Pa = F[P]
    VOLa = F[VOL]
    r2_support = SUPPORT_Q2 * h * h
    inv_h = 1.0 / h
    pairs = 0
    for c in nb.prange(gbounds.size - 1):
        lo, o, o_end = gbounds[c] * GROUP, goffsets[c], goffsets[c + 1]
        A0 = bufc[0, o:o_end]
        A1 = bufc[1, o:o_end]
        A2 = bufc[2, o:o_end]
        A0[:] = 0.0
        A1[:] = 0.0
        A2[:] = 0.0
        acc_i = np.zeros((GROUP, 4))
        npair = 0
        power = 0.0
        wall = 0.0
        for g in range(gbounds[c], gbounds[c + 1]):
            i0 = g * GROUP
            k = min(GROUP, n - i0)
            acc_i[:] = 0.0
            for r in range(run_start[g], run_start[g + 1]):
                ja, jb = runs[r, 0], runs[r, 1]
                npair += 2 * _group_against_run(
                    Xa, Ya, Ua, Va, Pa, VOLa, i0, k, ja, jb, A0[ja - lo:jb - lo],
                    A1[ja - lo:jb - lo], A2[ja - lo:jb - lo], acc_i, r2_support, inv_h,
                    sigma_h4, kvisc, eta2, morris)
            for q in range(k):
                i = i0 + q
                voli = VOLa[i]
                A0[i - lo] += acc_i[q, 0]
                A1[i - lo] += acc_i[q, 1]
                A2[i - lo] += acc_i[q, 2]
                power += voli * acc_i[q, 3]
                if has_ghosts[g] == 0:
                    continue
                xi, yi, ui, vi, pi_ = Xa[i], Ya[i], Ua[i], Va[i], Pa[i]
                for kk in range(nbr_start[i], nbr_start[i + 1]):
                    j = nbr[kk]
                    rx = xi - Xa[j]
                    ry = yi - Ya[j]
                    r2 = rx * rx + ry * ry
                    if j < n or r2 >= r2_support:
                        continue
                    # a ghost pair (rhs._accumulate_pairs_once): particle i's sums, its viscous
                    # power alone, and the wall's work (method.md §9.2)
                    npair += 1
                    f = wc2_grad_factor(r2, inv_h, sigma_h4)
                    gx = f * rx
                    gy = f * ry
                    uij = ui - Ua[j]
                    vij = vi - Va[j]
                    wx, wy, _ = _viscous(f, rx, ry, r2, uij, vij, gx, gy, eta2, morris)
                    ps = pi_ + Pa[j]
                    vj = VOLa[j]
                    A0[i - lo] += (uij * gx + vij * gy) * vj
                    A1[i - lo] += (kvisc * wx - ps * gx) * vj
                    A2[i - lo] += (kvisc * wy - ps * gy) * vj
                    power += voli * vj * (ui * wx + vi * wy)
                    wall -= voli * (Pa[j] * (ui * gx + vi * gy) + pi_ * (Ua[j] * gx + Va[j] * gy)) * vj
        power_chunk[c, 0] = kvisc * power
        power_chunk[c, 1] = wall
        pairs += npair
    return pairs


@nb.njit(cache=True, parallel=True)
def _finish_runs(F, n, pc, gbounds, goffsets, bufc, drho, du, dv):
    """Sum the chunks' columns per particle and form the derivatives (rhs._finish_symmetric)."""
    g = pc.g
    RHOa = F[RHO]
    nchunk = gbounds.size - 1
    for i in nb.prange(n):
        s0 = s1 = s2 = 0.0
        for c in range(nchunk):
            k = slice_row(gbounds[c] * GROUP, goffsets[c], goffsets[c + 1], i)
            if k >= 0:
                s0 += bufc[0, k]
                s1 += bufc[1, k]
                s2 += bufc[2, k]
        inv_rho = 1.0 / RHOa[i]
        drho[i] = RHOa[i] * s0
        du[i] = s1 * inv_rho
        dv[i] = s2 * inv_rho - g


@nb.njit(cache=True, inline="always")
def _continuity_against_run(Xa, Ya, Ua, Va, VOLa, i0, k, ja, jb, B0, acc_i, r2_support, inv_h,
                            sigma_h4):
    """The continuity sums alone (u_ij.gradW V) of `_group_against_run`: the kick-drift-kick
    midpoint's pass (sphcli.solver.continuity), particle i's into acc_i[:, 0], the partners'
    into B0."""
    i1, i2, i3 = i0 + min(1, k - 1), i0 + min(2, k - 1), i0 + min(3, k - 1)
    x0, y0, u0, v0, w0 = Xa[i0], Ya[i0], Ua[i0], Va[i0], VOLa[i0]
    x1, y1, u1, v1 = Xa[i1], Ya[i1], Ua[i1], Va[i1]
    x2, y2, u2, v2 = Xa[i2], Ya[i2], Ua[i2], Va[i2]
    x3, y3, u3, v3 = Xa[i3], Ya[i3], Ua[i3], Va[i3]
    w1 = VOLa[i1] if k > 1 else 0.0
    w2 = VOLa[i2] if k > 2 else 0.0
    w3 = VOLa[i3] if k > 3 else 0.0
    xs = Xa[ja:jb]
    ys = Ya[ja:jb]
    us = Ua[ja:jb]
    vs = Va[ja:jb]
    ws = VOLa[ja:jb]
    a0 = a1 = a2 = a3 = 0.0
    for t in range(jb - ja):
        j = ja + t
        xj, yj, uj, vj, wj = xs[t], ys[t], us[t], vs[t], ws[t]
        s0 = _continuity_term(x0, y0, u0, v0, xj, yj, uj, vj, j > i0, r2_support, inv_h,
                              sigma_h4)
        s1 = _continuity_term(x1, y1, u1, v1, xj, yj, uj, vj, (k > 1) & (j > i1), r2_support,
                              inv_h, sigma_h4)
        s2 = _continuity_term(x2, y2, u2, v2, xj, yj, uj, vj, (k > 2) & (j > i2), r2_support,
                              inv_h, sigma_h4)
        s3 = _continuity_term(x3, y3, u3, v3, xj, yj, uj, vj, (k > 3) & (j > i3), r2_support,
                              inv_h, sigma_h4)
        a0 += s0 * wj
        a1 += s1 * wj
        a2 += s2 * wj
        a3 += s3 * wj
        B0[t] += s0 * w0 + s1 * w1 + s2 * w2 + s3 * w3
    acc_i[0, 0] += a0
    acc_i[1, 0] += a1
    acc_i[2, 0] += a2
    acc_i[3, 0] += a3


@nb.njit(cache=True, inline="always")
def _continuity_term(xi, yi, ui, vi, xj, yj, uj, vj, ok, r2_support, inv_h, sigma_h4):
    """u_ij . grad_i W_ij, 0 beyond 2h or where not ok (method.md §5.1)."""
    rx = xi - xj
    ry = yi - yj
    r2 = rx * rx + ry * ry
    f = wc2_grad_factor(r2, inv_h, sigma_h4)
    f = f if ok & (r2 < r2_support) else 0.0
    return (ui - uj) * (f * rx) + (vi - vj) * (f * ry)


@nb.njit(cache=True, parallel=True, fastmath=_FAST)
def _accumulate_runs_continuity(F, n, nbr_start, nbr, pc, gbounds, goffsets, run_start, runs,
                                has_ghosts, bufc):
    """bufc row 0: sum_j u_ij.gradW V_j of each particle, chunk by chunk as in
    `_accumulate_runs` (fluid pairs over the runs, ghost pairs from the Verlet list)."""
    h, sigma_h4 = pc.h, pc.sigma_h4
    Xa = F[X]     # one view per statement (see sphcli.solver.integrator)
    Ya = F[Y]
    Ua = F[U]
    Va = F[V]
    VOLa = F[VOL]
    r2_support = SUPPORT_Q2 * h * h
    inv_h = 1.0 / h
    for c in nb.prange(gbounds.size - 1):
        lo, o, o_end = gbounds[c] * GROUP, goffsets[c], goffsets[c + 1]
        A0 = bufc[0, o:o_end]
        A0[:] = 0.0
        acc_i = np.zeros((GROUP, 4))
        for g in range(gbounds[c], gbounds[c + 1]):
            i0 = g * GROUP
            k = min(GROUP, n - i0)
            acc_i[:] = 0.0
            for r in range(run_start[g], run_start[g + 1]):
                ja, jb = runs[r, 0], runs[r, 1]
                _continuity_against_run(Xa, Ya, Ua, Va, VOLa, i0, k, ja, jb,
                                        A0[ja - lo:jb - lo], acc_i, r2_support, inv_h, sigma_h4)
            for q in range(k):
                i = i0 + q
                A0[i - lo] += acc_i[q, 0]
                if has_ghosts[g] == 0:
                    continue
                xi, yi, ui, vi = Xa[i], Ya[i], Ua[i], Va[i]
                for kk in range(nbr_start[i], nbr_start[i + 1]):
                    j = nbr[kk]
                    if j >= n:
                        A0[i - lo] += _continuity_term(xi, yi, ui, vi, Xa[j], Ya[j], Ua[j],
                                                       Va[j], True, r2_support, inv_h,
                                                       sigma_h4) * VOLa[j]


@nb.njit(cache=True, parallel=True)
def _finish_runs_continuity(F, n, gbounds, goffsets, bufc, drho):
    """drho_i = rho_i sum_j u_ij.gradW V_j from the chunks' row 0."""
    RHOa = F[RHO]
    nchunk = gbounds.size - 1
    for i in nb.prange(n):
        s0 = 0.0
        for c in range(nchunk):
            k = slice_row(gbounds[c] * GROUP, goffsets[c], goffsets[c + 1], i)
            if k >= 0:
                s0 += bufc[0, k]
        drho[i] = RHOa[i] * s0


# Compiled inside `tail_folded` (every signature: the option is per process), and by a child
# process into numba's cache, so that every process runs the same (cached) copy: the copy a
# process compiles itself sums in another order (sphcli.solver.cached_compile).
compile_in_child(_accumulate_runs, tail_folded)
compile_in_child(_accumulate_runs_continuity, tail_folded)


def runs_rhs(F, n, nbr_start, nbr, pc, drho, du, dv, gbounds, goffsets, run_start, runs,
             has_ghosts, bufc, power_chunk):
    """Fill drho, du, dv for the n fluid particles; return (directed interactions within 2h,
    P_nu, P_wall, P_diff = 0), as rhs.symmetric_rhs."""
    pairs = _accumulate_runs(F, n, nbr_start, nbr, pc, gbounds, goffsets, run_start, runs,
                             has_ghosts, bufc, power_chunk)
    _finish_runs(F, n, pc, gbounds, goffsets, bufc, drho, du, dv)
    return pairs, float(power_chunk[:, 0].sum()), float(power_chunk[:, 1].sum()), 0.0


def runs_continuity(F, n, nbr_start, nbr, pc, drho, gbounds, goffsets, run_start, runs,
                    has_ghosts, bufc):
    """Fill drho alone (the kick-drift-kick midpoint, method.md §5.3) over the runs; return
    P_diff = 0 (no density diffusion here), as continuity.symmetric_continuity."""
    _accumulate_runs_continuity(F, n, nbr_start, nbr, pc, gbounds, goffsets, run_start, runs,
                                has_ghosts, bufc)
    _finish_runs_continuity(F, n, gbounds, goffsets, bufc, drho)
    return 0.0
