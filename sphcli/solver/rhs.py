"""Right-hand side of the weakly-compressible SPH equations (docs/method.md §5).

    continuity  drho_i/dt = -rho_i sum_j (u_j - u_i) . grad_i W_ij V_j
    momentum    du_i/dt   = -(1/rho_i) sum_j (p_i + p_j) grad_i W_ij V_j + g
                            + K nu (rho0/rho_i) sum_j pi_ij grad_i W_ij V_j      (Monaghan, K = 8)
                pi_ij     = (u_ij . r_ij) / (|r_ij|^2 + eta^2),  eta^2 = 0.01 h^2 by default
Sums run over fluid and ghost neighbours (INSEAN forms, PySPH MomentumEquationDeltaSPH /
LaminarViscosityDeltaSPH).

Particle fields are the rows of one array F (FIELDS below), fluid in [0, n), ghosts after.
Two pair loops give the same sums to round-off:
  * `gather_rhs`: each particle sums over all its neighbours (full list): the straightforward
    reference;
  * `symmetric_rhs`: each pair once, applied to both particles (half list, Newton's third law),
    race-free and deterministic: thread chunk c writes only its own slice of a buffer.
Both return, with the pair count, the powers of the energy budget (docs/method.md §9.2): viscous
P_nu = sum_i m_i u_i . a_visc,i, wall P_wall (ghost pairs' pressure and compression work) and
density diffusion P_diff.
"""
from typing import NamedTuple

import numba as nb

from ..kernels import grad_factor
from .constants import DIFF_ANTUONO, VISC_MORRIS
from .rhs_vectorised import pairs_of_vectorised, vectorised_pair_loop

K_MONAGHAN = 8.0  # 2 (d + 2), d = 2 (docs/method.md §5.1)
FIELDS = ("x", "y", "u", "v", "rho", "p", "vol", "m")
X, Y, U, V, RHO, P, VOL, M = range(8)
# Pairs interact for q^2 < SUPPORT_Q2: just inside 2h, so that lattice pairs lying exactly on the
# support edge (r = 4 dx at dx/h = 0.5) are left out on every side alike; whether round-off put
# them in or out made the renormalised Gaussian, whose gradient does not vanish at q = 2, leave
# a 1e-3..6e-3 g row-to-row imbalance in the still tank (docs/method.md §6.3).
SUPPORT_Q2 = 4.0 * (1.0 - 1e-9)


class PairConstants(NamedTuple):
    """The scalars of the pair loops, by name (one typed argument instead of eleven positional
    ones, where a swap would pass silently); built once per run by `pair_constants`."""
    kid: int            # kernel id (sphcli.kernels)
    h: float
    sigma_h4: float     # grad_i W_ij = sigma_h4 G(q) r_ij
    c0: float
    g: float
    kvisc: float        # K nu rho0 (Monaghan, K = 8) or 2 nu rho0 (Morris); docs/method.md §5.1
    viscous_term: int   # VISC_MONAGHAN | VISC_MORRIS
    eta2: float         # viscous regularisation eta^2 (absolute)
    delta: float        # density diffusion coefficient (0: none), docs/method.md §5.2
    diffusion: int      # DIFF_MOLTENI | DIFF_ANTUONO
    vectorise: bool     # let the symmetric loop take its vectorised path where it has one


def pair_constants(c) -> PairConstants:
    """From a SolverConstants (sphcli.solver.constants)."""
    kvisc = (2.0 if c.viscous_term == VISC_MORRIS else K_MONAGHAN) * c.nu * c.rho0
    return PairConstants(kid=c.kid, h=c.h, sigma_h4=c.sigma_h4, c0=c.c0, g=c.g, kvisc=kvisc,
                         viscous_term=c.viscous_term, eta2=c.eta2, delta=c.delta,
                         diffusion=c.diffusion, vectorise=True)


