"""Neighbour pairs for post-processing, from scipy's cKDTree, in bounded-memory chunks."""
from __future__ import annotations

import math
from typing import Iterator

import numpy as np
from scipy.spatial import cKDTree

PAIRS_PER_CHUNK = 2_000_000  # about 16 float64 arrays of this length live at once (~250 MB)


def _chunk_size(x, y, radius: float) -> int:
    """Targets per chunk so that a chunk holds about PAIRS_PER_CHUNK pairs (uniform density)."""
    area = max(float(np.ptp(x)) * float(np.ptp(y)), 1e-300)
    neighbours = max(math.pi * radius * radius * x.size / area, 1.0)
    return int(min(max(PAIRS_PER_CHUNK / neighbours, 256), 200_000))


def pair_chunks(x, y, targets, radius: float, chunk: int | None = None,
                include_self: bool = False) -> Iterator[tuple]:
    """Yield (start, count, i, j, rx, ry, r) for all pairs |r_i - r_j| <= radius with i in `targets`.

    `x, y` are the coordinates of every source particle; `targets` an integer index array into
    them (e.g. the fluid particles, with ghosts as extra sources). `i` is the position of the
    target within `targets[start:start+count]` (0-based inside the chunk), `j` a source index,
    and r_ij = r_i - r_j (the notation of docs/method.md). The pair i = j is left out unless include_self.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    targets = np.asarray(targets, dtype=np.int64)
    pts = np.column_stack([x, y])
    tree = cKDTree(pts)
    chunk = _chunk_size(x, y, radius) if chunk is None else int(chunk)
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
