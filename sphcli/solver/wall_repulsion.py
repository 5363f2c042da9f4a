"""A repulsive force of the walls on the fluid within dx/2 of them (docs/method.md §6.6): the
mirror wall's stiffness vanishes at small dx/h (§6.3), and this holds the rows next to the walls
where the ghosts no longer do. Off by default (`discretization.wall_repulsion: 0`)."""
import numba as nb


@nb.njit(cache=True, inline="always")
def push(d, reach, a0):
    """The wall's acceleration of a particle at distance d from it, a(d) = a0 (1 − d/r0)² for
    d < r0 = reach, 0 beyond (docs/method.md §6.6; a one-sided penalty in the spirit of Monaghan,
    J. Comput. Phys. 110 (1994) 399 §5, smooth at r0 so that it starts with no jerk)."""
    if d >= reach:
        return 0.0
    s = 1.0 - d / reach
    return a0 * s * s


@nb.njit(cache=True)
def add_wall_repulsion(n, X, Y, U, V, M, du, dv, L, H, side_walls, reach, a0, power):
    """Add the walls' push (§6.6) to du, dv of the fluid [0, n): the bottom y = −H and, with
    side walls, x = 0 and x = L. Returns its power Σ m_i a_i·u_i (part of P_wall, §9.2); with
    power.size > 0 each particle's share is added to power[i] as well."""
    total = 0.0
    for i in range(n):
        ay = push(Y[i] + H, reach, a0)
        ax = 0.0
        if side_walls:
            ax = push(X[i], reach, a0) - push(L - X[i], reach, a0)
        if ax != 0.0 or ay != 0.0:
            du[i] += ax
            dv[i] += ay
            p = M[i] * (ax * U[i] + ay * V[i])
            total += p
            if power.size > 0:
                power[i] += p
    return total