@nb.njit(cache=True, parallel=True, fastmath=False)
def gather_rhs(F, n, nbr_start, nbr, pc, GR, drho, du, dv, power):
    """Fill drho, du, dv for the n fluid particles; return (pair count (r < 2h), P_nu, P_wall,
    P_diff), the powers of the energy budget (docs/method.md §9.2); pc: PairConstants; power is
    a (3, n) work array."""
    kid, h, sigma_h4, c0, g = pc.kid, pc.h, pc.sigma_h4, pc.c0, pc.g
    kvisc, viscous_term, eta2 = pc.kvisc, pc.viscous_term, pc.eta2
    delta, diffusion = pc.delta, pc.diffusion
    Xa = F[X]     # one view per statement (see sphcli.solver.integrator)
    Ya = F[Y]
    Ua = F[U]
    Va = F[V]
    Pa = F[P]
    RHOa = F[RHO]
    VOLa = F[VOL]
    Ma = F[M]
    r2_support = SUPPORT_Q2 * h * h
    inv_h = 1.0 / h
    pairs = 0
    for i in nb.prange(n):
        xi, yi, ui, vi, pi_, rhoi = Xa[i], Ya[i], Ua[i], Va[i], Pa[i], RHOa[i]
        cont = 0.0
        ax_p = 0.0
        ay_p = 0.0
        ax_v = 0.0
        ay_v = 0.0
        diff = 0.0
        wall = 0.0
        npair = 0
        for kk in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr[kk]
            rx = xi - Xa[j]
            ry = yi - Ya[j]
            r2 = rx * rx + ry * ry
            if r2 >= r2_support:
                continue
            npair += 1
            f = sigma_h4 * grad_factor(kid, (r2 ** 0.5) * inv_h) * VOLa[j]
            gx = f * rx       # grad_i W_ij V_j
            gy = f * ry
            uij = ui - Ua[j]
            vij = vi - Va[j]
            cont += uij * gx + vij * gy          # = -(u_j - u_i) . grad W V_j
            ps = pi_ + Pa[j]
            ax_p -= ps * gx
            ay_p -= ps * gy
            if viscous_term == VISC_MORRIS:
                w = f * r2 / (r2 + eta2)         # Morris et al. 1997: (r.grad W) u_ij/(r^2+eta^2)
                ax_v += w * uij
                ay_v += w * vij
            else:
                pij = (uij * rx + vij * ry) / (r2 + eta2)
                ax_v += pij * gx
                ay_v += pij * gy
            if delta > 0.0:
                d = 2.0 * (RHOa[j] - rhoi)       # Molteni & Colagrossi 2009: psi_ij . grad W V_j
                if diffusion == DIFF_ANTUONO:    # Antuono et al. 2010: minus (grad rho_i + _j).r_ji
                    d += (GR[0, i] + GR[0, j]) * rx + (GR[1, i] + GR[1, j]) * ry
                diff += d * f
            if j >= n:                           # ghost pair: work of the wall, method.md §9.2
                wall -= Pa[j] * (ui * gx + vi * gy) + pi_ * (Ua[j] * gx + Va[j] * gy)
        inv_rho = 1.0 / rhoi
        axv = kvisc * inv_rho * ax_v
        ayv = kvisc * inv_rho * ay_v
        drho[i] = rhoi * cont - delta * h * c0 * diff
        du[i] = ax_p * inv_rho + axv
        dv[i] = ay_p * inv_rho + ayv - g
        power[0, i] = Ma[i] * (ui * axv + vi * ayv)
        power[1, i] = VOLa[i] * wall
        power[2, i] = -VOLa[i] * pi_ * inv_rho * delta * h * c0 * diff   # m p/rho^2 drho_diff/dt
        pairs += npair
    return pairs, power[0, :n].sum(), power[1, :n].sum(), power[2, :n].sum()


