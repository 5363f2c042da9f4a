"""Mirrored free-slip ghost particles with corner ghosts (docs/method.md §6, Colagrossi & Landrini 2003).

Walls: left x = 0, right x = L, bottom y = -H. A ghost is a fluid particle's mirror image
across a wall (or a point reflection through a bottom corner); it is rebuilt from its parent
at every right-hand-side evaluation and never integrated.
"""
import numba as nb
import numpy as np

from .eos import density_of_enthalpy, enthalpy, pressure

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
def update_ghosts(X, Y, U, V, P, RHO, VOL, n, n_ghost, parent, kind, L, H, rho0, g, c0, eos,
                  gamma, hydrostatic):
    """Write ghost n+k from its parent i (docs/method.md §6): mirrored position, free-slip
    velocity u - 2(u.n)n, the parent's volume V_G = V_i, and at the bottom (and corners) the
    density of the compressible hydrostatic column mirrored across the wall,
    w(rho_G) = w(rho_i) + 2 g d_i with d_i = y_i + H (rho_i exp(2 g d_i/c0^2), linear EOS),
    p_G = p(rho_G). Side walls, or hydrostatic=False: rho_G = rho_i, p_G = p_i."""
    for k in nb.prange(n_ghost):
        i = parent[k]
        gk = n + k
        wk = kind[k]
        xg, yg, ug, vg = X[i], Y[i], U[i], V[i]
        rhog, pg = RHO[i], P[i]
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
                w = enthalpy(RHO[i], rho0, c0, eos, gamma) + 2.0 * g * (Y[i] + H)
                rhog = density_of_enthalpy(w, rho0, c0, eos, gamma)
                pg = pressure(rhog, rho0, c0, eos, gamma)
        X[gk], Y[gk], U[gk], V[gk], P[gk], RHO[gk] = xg, yg, ug, vg, pg, rhog
        VOL[gk] = VOL[i]


def ghost_capacity(nx: int, ny: int, band_cells: float) -> int:
    """Generous upper bound on the number of ghosts for an nx-by-ny lattice."""
    b = int(np.ceil(band_cells)) + 2
    return min(2 * ny * b + nx * b + 2 * b * b, 3 * nx * ny) + 64   # at most 3 ghosts a particle
