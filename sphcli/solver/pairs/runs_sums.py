"""The renormalisation sums (sphcli.solver.pair_sums, columns 0-4: the density gradients of the
Antuono diffusion and the gradient-correction matrices) over the fast traversal's runs
(sphcli.solver.pairs.runs, docs/method.md §5.5): each fluid pair once, a group of GROUP
consecutive particles against each run of candidates, vectorised; ghost pairs from the Verlet
list. A pair's terms are `pair_sums.renormalisation_terms`, the same seen from either side
(B_i's and the density difference's terms are even in r_ij), so the partner j adds them times
V_i. The sums equal `pair_sums.gather_sums` to round-off (tests/test_pair_equivalence.py).

One compiled pass per kernel form (Wendland C2 and the Gaussian form written out, any other
kernel by its id), compiled by a child process into numba's cache as the traversal is.
"""
import numba as nb
import numpy as np

from ..cached_compile import compile_in_child
from ..fields import SUPPORT_Q2, rows_to_read
from ..kernel_gradient import kernel_gradient
from ..neighbours import slice_row
from ..pair_sums import RENORMALISATION, renormalisation_terms
from .runs import FASTMATH, WRITTEN_OUT, add_to_row, tail_folded
from .runs_build import GROUP, group_span


@nb.njit(cache=True, inline="always")
def _member_sums(s0, s1, s2, s3, s4, kid, xi, yi, rhoi, vi, xj, yj, rhoj, vj, ok, r2_support,
                 inv_h, sigma_h4):
    """One member (x_i, rho_i, V_i) against candidate j: its five sums with the pair's terms
    times V_j added, and the pair's terms times V_i (the partner's)."""
    rx = xi - xj
    ry = yi - yj
    r2 = rx * rx + ry * ry
    f = kernel_gradient(kid, r2, inv_h, sigma_h4)
    f = f if ok & (r2 < r2_support) else 0.0
    t0, t1, t2, t3, t4 = renormalisation_terms(f, rx, ry, rhoj - rhoi)
    return (s0 + t0 * vj, s1 + t1 * vj, s2 + t2 * vj, s3 + t3 * vj, s4 + t4 * vj,
            t0 * vi, t1 * vi, t2 * vi, t3 * vi, t4 * vi)


@nb.njit(cache=True, inline="always")
def _group_sums_against_run(kid, Xa, Ya, RHOa, VOLa, i0, k, ja, jb, B0, B1, B2, B3, B4, acc,
                            r2_support, inv_h, sigma_h4):
    """The up to GROUP particles i0 .. i0+k-1 against the candidates [ja, jb): their sums added
    to acc (GROUP x 5), the partners' to B0-B4 (the chunk's rows from ja on)."""
    q1, q2, q3 = i0 + min(1, k - 1), i0 + min(2, k - 1), i0 + min(3, k - 1)
    x0, y0, r0, v0 = Xa[i0], Ya[i0], RHOa[i0], VOLa[i0]
    x1, y1, r1, v1 = Xa[q1], Ya[q1], RHOa[q1], VOLa[q1] if k > 1 else 0.0
    x2, y2, r2_, v2 = Xa[q2], Ya[q2], RHOa[q2], VOLa[q2] if k > 2 else 0.0
    x3, y3, r3, v3 = Xa[q3], Ya[q3], RHOa[q3], VOLa[q3] if k > 3 else 0.0
    xs, ys, rs, ws = Xa[ja:jb], Ya[ja:jb], RHOa[ja:jb], VOLa[ja:jb]
    a00 = a01 = a02 = a03 = a04 = a10 = a11 = a12 = a13 = a14 = 0.0
    a20 = a21 = a22 = a23 = a24 = a30 = a31 = a32 = a33 = a34 = 0.0
    for t in range(jb - ja):
        j = ja + t
        xj, yj, rj, wj = xs[t], ys[t], rs[t], ws[t]
        a00, a01, a02, a03, a04, p00, p01, p02, p03, p04 = _member_sums(
            a00, a01, a02, a03, a04, kid, x0, y0, r0, v0, xj, yj, rj, wj, j > i0, r2_support,
            inv_h, sigma_h4)
        a10, a11, a12, a13, a14, p10, p11, p12, p13, p14 = _member_sums(
            a10, a11, a12, a13, a14, kid, x1, y1, r1, v1, xj, yj, rj, wj,
            (k > 1) & (j > i0 + 1), r2_support, inv_h, sigma_h4)
        a20, a21, a22, a23, a24, p20, p21, p22, p23, p24 = _member_sums(
            a20, a21, a22, a23, a24, kid, x2, y2, r2_, v2, xj, yj, rj, wj,
            (k > 2) & (j > i0 + 2), r2_support, inv_h, sigma_h4)
        a30, a31, a32, a33, a34, p30, p31, p32, p33, p34 = _member_sums(
            a30, a31, a32, a33, a34, kid, x3, y3, r3, v3, xj, yj, rj, wj,
            (k > 3) & (j > i0 + 3), r2_support, inv_h, sigma_h4)
        B0[t] += p00 + p10 + p20 + p30
        B1[t] += p01 + p11 + p21 + p31
        B2[t] += p02 + p12 + p22 + p32
        B3[t] += p03 + p13 + p23 + p33
        B4[t] += p04 + p14 + p24 + p34
    add_to_row(acc, 0, a00, a01, a02, a03, a04, True)
    add_to_row(acc, 1, a10, a11, a12, a13, a14, True)
    add_to_row(acc, 2, a20, a21, a22, a23, a24, True)
    add_to_row(acc, 3, a30, a31, a32, a33, a34, True)


