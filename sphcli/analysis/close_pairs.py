"""Where particles pair up and how near the walls they come (docs/method.md §8.3).

Per snapshot: the fluid pairs closer than `within` dx (0.5 by default, the pairs the clustering
index of §8.1 counts), each placed at its midpoint and counted in the region of the tank that
holds its first particle (bulk, left, right, bottom, surface, corners: the particle regions of
§9.6, sphcli.solver.regions); the
closest pair's q_min = r_min/h; and the distance of the fluid particle nearest to each wall,
in dx (a particle of the initial lattice sits dx/2 from each wall; one below 0 has crossed).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..rundir.runfile import REGION_NAMES
from ..solver.regions import particle_regions

WITHIN = 0.5     # in dx: the clustering index's threshold (method.md §8.1)


def close_pairs(x, y, dx: float, within: float = WITHIN) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (i, j), i < j, of the points (x, y) closer than `within` dx."""
    pairs = cKDTree(np.column_stack([x, y])).query_pairs(within * dx, output_type="ndarray")
    pairs = pairs.reshape(-1, 2)
    return pairs[:, 0], pairs[:, 1]


def nearest_distance(x, y) -> float:
    """The smallest distance between two of the points (x, y)."""
    d, _ = cKDTree(np.column_stack([x, y])).query(np.column_stack([x, y]), k=2)
    return float(d[:, 1].min())


def pairs_at(snap: dict, case, within: float = WITHIN) -> dict:
    """The close pairs of one snapshot (module docstring): their midpoints (xm, ym), their
    count per region, q_min and each wall's nearest particle (`bottom`, `left`, `right`, in
    dx; negative: outside the tank)."""
    x, y = np.asarray(snap["x"], float), np.asarray(snap["y"], float)
    dx, H, L, h = case.dx, case.physics.H, case.L, case.h
    i, j = close_pairs(x, y, dx, within)
    xm, ym = 0.5 * (x[i] + x[j]), 0.5 * (y[i] + y[j])
    region = particle_regions(x, y, L, H, h, dx)[i]
    return dict(t=float(snap["t"]), periods=float(snap["t"]) / case.period, xm=xm, ym=ym,
                n_close=int(i.size), within=within,
                regions={name: int(np.count_nonzero(region == k))
                         for k, name in enumerate(REGION_NAMES)},
                q_min=nearest_distance(x, y) / h,
                bottom=float((y.min() + H) / dx), left=float(x.min() / dx),
                right=float((L - x.max()) / dx))


def analyze_pairs(run, indices, within: float = WITHIN) -> list[dict]:
    """`pairs_at` for the snapshots `indices` of `run`, in time order, each with its index."""
    rows = []
    for index in indices:
        row = pairs_at(run.snapshot(index), run.case, within)
        row["index"] = index
        rows.append(row)
    return sorted(rows, key=lambda r: r["t"])
