"""Cell-linked-list neighbour search producing a fixed-stride Verlet list (radius 2h + skin)."""
import numba as nb
import numpy as np


@nb.njit(cache=True)
def bin_particles(X, Y, n_all, x_lo, y_lo, cell, ncx, ncy, cell_start, cell_items):
    """Counting sort of particles into square cells; cell_start has ncx*ncy + 1 entries."""
    ncell = ncx * ncy
    cell_start[:] = 0
    cid = np.empty(n_all, np.int64)
    for j in range(n_all):
        cx = min(max(int((X[j] - x_lo) / cell), 0), ncx - 1)
        cy = min(max(int((Y[j] - y_lo) / cell), 0), ncy - 1)
        cid[j] = cx + ncx * cy
        cell_start[cid[j] + 1] += 1
    for c in range(ncell):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:ncell].copy()
    for j in range(n_all):
        c = cid[j]
        cell_items[fill[c]] = j
        fill[c] += 1


@nb.njit(cache=True, parallel=True)
def build_verlet_list(X, Y, n, x_lo, y_lo, cell, ncx, ncy, cell_start, cell_items, radius,
                      nbr, nbr_count, half):
    """For each fluid particle i < n, every other particle within `radius`; return the largest count.

    With `half`, a fluid pair (i, j) is stored once, under min(i, j); ghosts (j >= n) are always
    stored under their fluid partner (the list for the symmetric pair loop).
    If a particle has more neighbours than nbr.shape[1] the count is still returned in full
    so that the caller can grow the list and rebuild.
    """
    r2max = radius * radius
    kmax = nbr.shape[1]
    for i in nb.prange(n):
        xi, yi = X[i], Y[i]
        cx = min(max(int((xi - x_lo) / cell), 0), ncx - 1)
        cy = min(max(int((yi - y_lo) / cell), 0), ncy - 1)
        c = 0
        for jy in range(max(cy - 1, 0), min(cy + 2, ncy)):
            for jx in range(max(cx - 1, 0), min(cx + 2, ncx)):
                cc = jx + ncx * jy
                for s in range(cell_start[cc], cell_start[cc + 1]):
                    j = cell_items[s]
                    if j == i or (half and j < i):
                        continue
                    dx = xi - X[j]
                    dy = yi - Y[j]
                    if dx * dx + dy * dy < r2max:
                        if c < kmax:
                            nbr[i, c] = j
                        c += 1
        nbr_count[i] = c
    return nbr_count[:n].max()