def _runs_sums_source(kernel):
    """The pass of one kernel form, as a Python function for numba (`kernel` folded in; -1:
    the kernel's id read at run time)."""
    def runs_sums(F, n, nbr_start, nbr, kid_run, h, sigma_h4, gbounds, goffsets, run_start,
                  runs, has_ghosts, buf, S):
        # chunk c's columns goffsets[c] .. goffsets[c + 1] of buf (5 rows), one per particle
        # from its first one on, as the traversal's bufc; then summed per particle into S
        kid = kernel if kernel >= 0 else kid_run
        Xa, Ya, _, _, _, RHOa, VOLa = rows_to_read(F)
        r2_support = SUPPORT_Q2 * h * h
        inv_h = 1.0 / h
        nchunk = gbounds.size - 1
        for c in nb.prange(nchunk):
            lo, o, o_end = gbounds[c] * GROUP, goffsets[c], goffsets[c + 1]
            buf[:, o:o_end] = 0.0
            B0, B1, B2 = buf[0, o:o_end], buf[1, o:o_end], buf[2, o:o_end]
            B3, B4 = buf[3, o:o_end], buf[4, o:o_end]
            acc = np.zeros((GROUP, RENORMALISATION))
            for g in range(gbounds[c], gbounds[c + 1]):
                i0, k = group_span(g, n)
                acc[:] = 0.0
                for r in range(run_start[g], run_start[g + 1]):
                    ja, jb = runs[r, 0] - lo, runs[r, 1] - lo
                    _group_sums_against_run(kid, Xa, Ya, RHOa, VOLa, i0, k, runs[r, 0],
                                            runs[r, 1], B0[ja:jb], B1[ja:jb], B2[ja:jb],
                                            B3[ja:jb], B4[ja:jb], acc, r2_support, inv_h,
                                            sigma_h4)
                for q in range(k):
                    i = i0 + q
                    s0, s1, s2, s3, s4 = acc[q, 0], acc[q, 1], acc[q, 2], acc[q, 3], acc[q, 4]
                    if has_ghosts[g] != 0:
                        for kk in range(nbr_start[i], nbr_start[i + 1]):
                            j = nbr[kk]
                            if j >= n:
                                s0, s1, s2, s3, s4, _, _, _, _, _ = _member_sums(
                                    s0, s1, s2, s3, s4, kid, Xa[i], Ya[i], RHOa[i], 0.0,
                                    Xa[j], Ya[j], RHOa[j], VOLa[j], True, r2_support, inv_h,
                                    sigma_h4)
                    B0[i - lo] += s0
                    B1[i - lo] += s1
                    B2[i - lo] += s2
                    B3[i - lo] += s3
                    B4[i - lo] += s4
        for i in nb.prange(n):
            t0 = t1 = t2 = t3 = t4 = 0.0
            for c in range(nchunk):
                k = slice_row(gbounds[c] * GROUP, goffsets[c], goffsets[c + 1], i)
                if k >= 0:
                    t0 += buf[0, k]
                    t1 += buf[1, k]
                    t2 += buf[2, k]
                    t3 += buf[3, k]
                    t4 += buf[4, k]
            S[0, i], S[1, i], S[2, i], S[3, i], S[4, i] = t0, t1, t2, t3, t4
    return runs_sums


_COMPILED = {}


def _compiled(name: str):
    """The pass of the kernel form `name` (wc2 | gaussian | anykernel), compiled once per
    process, by a child into numba's cache (sphcli.solver.cached_compile), with the folded
    loop tail of the traversal (`runs.tail_folded`)."""
    if name not in _COMPILED:
        py = _runs_sums_source(WRITTEN_OUT.get(name, -1))
        py.__name__ = py.__qualname__ = f"sums_{name}"
        compiled = nb.njit(cache=True, parallel=True, fastmath=FASTMATH)(py)
        _COMPILED[name] = compile_in_child(compiled, tail_folded)
    return _COMPILED[name]


def __getattr__(key: str):
    """A kernel form's compiled pass by its name (how the compiling child finds it)."""
    stage, _, name = key.partition("_")
    if stage == "sums" and name:
        return _compiled(name)
    raise AttributeError(key)


def runs_sums(form, F, n, nbr_start, nbr, kid, h, sigma_h4, gbounds, goffsets, run_start, runs,
              has_ghosts, buf, S):
    """The renormalisation sums of the n fluid particles into S (5, n) over the runs; `form`
    the traversal's kernel part (sphcli.solver.pairs.runs.variant_name); buf (5, goffsets[-1])."""
    _compiled(form)(F, n, nbr_start, nbr, kid, h, sigma_h4, gbounds, goffsets, run_start, runs,
                    has_ghosts, buf, S)
