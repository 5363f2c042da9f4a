"""Renormalised density gradients for the consistent density diffusion of Antuono et al.
(CPC 181 (2010) 532; docs/method.md §5.2):

    B_i = sum_j r_ji (x) grad_i W_ij V_j,   (grad rho)^L_i = B_i^-1 sum_j (rho_j - rho_i) grad_i W_ij V_j

(B_i is symmetric for radial kernels), exact for a linear density field on any particle set
with B_i invertible. Ghosts take their parent's gradient mirrored, with the hydrostatic part
continued across the bottom as the ghost density is (§6.2); a periodic image (§6.4) its parent's
unchanged. GR is a (2, n + n_ghost) array.

Both come from the renormalisation sums of one pair pass (sphcli.solver.pair_sums), which give
the kernel-gradient correction matrix B_i^-1 of the reverse kernel-gradient
correction (docs/method.md §5.6) into KC (3, n + n_ghost): (xx, xy, yy). Either output is
skipped where its array has no columns.
"""
import numba as nb

from .eos import sound_speed_squared
from .ghosts import (BOTTOM, CORNER_LEFT, CORNER_RIGHT, LEFT, PERIODIC_CORNER_LEFT,
                     PERIODIC_CORNER_RIGHT, RIGHT)
from .fields import RHO


@nb.njit(cache=True, inline="always")
def _solve(bxx, bxy, byy, sx, sy):
    """B^-1 s for the symmetric 2x2 B; zero where B is singular (an isolated particle)."""
    det = bxx * byy - bxy * bxy
    if abs(det) < 1e-12 * (bxx * bxx + byy * byy) or det == 0.0:
        return 0.0, 0.0
    return (byy * sx - bxy * sy) / det, (bxx * sy - bxy * sx) / det


@nb.njit(cache=True, inline="always")
def _store(i, bxx, bxy, byy, sx, sy, GR, KC, inverse):
    """Particle i's (grad rho)^L into GR and its correction matrix into KC (each if it has
    columns): blended B^-1 if `inverse` (RKGC), else the blended B (CCSPH)."""
    if GR.shape[1] > 0:
        GR[0, i], GR[1, i] = _solve(bxx, bxy, byy, sx, sy)
    if KC.shape[1] > 0:
        if inverse:
            KC[0, i], KC[1, i], KC[2, i] = correction_matrix(bxx, bxy, byy)
        else:
            KC[0, i], KC[1, i], KC[2, i] = blended_moments(bxx, bxy, byy)


# The correction matrix is blended towards the identity as det B falls from DET_FULL to DET_NONE:
# a particle whose support the free surface cuts is not corrected (docs/method.md §5.6; on the
# lattice det B = 1.0016 at dx/h 0.5, the top rows 0.3-0.9)
DET_FULL, DET_NONE = 0.95, 0.8


@nb.njit(cache=True, inline="always")
def correction_matrix(bxx, bxy, byy):
    """The correction matrix of the reverse kernel-gradient correction (docs/method.md §5.6) as
    (xx, xy, yy): w B^-1 + (1 - w) I, w = (det B - DET_NONE) / (DET_FULL - DET_NONE) clipped
    to [0, 1] (Zhang, Adams & Hu 2024; the blend by det B as SPHinXsys's, moved into the
    bulk)."""
    det = bxx * byy - bxy * bxy
    if det <= DET_NONE:
        return 1.0, 0.0, 1.0
    w = _blend(det)
    return w * byy / det + (1.0 - w), -w * bxy / det, w * bxx / det + (1.0 - w)


@nb.njit(cache=True, inline="always")
def blended_moments(bxx, bxy, byy):
    """The moment matrix of CCSPH (docs/method.md §5.7) as (xx, xy, yy): w B + (1 - w) I, with
    the weight w of `correction_matrix`."""
    w = _blend(bxx * byy - bxy * bxy)
    return w * bxx + (1.0 - w), w * bxy, w * byy + (1.0 - w)


@nb.njit(cache=True, inline="always")
def _blend(det):
    """The correction's weight w = (det B - DET_NONE) / (DET_FULL - DET_NONE) in [0, 1]."""
    return min(1.0, max(0.0, (det - DET_NONE) / (DET_FULL - DET_NONE)))


@nb.njit(cache=True, parallel=True)
def density_gradients(n, S, GR, KC, inverse):
    """(grad rho)^L into GR and the correction matrices into KC (`_store`; each if it has
    columns) for the n fluid particles from their renormalisation sums S
    (sphcli.solver.pair_sums, 5 columns)."""
    for i in nb.prange(n):
        _store(i, S[0, i], S[1, i], S[2, i], S[3, i], S[4, i], GR, KC, inverse)


@nb.njit(cache=True, parallel=True)
def ghost_correction_matrix(n, n_ghost, parent, kind, KC):
    """Ghost n+k: its parent's B^-1 mirrored, the xy entry flipped once per mirror (x at a
    side wall, y at the bottom; a corner ghost both, a periodic image none)."""
    for k in nb.prange(n_ghost):
        i = parent[k]
        wk = kind[k]
        side = wk == LEFT or wk == RIGHT or wk == CORNER_LEFT or wk == CORNER_RIGHT
        bottom = (wk == BOTTOM or wk == CORNER_LEFT or wk == CORNER_RIGHT
                  or wk == PERIODIC_CORNER_LEFT or wk == PERIODIC_CORNER_RIGHT)
        KC[0, n + k] = KC[0, i]
        KC[1, n + k] = -KC[1, i] if side != bottom else KC[1, i]
        KC[2, n + k] = KC[2, i]


@nb.njit(cache=True, parallel=True)
def ghost_density_gradient(F, n, n_ghost, parent, kind, rho0, c0, g, eos, gamma, hydrostatic, GR):
    """Ghost n+k: its parent's gradient mirrored (x flipped at a side wall, y at the bottom);
    at the bottom the hydrostatic part d rho_h/dy = -g rho/c^2(rho) is kept, not flipped. A
    periodic image keeps the parent's gradient (its mirror across the bottom: y as above)."""
    RHOa = F[RHO]
    for k in nb.prange(n_ghost):
        i = parent[k]
        gk = n + k
        wk = kind[k]
        gx, gy = GR[0, i], GR[1, i]
        if wk == LEFT or wk == RIGHT or wk == CORNER_LEFT or wk == CORNER_RIGHT:
            gx = -gx
        if (wk == BOTTOM or wk == CORNER_LEFT or wk == CORNER_RIGHT
                or wk == PERIODIC_CORNER_LEFT or wk == PERIODIC_CORNER_RIGHT):
            if hydrostatic:
                hi = -g * RHOa[i] / sound_speed_squared(RHOa[i], rho0, c0, eos, gamma)
                hg = -g * RHOa[gk] / sound_speed_squared(RHOa[gk], rho0, c0, eos, gamma)
                gy = -(gy - hi) + hg
            else:
                gy = -gy
        GR[0, gk], GR[1, gk] = gx, gy
