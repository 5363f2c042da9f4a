"""The continuity equation alone, from the half list (docs/method.md §5.3: the midpoint of the
kick-drift-kick step needs only drho/dt):

    drho_i/dt = rho_i sum_j u_ij . grad_i W_ij V_j - delta h c0 sum_j psi_ij . grad_i W_ij V_j

the same sums, in the same order and with the same expressions, as the full symmetric loop
(sphcli.solver.rhs._accumulate_pairs_once), so that drho is the same bit for bit
(tests/test_pair_loops.py), at 0.6-0.7 of its cost: no pressure, viscous or power terms.
"""
import numba as nb
import numpy as np

from ..kernels import WENDLAND_C2, grad_factor
from .constants import DIFF_ANTUONO
from .rhs import P, RHO, SUPPORT_Q2, U, V, VOL, X, Y, chunk_row
from .rhs_vectorised import wc2_grad_factor


@nb.njit(cache=True, inline="always")
def _wc2_continuity_of(i, n, xi, yi, ui, vi, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va, VOLa,
                       r2_support, inv_h, sigma_h4, T, buf, ii):
    """Particle i's pairs, Wendland C2 without diffusion, in three passes as
    rhs_vectorised.pairs_of_vectorised: gather r_ij (compacted to the support), grad W
    (vectorised), then u_ij . grad W, the sum and the scatter. Gathering u_ij too (as the full
    loop does) measured 5 % slower (same-process A/B, H/dx 100 and dx/h 0.222)."""
    k0 = nbr_start[i]
    m = nbr_start[i + 1] - k0
    J = T.view(np.int64)
    w = 0
    for t in range(m):
        j = nbr[k0 + t]
        rx = xi - Xa[j]
        ry = yi - Ya[j]
        T[0, w] = rx
        T[1, w] = ry
        J[5, w] = j
        w += 1 if rx * rx + ry * ry < r2_support else 0
    for t in range(w):
        rx = T[0, t]
        ry = T[1, t]
        r2 = rx * rx + ry * ry
        f = wc2_grad_factor(r2, inv_h, sigma_h4)
        T[0, t] = f * rx                          # grad_i W_ij
        T[1, t] = f * ry
    s0 = 0.0
    for t in range(w):
        j = J[5, t]
        s = (ui - Ua[j]) * T[0, t] + (vi - Va[j]) * T[1, t]    # u_ij . grad_i W_ij
        s0 += s * VOLa[j]
        if j < n:
            buf[o + j - lo, 0] += s * voli
    buf[ii, 0] += s0


@nb.njit(cache=True, parallel=True, fastmath=False)
def _accumulate_continuity(F, n, nbr_start, nbr, pc, GR, bounds, offsets, buf, scratch):
    """buf column 0: sum u_ij.gradW V; column 3 (delta > 0): the diffusion sum; chunk c owns
    buf[offsets[c]:offsets[c + 1]] as in the full loop. Wendland C2 without diffusion (the
    default) takes the compacted three-pass form (`_wc2_continuity_of`), every other setting
    the scalar loop below."""
    kid, h, sigma_h4 = pc.kid, pc.h, pc.sigma_h4
    delta, diffusion = pc.delta, pc.diffusion
    Xa = F[X]     # one view per statement (see sphcli.solver.integrator)
    Ya = F[Y]
    Ua = F[U]
    Va = F[V]
    RHOa = F[RHO]
    VOLa = F[VOL]
    r2_support = SUPPORT_Q2 * h * h
    inv_h = 1.0 / h
    vectorised = pc.vectorise and kid == WENDLAND_C2 and delta == 0.0
    for c in nb.prange(bounds.size - 1):
        lo, o = bounds[c], offsets[c]
        buf[o:offsets[c + 1], 0] = 0.0
        if delta > 0.0:
            buf[o:offsets[c + 1], 3] = 0.0
        T = scratch[c]
        for i in range(lo, bounds[c + 1]):
            xi, yi, ui, vi, rhoi, voli = Xa[i], Ya[i], Ua[i], Va[i], RHOa[i], VOLa[i]
            if vectorised:
                _wc2_continuity_of(i, n, xi, yi, ui, vi, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua,
                                   Va, VOLa, r2_support, inv_h, sigma_h4, T, buf, o + i - lo)
                continue
            s0 = s3 = 0.0
            for kk in range(nbr_start[i], nbr_start[i + 1]):
                j = nbr[kk]
                rx = xi - Xa[j]
                ry = yi - Ya[j]
                r2 = rx * rx + ry * ry
                if r2 >= r2_support:
                    continue
                f = sigma_h4 * grad_factor(kid, (r2 ** 0.5) * inv_h)
                s = (ui - Ua[j]) * (f * rx) + (vi - Va[j]) * (f * ry)   # u_ij . grad_i W_ij
                vj = VOLa[j]
                s0 += s * vj
                if delta > 0.0:
                    d = 2.0 * (RHOa[j] - rhoi)    # Molteni & Colagrossi 2009 (rhs.py)
                    if diffusion == DIFF_ANTUONO:
                        d += (GR[0, i] + GR[0, j]) * rx + (GR[1, i] + GR[1, j]) * ry
                    d *= f
                    s3 += d * vj
                if j < n:
                    jj = o + j - lo
                    buf[jj, 0] += s * voli
                    if delta > 0.0:
                        buf[jj, 3] -= d * voli
            ii = o + i - lo
            buf[ii, 0] += s0
            if delta > 0.0:
                buf[ii, 3] += s3


@nb.njit(cache=True, parallel=True)
def _finish_continuity(F, n, pc, bounds, offsets, buf, drho):
    """Sum the chunks' slices per particle into drho; return the power of the density
    diffusion, sum_i m_i p_i/rho_i^2 (drho_i/dt)_diff (docs/method.md §9.2), as the full loop."""
    h, c0, delta = pc.h, pc.c0, pc.delta
    RHOa = F[RHO]
    Pa = F[P]
    VOLa = F[VOL]
    nchunk = bounds.size - 1
    p_diff = 0.0
    for i in nb.prange(n):
        s0 = s3 = 0.0
        for c in range(nchunk):
            k = chunk_row(bounds, offsets, c, i)
            if k >= 0:
                s0 += buf[k, 0]
                if delta > 0.0:
                    s3 += buf[k, 3]
        drho[i] = RHOa[i] * s0 - delta * h * c0 * s3
        if delta > 0.0:
            p_diff -= VOLa[i] * Pa[i] * (1.0 / RHOa[i]) * delta * h * c0 * s3
    return p_diff


@nb.njit(cache=True)
def symmetric_continuity(F, n, nbr_start, nbr, pc, GR, drho, bounds, offsets, buf, scratch):
    """Fill drho for the n fluid particles from the half list; return P_diff. scratch: as for
    sphcli.solver.rhs.symmetric_rhs."""
    _accumulate_continuity(F, n, nbr_start, nbr, pc, GR, bounds, offsets, buf, scratch)
    return _finish_continuity(F, n, pc, bounds, offsets, buf, drho)