@nb.njit(cache=True, parallel=True, fastmath=False)
def _accumulate_pairs_once(F, n, nbr_start, nbr, pc, GR, bounds, offsets, buf, power_chunk,
                           scratch):
    """Each pair of the half list once, applied to both particles (Newton's third law form of
    the sums in `gather_rhs`). Chunk c owns buf[offsets[c]:offsets[c + 1]], which holds the
    particles [bounds[c], bounds[c] + its length) that its pairs touch, one row per particle.

    The pair arithmetic repeats gather_rhs's on purpose: sharing it through an inlined
    function returning a tuple measured 9 % slower (benchmarks/throughput.py, H/dx 100).
    Keeping particle i's sums in registers and adding them to buf once measured 7-11 % faster
    than adding every pair to buf[ii] (H/dx 100 and 400, 2 threads). Without the viscous-term
    and diffusion branches the loop is ~5 % faster, but numba's `literally` (one compiled loop
    per setting) costs ~0.1 s a call from Python, so the branches stay.

    buf columns: 0 sum u_ij.gradW V, 1-2 sum [-(p_i+p_j) gradW + K nu rho0 pi_ij gradW] V
    (pressure and viscous force together), 3 diffusion sum (only with delta > 0).
    The viscous power of a fluid pair is K nu rho0 V_i V_j pi_ij u_ij.gradW (both particles'
    m u . a_visc together, since m_i/rho_i = V_i); of a ghost pair, the fluid particle's alone.
    A ghost pair's pressure and compression work, -V_i V_G (p_G u_i + p_i u_G).gradW, is the
    wall's work (fluid pairs' cancel exactly; docs/method.md §9.2): power_chunk[c] = (P_nu, P_wall).
    """
    kid, h, sigma_h4 = pc.kid, pc.h, pc.sigma_h4
    kvisc, viscous_term, eta2 = pc.kvisc, pc.viscous_term, pc.eta2
    delta, diffusion = pc.delta, pc.diffusion
    Xa = F[X]     # one view per statement (see sphcli.solver.integrator)
    Ya = F[Y]
    Ua = F[U]
    Va = F[V]
    Pa = F[P]
    RHOa = F[RHO]
    VOLa = F[VOL]
    r2_support = SUPPORT_Q2 * h * h
    inv_h = 1.0 / h
    vectorised = vectorised_pair_loop(pc)
    pairs = 0
    for c in nb.prange(bounds.size - 1):
        lo, o = bounds[c], offsets[c]
        buf[o:offsets[c + 1], :] = 0.0
        npair = 0
        power = 0.0
        wall = 0.0
        T = scratch[c]
        for i in range(lo, bounds[c + 1]):
            xi, yi, ui, vi, pi_, rhoi, voli = Xa[i], Ya[i], Ua[i], Va[i], Pa[i], RHOa[i], VOLa[i]
            ii = o + i - lo
            if vectorised:
                npair, power, wall = pairs_of_vectorised(
                    i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va, Pa,
                    VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, viscous_term == VISC_MORRIS,
                    T, buf, ii, npair, power, wall)
                continue
            s0 = s1 = s2 = s3 = 0.0              # particle i's sums, kept in registers
            for kk in range(nbr_start[i], nbr_start[i + 1]):
                j = nbr[kk]
                rx = xi - Xa[j]
                ry = yi - Ya[j]
                r2 = rx * rx + ry * ry
                if r2 >= r2_support:
                    continue
                f = sigma_h4 * grad_factor(kid, (r2 ** 0.5) * inv_h)
                gx = f * rx                       # grad_i W_ij = -grad_j W_ji
                gy = f * ry
                uij = ui - Ua[j]
                vij = vi - Va[j]
                s = uij * gx + vij * gy           # symmetric in (i, j)
                ps = pi_ + Pa[j]
                if viscous_term == VISC_MORRIS:
                    w = f * r2 / (r2 + eta2)
                    wx = w * uij                  # antisymmetric
                    wy = w * vij
                    pw = w * (uij * uij + vij * vij)
                else:
                    pij = (uij * rx + vij * ry) / (r2 + eta2)
                    wx = pij * gx
                    wy = pij * gy
                    pw = pij * s                  # = u_ij . (wx, wy)
                fx = kvisc * wx - ps * gx         # antisymmetric: +to i, -to j
                fy = kvisc * wy - ps * gy
                vj = VOLa[j]
                s0 += s * vj
                s1 += fx * vj
                s2 += fy * vj
                if delta > 0.0:
                    d = 2.0 * (RHOa[j] - rhoi)
                    if diffusion == DIFF_ANTUONO:
                        d += (GR[0, i] + GR[0, j]) * rx + (GR[1, i] + GR[1, j]) * ry
                    d *= f                        # antisymmetric in (i, j)
                    s3 += d * vj
                if j < n:
                    npair += 2                    # directed interactions, as in gather_rhs
                    jj = o + j - lo
                    buf[jj, 0] += s * voli
                    buf[jj, 1] -= fx * voli
                    buf[jj, 2] -= fy * voli
                    if delta > 0.0:
                        buf[jj, 3] -= d * voli
                    power += voli * vj * pw
                else:
                    npair += 1
                    power += voli * vj * (ui * wx + vi * wy)
                    wall -= voli * (Pa[j] * (ui * gx + vi * gy) + pi_ * (Ua[j] * gx + Va[j] * gy)) * vj
            buf[ii, 0] += s0
            buf[ii, 1] += s1
            buf[ii, 2] += s2
            if delta > 0.0:
                buf[ii, 3] += s3
        power_chunk[c, 0] = kvisc * power
        power_chunk[c, 1] = wall
        pairs += npair
    return pairs


