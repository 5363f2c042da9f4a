"""The vectorised path of the symmetric pair loop (sphcli.solver.rhs._accumulate_pairs_once):
Wendland C2 without density diffusion, either viscous term. Particle i's pairs in three passes
(gather the differences of the pairs within the support, compacted; a branch-free arithmetic
pass that LLVM vectorises; the sums and the scatter), with the scalar loop's expressions in its
order, so that the results are the same bit for bit (tests/test_pair_loops.py)."""
import math

import numba as nb
import numpy as np

from ..kernels import WENDLAND_C2

# Rows of the per-chunk scratch (solver.simulation allocates (chunks, SCRATCH_ROWS, longest + 16)):
# the five pair differences, overwritten by the five pair terms (`wc2_block`), and j.
SCRATCH_ROWS = 6


@nb.njit(cache=True, inline="always")
def vectorised_pair_loop(pc):
    """Whether the symmetric loop takes the vectorised path (`pairs_of_vectorised`): Wendland
    C2 without density diffusion (the default case), either viscous term; every other setting
    takes the scalar loop (as does pc.vectorise = False, for the tests' comparison)."""
    return pc.vectorise and pc.kid == WENDLAND_C2 and pc.delta == 0.0


@nb.njit(cache=True, inline="always")
def wc2_grad_factor(r2, inv_h, sigma_h4):
    """grad_i W_ij = f r_ij for Wendland C2 (kernels.grad_factor times sigma/h^4), without its
    q >= 2 branch: the vectorised passes zero f beyond the support themselves. One expression
    for every vectorised pass, so that their results stay the same bit for bit."""
    a = 1.0 - 0.5 * (math.sqrt(r2) * inv_h)
    return sigma_h4 * (-5.0 * a * a * a)


@nb.njit(cache=True, inline="always")
def wc2_block(m, T, r2_support, inv_h, sigma_h4, kvisc, eta2, morris):
    """The arithmetic of m pairs, from the gathered differences in T (rows rx, ry, u_ij, v_ij,
    p_i + p_j) to the pair's terms (rows s = u_ij.gradW, force x, force y, viscous power, f;
    f = 0 beyond the support). Contiguous loads and stores and no branch per pair: LLVM
    vectorises it (vsqrtpd, vdivpd). The expressions are those of the scalar loop, in the same
    order, so that the results are the same bit for bit."""
    if morris:
        for t in range(m):
            rx = T[0, t]
            ry = T[1, t]
            uij = T[2, t]
            vij = T[3, t]
            ps = T[4, t]
            r2 = rx * rx + ry * ry
            f = wc2_grad_factor(r2, inv_h, sigma_h4)
            f = f if r2 < r2_support else 0.0
            gx = f * rx
            gy = f * ry
            s = uij * gx + vij * gy
            w = f * r2 / (r2 + eta2)
            T[0, t] = s
            T[1, t] = kvisc * (w * uij) - ps * gx
            T[2, t] = kvisc * (w * vij) - ps * gy
            T[3, t] = w * (uij * uij + vij * vij)
            T[4, t] = f
    else:
        for t in range(m):
            rx = T[0, t]
            ry = T[1, t]
            uij = T[2, t]
            vij = T[3, t]
            ps = T[4, t]
            r2 = rx * rx + ry * ry
            f = wc2_grad_factor(r2, inv_h, sigma_h4)
            f = f if r2 < r2_support else 0.0
            gx = f * rx
            gy = f * ry
            s = uij * gx + vij * gy
            pij = (uij * rx + vij * ry) / (r2 + eta2)
            T[0, t] = s
            T[1, t] = kvisc * (pij * gx) - ps * gx
            T[2, t] = kvisc * (pij * gy) - ps * gy
            T[3, t] = pij * s
            T[4, t] = f


@nb.njit(cache=True, inline="always")
def pairs_of_vectorised(i, n, xi, yi, ui, vi, pi_, voli, o, lo, nbr_start, nbr, Xa, Ya, Ua, Va,
                         Pa, VOLa, r2_support, inv_h, sigma_h4, kvisc, eta2, morris, T, buf, ii,
                         npair, power, wall):
    """Particle i's pairs in three passes over its list: gather the differences into the
    chunk's scratch T (scalar), keeping only the pairs within the support, in the list's order
    (written always, the write index advanced by r2 < r2_support: no branch, and j in row 5);
    the pair arithmetic (`wc2_block`, vectorised); then the sums and the scatter to the
    partners' rows of buf (scalar), in the scalar loop's order. Returns the chunk's running
    (directed interactions, viscous power / kvisc, wall power) with i's pairs added, in the
    scalar loop's order.

    The compaction matters once the lattice has dissolved: a per-pair `if r2 >= r2_support`
    in the sums pass (1 in 5 listed pairs lies beyond 2h) then follows no pattern and
    mispredicts (benchmarks/pairloop_ab.py)."""
    k0 = nbr_start[i]
    m = nbr_start[i + 1] - k0
    J = T.view(np.int64)                         # row 5: j (the other rows' bits are floats)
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
        J[5, w] = j
        w += 1 if rx * rx + ry * ry < r2_support else 0   # r2 as wc2_block computes it
    wc2_block(w, T, r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
    s0 = s1 = s2 = 0.0
    for t in range(w):
        j = J[5, t]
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
        else:                                    # ghost pair: recomputed as the scalar loop does
            npair += 1
            f = T[4, t]
            rx = xi - Xa[j]
            ry = yi - Ya[j]
            gx = f * rx
            gy = f * ry
            uij = ui - Ua[j]
            vij = vi - Va[j]
            r2 = rx * rx + ry * ry
            if morris:
                w_ = f * r2 / (r2 + eta2)
                wx = w_ * uij
                wy = w_ * vij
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
