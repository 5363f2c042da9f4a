"""Where particles sit in the tank: depth below the free surface, interior masks
(docs/method.md §1, §8.1)."""
from __future__ import annotations

import numpy as np


def surface_elevation(x, y, L: float, dx: float, column: float | None = None):
    """Free-surface height eta(x) at the points x: top particle of each column of width `column`
    (default 2dx) plus dx/2, linearly interpolated between column centres (the lattice's fluid
    edge lies half a spacing beyond its outermost particle line, method.md §1)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    w = 2.0 * dx if column is None else float(column)
    ncol = max(1, int(np.ceil(L / w)))
    col = np.clip((x / w).astype(np.int64), 0, ncol - 1)
    top = np.full(ncol, -np.inf)
    np.maximum.at(top, col, y)
    centres = (np.arange(ncol) + 0.5) * (L / ncol)
    ok = np.isfinite(top)
    if not ok.any():
        return np.zeros_like(x)
    return np.interp(x, centres[ok], top[ok]) + 0.5 * dx


def depth_below_surface(x, y, L: float, dx: float):
    """Vertical distance of each particle below the free surface eta(x) (see surface_elevation)."""
    return surface_elevation(x, y, L, dx) - np.asarray(y, dtype=float)


def interior_mask(x, y, L: float, H: float, dx: float, margin: float):
    """Particles farther than `margin` from both side walls, the bottom and the free surface
    (method.md §8.1 samples: margin = 2h, so that every sample has a complete kernel support)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    d = depth_below_surface(x, y, L, dx)
    return (x > margin) & (x < L - margin) & (y > -H + margin) & (d > margin)
