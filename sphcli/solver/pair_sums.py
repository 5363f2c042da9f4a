"""The renormalisation sums, one pair pass for the density gradients (docs/method.md §5.2), the
gradient-correction matrices (§5.6) and the shifting (§5.4), made from a full neighbour list
(`gather_sums`) or, each pair once, from the half list (`symmetric_sums`: chunk c owns its
slice of buf, rows as in sphcli.solver.neighbours). S is (columns, n):

  0-2    B_i = sum_j r_ji (x) grad_i W_ij V_j  (xx, xy, yy; Randles & Libersky 1996)
  3-4    sum_j (rho_j - rho_i) grad_i W_ij V_j
  and with the shifting's columns (SHIFT of them; Sun et al. 2017, Lind et al. 2012):
  5-6    sum_j grad_i W_ij V_j
  7-8    sum_j [1 + R (W_ij / W(dx))^n] grad_i W_ij V_j
  9-12   sum_j (phi_j - phi_i) grad_i W_ij V_j for phi = u (9-10), v (11-12)
"""
import numba as nb

from ..kernels import w_q
from .fields import SUPPORT_Q2, rows_to_read
from .kernel_gradient import kernel_gradient
from .neighbours import chunk_row

RENORMALISATION, SHIFT = 5, 13    # the number of columns of each use


@nb.njit(cache=True, inline="always")
def renormalisation_terms(f, rx, ry, drho):
    """Columns 0-4 of one pair per V_j, seen from i or from j alike: r_ji (x) grad_i W_ij (xx,
    xy, yy) and (rho_j - rho_i) grad_i W_ij, with grad_i W_ij = f r_ij, drho = rho_j - rho_i."""
    fdr = drho * f
    return -f * rx * rx, -f * rx * ry, -f * ry * ry, fdr * rx, fdr * ry


@nb.njit(cache=True, inline="always")
def _terms(Xa, Ya, Ua, Va, RHOa, i, j, kid, r2_support, inv_h, sigma_h4, w_dx, R, npow, shift):
    """(inside 2h, the pair's terms per V_j seen from i), the shifting's columns only with
    `shift` (else zeros)."""
    rx = Xa[i] - Xa[j]
    ry = Ya[i] - Ya[j]
    r2 = rx * rx + ry * ry
    if r2 >= r2_support:
        return False, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    f = kernel_gradient(kid, r2, inv_h, sigma_h4)
    t0, t1, t2, t3, t4 = renormalisation_terms(f, rx, ry, RHOa[j] - RHOa[i])
    if not shift:
        return True, (t0, t1, t2, t3, t4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    gx = f * rx
    gy = f * ry
    wgt = 1.0 + R * (w_q(kid, (r2 ** 0.5) * inv_h) / w_dx) ** npow
    du = Ua[j] - Ua[i]
    dv = Va[j] - Va[i]
    return True, (t0, t1, t2, t3, t4, gx, gy, wgt * gx, wgt * gy, du * gx, du * gy, dv * gx,
                  dv * gy)


@nb.njit(cache=True, inline="always")
def _add(buf, row, t, v, shift, from_j):
    """buf[row] += t v, the pair's terms seen from j if `from_j` (the two gradient sums,
    columns 5-8, change sign; B and the differences' terms do not)."""
    for col in range(RENORMALISATION):
        buf[row, col] += t[col] * v
    if shift:
        sign = -1.0 if from_j else 1.0
        for col in range(RENORMALISATION, 9):
            buf[row, col] += sign * t[col] * v
        for col in range(9, SHIFT):
            buf[row, col] += t[col] * v


@nb.njit(cache=True, parallel=True)
def gather_sums(F, n, nbr_start, nbr, kid, h, sigma_h4, w_dx, R, npow, columns, S):
    """S[:columns, i] for the n fluid particles from a full neighbour list."""
    Xa, Ya, Ua, Va, _, RHOa, VOLa = rows_to_read(F)
    r2_support, inv_h, shift = SUPPORT_Q2 * h * h, 1.0 / h, columns > RENORMALISATION
    rows = S.T                          # particle i's sums as row i
    for i in nb.prange(n):
        rows[i, :columns] = 0.0
        for kk in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr[kk]
            inside, t = _terms(Xa, Ya, Ua, Va, RHOa, i, j, kid, r2_support, inv_h, sigma_h4,
                               w_dx, R, npow, shift)
            if inside:
                _add(rows, i, t, VOLa[j], shift, False)


@nb.njit(cache=True, parallel=True)
def symmetric_sums(F, n, nbr_start, nbr, kid, h, sigma_h4, w_dx, R, npow, columns, bounds,
                   offsets, buf, S):
    """The same from the half list, each pair once; buf needs `columns` columns and as many
    rows as the chunk slices (offsets[-1])."""
    Xa, Ya, Ua, Va, _, RHOa, VOLa = rows_to_read(F)
    r2_support, inv_h, shift = SUPPORT_Q2 * h * h, 1.0 / h, columns > RENORMALISATION
    nchunk = bounds.size - 1
    for c in nb.prange(nchunk):
        lo, o = bounds[c], offsets[c]
        buf[o:offsets[c + 1], :columns] = 0.0
        for i in range(lo, bounds[c + 1]):
            for kk in range(nbr_start[i], nbr_start[i + 1]):
                j = nbr[kk]
                inside, t = _terms(Xa, Ya, Ua, Va, RHOa, i, j, kid, r2_support, inv_h,
                                   sigma_h4, w_dx, R, npow, shift)
                if inside:
                    _add(buf, o + i - lo, t, VOLa[j], shift, False)
                    if j < n:
                        _add(buf, o + j - lo, t, VOLa[i], shift, True)
    for i in nb.prange(n):
        for col in range(columns):
            S[col, i] = 0.0
        for c in range(nchunk):
            k = chunk_row(bounds, offsets, c, i)
            if k >= 0:
                for col in range(columns):
                    S[col, i] += buf[k, col]
