"""Right-hand side of the weakly-compressible SPH equations (SPEC §5), one gather loop.

    continuity  drho_i/dt = -rho_i sum_j (u_j - u_i) . grad_i W_ij V_j
    momentum    du_i/dt   = -(1/rho_i) sum_j (p_i + p_j) grad_i W_ij V_j + g
                            + K nu (rho0/rho_i) sum_j pi_ij grad_i W_ij V_j      (Monaghan, K = 8)
                pi_ij     = (u_ij . r_ij) / (|r_ij|^2 + eta^2),  eta^2 = 0.01 h^2
Sums run over fluid and ghost neighbours (INSEAN forms, PySPH MomentumEquationDeltaSPH /
LaminarViscosityDeltaSPH). The viscous power m_i u_i . a_visc,i is returned per particle.
"""
import numba as nb

from ..kernels import grad_factor
from .constants import VISC_MORRIS

K_MONAGHAN = 8.0  # 2 (d + 2), d = 2 (SPEC §5.1)


@nb.njit(cache=True, parallel=True, fastmath=False)
def evaluate_rhs(X, Y, U, V, P, RHO, VOL, m, n, nbr, nbr_count, kid, h, sigma_h4, rho0, c0, g,
                 nu, viscous_term, delta, drho, du, dv, visc_power):
    """Fill drho, du, dv and visc_power for the n fluid particles; return the pair count (r < 2h)."""
    r2_support = 4.0 * h * h
    eta2 = 0.01 * h * h
    inv_h = 1.0 / h
    pairs = 0
    for i in nb.prange(n):
        xi, yi, ui, vi, pi_, rhoi = X[i], Y[i], U[i], V[i], P[i], RHO[i]
        cont = 0.0
        ax_p = 0.0
        ay_p = 0.0
        ax_v = 0.0
        ay_v = 0.0
        diff = 0.0
        npair = 0
        for kk in range(nbr_count[i]):
            j = nbr[i, kk]
            rx = xi - X[j]
            ry = yi - Y[j]
            r2 = rx * rx + ry * ry
            if r2 >= r2_support:
                continue
            npair += 1
            f = sigma_h4 * grad_factor(kid, (r2 ** 0.5) * inv_h) * VOL[j]
            gx = f * rx       # grad_i W_ij V_j
            gy = f * ry
            uij = ui - U[j]
            vij = vi - V[j]
            cont += uij * gx + vij * gy          # = -(u_j - u_i) . grad W V_j
            ps = pi_ + P[j]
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
                diff += 2.0 * (RHO[j] - rhoi) * f  # Molteni & Colagrossi 2009: psi_ij . grad W V_j
        inv_rho = 1.0 / rhoi
        visc_coef = (2.0 if viscous_term == VISC_MORRIS else K_MONAGHAN) * nu * rho0 * inv_rho
        axv = visc_coef * ax_v
        ayv = visc_coef * ay_v
        drho[i] = rhoi * cont - delta * h * c0 * diff
        du[i] = ax_p * inv_rho + axv
        dv[i] = ay_p * inv_rho + ayv - g
        visc_power[i] = m[i] * (ui * axv + vi * ayv)
        pairs += npair
    return pairs