@nb.njit(cache=True, inline="always")
def slice_row(lo, o, o_end, i):
    """Row of a buffer slice [o, o_end) that keeps particle i's partial sums when the slice's
    first row is particle lo's, or -1 if the slice does not cover i."""
    k = o + i - lo
    if i >= lo and k < o_end:
        return k
    return -1


@nb.njit(cache=True, inline="always")
def chunk_row(bounds, offsets, c, i):
    """Row of buf where chunk c keeps particle i's partial sums, or -1 if its pairs do not
    reach i (chunk c's slice covers the particles from bounds[c] on)."""
    return slice_row(bounds[c], offsets[c], offsets[c + 1], i)


@nb.njit(cache=True, parallel=True)
def _finish_symmetric(F, n, pc, bounds, offsets, buf, drho, du, dv):
    """Sum the chunks' slices per particle and form the derivatives; return the power of the
    density diffusion, sum_i m_i p_i/rho_i^2 (drho_i/dt)_diff (docs/method.md §9.2)."""
    h, c0, g, delta = pc.h, pc.c0, pc.g, pc.delta
    RHOa = F[RHO]
    Pa = F[P]
    VOLa = F[VOL]
    nchunk = bounds.size - 1
    p_diff = 0.0
    for i in nb.prange(n):
        s0 = s1 = s2 = s3 = 0.0
        for c in range(nchunk):
            k = chunk_row(bounds, offsets, c, i)
            if k >= 0:
                s0 += buf[k, 0]
                s1 += buf[k, 1]
                s2 += buf[k, 2]
                if delta > 0.0:
                    s3 += buf[k, 3]
        inv_rho = 1.0 / RHOa[i]
        drho[i] = RHOa[i] * s0 - delta * h * c0 * s3
        du[i] = s1 * inv_rho
        dv[i] = s2 * inv_rho - g
        if delta > 0.0:
            p_diff -= VOLa[i] * Pa[i] * inv_rho * delta * h * c0 * s3
    return p_diff


@nb.njit(cache=True)
def symmetric_rhs(F, n, nbr_start, nbr, pc, GR, drho, du, dv, bounds, offsets, buf, power_chunk,
                  scratch):
    """Same result as `gather_rhs` (to round-off) from a half list; returns (number of
    directed interactions, counted as in `gather_rhs`, P_nu, P_wall, P_diff). scratch: one
    (rhs_vectorised.SCRATCH_ROWS, longest list) work array per chunk, for the vectorised path."""
    pairs = _accumulate_pairs_once(F, n, nbr_start, nbr, pc, GR, bounds, offsets, buf, power_chunk,
                                   scratch)
    p_diff = _finish_symmetric(F, n, pc, bounds, offsets, buf, drho, du, dv)
    return pairs, power_chunk[:, 0].sum(), power_chunk[:, 1].sum(), p_diff
