"""Neighbour pairs for post-processing, from scipy's cKDTree, in bounded-memory chunks."""
from __future__ import annotations

from typing import Iterator

import numpy as np
from scipy.spatial import cKDTree

DEFAULT_CHUNK = 20000  # target particles per chunk: bounds memory at ~ chunk * neighbours pairs


def pair_chunks(x, y, targets, radius: float, chunk: int = DEFAULT_CHUNK,
                include_self: bool = False) -> Iterator[tuple]:
    """Yield (start, count, i, j, rx, ry, r) for all pairs |r_i - r_j| <= radius with i in `targets`.

    `x, y` are the coordinates of every source particle; `targets` an integer index array into
    them (e.g. the fluid particles, with ghosts as extra sources). `i` is the position of the
    target within `targets[start:start+count]` (0-based inside the chunk), `j` a source index,
    and r_ij = r_i - r_j (SPEC §5 notation). The pair i = j is left out unless include_self.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    targets = np.asarray(targets, dtype=np.int64)
    pts = np.column_stack([x, y])
    tree = cKDTree(pts)
    for start in range(0, targets.size, chunk):
        tg = targets[start:start + chunk]
        sub = cKDTree(pts[tg])
        m = sub.sparse_distance_matrix(tree, radius, output_type="ndarray")
        i = m["i"].astype(np.int64)
        j = m["j"].astype(np.int64)
        if not include_self:
            keep = tg[i] != j
            i, j = i[keep], j[keep]
        rx = x[tg[i]] - x[j]
        ry = y[tg[i]] - y[j]
        r = np.hypot(rx, ry)
        yield start, tg.size, i, j, rx, ry, r