@nb.njit(cache=True, parallel=True, fastmath=False)
def _accumulate_pairs_once(X, Y, U, V, P, RHO, VOL, n, nbr, nbr_count, kid, h, sigma_h4,
                           viscous_term, delta, bounds, acc):
    """Each pair of the half list once, applied to both particles (Newton's third law form of
    the sums in `evaluate_rhs`). Chunk c owns the buffer acc[c] (race-free, deterministic).

    The pair arithmetic repeats evaluate_rhs's on purpose: sharing it through an inlined
    function returning a tuple measured 9 % slower (benchmarks/throughput.py, H/dx 100).

    acc[c] rows: 0 sum u_ij.gradW V, 1-2 -sum (p_i+p_j) gradW V, 3-4 viscous sum, 5 diffusion sum.
    """
    r2_support = 4.0 * h * h
    eta2 = 0.01 * h * h
    inv_h = 1.0 / h
    pairs = 0
    for c in nb.prange(bounds.size - 1):
        a = acc[c]
        a[:, :] = 0.0
        npair = 0
        for i in range(bounds[c], bounds[c + 1]):
            xi, yi, ui, vi, pi_, rhoi, voli = X[i], Y[i], U[i], V[i], P[i], RHO[i], VOL[i]
            for kk in range(nbr_count[i]):
                j = nbr[i, kk]
                rx = xi - X[j]
                ry = yi - Y[j]
                r2 = rx * rx + ry * ry
                if r2 >= r2_support:
                    continue
                npair += 2 if j < n else 1        # directed interactions, as in evaluate_rhs
                f = sigma_h4 * grad_factor(kid, (r2 ** 0.5) * inv_h)
                gx = f * rx                       # grad_i W_ij = -grad_j W_ji
                gy = f * ry
                uij = ui - U[j]
                vij = vi - V[j]
                s = uij * gx + vij * gy           # symmetric in (i, j)
                ps = pi_ + P[j]
                if viscous_term == VISC_MORRIS:
                    w = f * r2 / (r2 + eta2)
                    wx = w * uij                  # antisymmetric
                    wy = w * vij
                else:
                    pij = (uij * rx + vij * ry) / (r2 + eta2)
                    wx = pij * gx
                    wy = pij * gy
                d = 2.0 * (RHO[j] - rhoi) * f if delta > 0.0 else 0.0
                vj = VOL[j]
                a[0, i] += s * vj
                a[1, i] -= ps * gx * vj
                a[2, i] -= ps * gy * vj
                a[3, i] += wx * vj
                a[4, i] += wy * vj
                a[5, i] += d * vj
                if j < n:
                    a[0, j] += s * voli
                    a[1, j] += ps * gx * voli
                    a[2, j] += ps * gy * voli
                    a[3, j] -= wx * voli
                    a[4, j] -= wy * voli
                    a[5, j] -= d * voli
        pairs += npair
    return pairs


@nb.njit(cache=True, parallel=True)
def _finish_symmetric(U, V, RHO, m, n, h, rho0, c0, g, nu, viscous_term, delta, acc,
                      drho, du, dv, visc_power):
    nchunk = acc.shape[0]
    k = 2.0 if viscous_term == VISC_MORRIS else K_MONAGHAN
    for i in nb.prange(n):
        s0 = s1 = s2 = s3 = s4 = s5 = 0.0
        for c in range(nchunk):
            s0 += acc[c, 0, i]
            s1 += acc[c, 1, i]
            s2 += acc[c, 2, i]
            s3 += acc[c, 3, i]
            s4 += acc[c, 4, i]
            s5 += acc[c, 5, i]
        inv_rho = 1.0 / RHO[i]
        visc_coef = k * nu * rho0 * inv_rho
        axv = visc_coef * s3
        ayv = visc_coef * s4
        drho[i] = RHO[i] * s0 - delta * h * c0 * s5
        du[i] = s1 * inv_rho + axv
        dv[i] = s2 * inv_rho + ayv - g
        visc_power[i] = m[i] * (U[i] * axv + V[i] * ayv)


def evaluate_rhs_symmetric(X, Y, U, V, P, RHO, VOL, m, n, nbr, nbr_count, kid, h, sigma_h4,
                           rho0, c0, g, nu, viscous_term, delta, drho, du, dv, visc_power,
                           bounds, acc):
    """Same result as `evaluate_rhs` (to round-off) from a half list; returns the number of
    directed interactions, counted as in `evaluate_rhs` (each fluid pair twice)."""
    pairs = _accumulate_pairs_once(X, Y, U, V, P, RHO, VOL, n, nbr, nbr_count, kid, h, sigma_h4,
                                  viscous_term, delta, bounds, acc)
    _finish_symmetric(U, V, RHO, m, n, h, rho0, c0, g, nu, viscous_term, delta, acc, drho, du,
                      dv, visc_power)
    return pairs
