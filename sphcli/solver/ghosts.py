"""Mirrored free-slip ghost particles with corner ghosts (SPEC §6, Colagrossi & Landrini 2003).

Walls: left x = 0, right x = L, bottom y = -H. A ghost is a fluid particle's mirror image
across a wall (or a point reflection through a bottom corner); it is rebuilt from its parent
at every right-hand-side evaluation and never integrated.
"""
import numba as nb
import numpy as np

from .eos import density

LEFT, RIGHT, BOTTOM, CORNER_LEFT, CORNER_RIGHT = 0, 1, 2, 3, 4


@nb.njit(cache=True)
def find_ghost_parents(x, y, n, L, H, band, parent, kind):
    """Fill parent/kind for every fluid particle closer than `band` to a wall; return the count.

    Returns -1 if the arrays are too small (the caller grows them and calls again).
    """
    cap = parent.size
    count = 0
    for i in range(n):
        near_left = x[i] < band
        near_right = L - x[i] < band
        near_bottom = y[i] + H < band
        for k, near in ((LEFT, near_left), (RIGHT, near_right), (BOTTOM, near_bottom),
                        (CORNER_LEFT, near_left and near_bottom),
                        (CORNER_RIGHT, near_right and near_bottom)):
            if near:
                if count >= cap:
                    return -1
                parent[count] = i
                kind[count] = k
                count += 1
    return count


@nb.njit(cache=True, parallel=True)
def update_ghosts(X, Y, U, V, P, RHO, VOL, m, n, n_ghost, parent, kind, L, H, rho0, g, c0, eos,
                  gamma, hydrostatic):
    """Write ghost n+k from its parent: mirrored position, free-slip velocity u - 2(u.n)n,
    pressure p_i + 2 rho0 d_i (g.n) at the bottom (SPEC §6 item 3), rho from the EOS, V = m/rho."""
    for k in nb.prange(n_ghost):
        i = parent[k]
        gk = n + k
        wk = kind[k]
        xg, yg, ug, vg, pg = X[i], Y[i], U[i], V[i], P[i]
        if wk == LEFT or wk == CORNER_LEFT:
            xg = -X[i]
            ug = -U[i]
        elif wk == RIGHT or wk == CORNER_RIGHT:
            xg = 2.0 * L - X[i]
            ug = -U[i]
        if wk == BOTTOM or wk == CORNER_LEFT or wk == CORNER_RIGHT:
            yg = -2.0 * H - Y[i]
            vg = -V[i]
            if hydrostatic:
                pg = P[i] + 2.0 * rho0 * g * (Y[i] + H)
        X[gk], Y[gk], U[gk], V[gk], P[gk] = xg, yg, ug, vg, pg
        if pg == P[i]:
            RHO[gk] = RHO[i]
        else:
            RHO[gk] = density(pg, rho0, c0, eos, gamma)
        VOL[gk] = m[i] / RHO[gk]


def ghost_capacity(nx: int, ny: int, band_cells: float) -> int:
    """Generous upper bound on the number of ghosts for an nx-by-ny lattice."""
    b = int(np.ceil(band_cells)) + 2
    return 2 * ny * b + nx * b + 2 * b * b + 64
