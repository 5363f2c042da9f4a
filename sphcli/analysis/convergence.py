"""Convergence in resolution: the fitted order of an error and Richardson extrapolation with
Roache's grid convergence index as its uncertainty (docs/method.md §9.4).

For a quantity f(H/dx) = f_inf + C (H/dx)^-p on resolutions N_1 < N_2 < ... (ratio r = N_2/N_1):
  * three or more resolutions: the observed order p = ln[(f_1 - f_2)/(f_2 - f_3)] / ln r from the
    three finest, f_inf = f_3 + (f_3 - f_2)/(r^p - 1), uncertainty GCI = 1.25 |f_3 - f_2|/(r^p - 1);
  * two resolutions: p cannot be observed; it is the caller's formal order (FORMAL_ORDER, the
    kernel approximation's h^2), f_inf = f_2 + (f_2 - f_1)/(r^p - 1) and GCI with the safety
    factor 3 for two grids (Roache, J. Fluids Eng. 116 (1994) 405). (The fitted order of
    |f - f_exact| would presume the limit it is meant to find.)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

SAFETY_THREE_GRIDS = 1.25
SAFETY_TWO_GRIDS = 3.0
FORMAL_ORDER = 2.0        # SPH kernel approximation error ~ h^2 (docs/method.md §9.4)


@dataclass(frozen=True)
class Extrapolation:
    value: float          # f_inf
    uncertainty: float    # GCI, the same units as f
    order: float          # p used
    observed: bool        # p observed from three resolutions (else assumed)


def fitted_order(resolutions: Sequence[float], errors: Sequence[float]) -> Optional[float]:
    """p of |err| ~ N^-p, least squares in log-log; None with fewer than two positive errors."""
    pts = [(n, e) for n, e in zip(resolutions, errors) if e is not None and e > 0
           and math.isfinite(e)]
    if len(pts) < 2:
        return None
    x = np.log([p[0] for p in pts])
    y = np.log([p[1] for p in pts])
    return float(-np.polyfit(x, y, 1)[0])


def richardson(resolutions: Sequence[float], values: Sequence[float],
               assumed_order: Optional[float] = None) -> Optional[Extrapolation]:
    """Extrapolate values(N) to N -> inf (see the module docstring); None when it cannot be done
    (fewer than two resolutions, non-monotone three-grid data without an assumed order, p <= 0)."""
    pts = sorted((float(n), float(v)) for n, v in zip(resolutions, values)
                 if v is not None and math.isfinite(v))
    if len(pts) < 2:
        return None
    if len(pts) >= 3:
        (n1, f1), (n2, f2), (n3, f3) = pts[-3:]
        r = n3 / n2
        ratio = (f1 - f2) / (f2 - f3) if f2 != f3 else float("nan")
        if math.isfinite(ratio) and ratio > 0 and abs(n2 / n1 - r) < 1e-6 * r:
            p = math.log(ratio) / math.log(r)
            if p > 0:
                d = (f3 - f2) / (r ** p - 1.0)
                return Extrapolation(f3 + d, SAFETY_THREE_GRIDS * abs(d), p, True)
    if assumed_order is None or not assumed_order > 0:
        return None
    (n1, f1), (n2, f2) = pts[-2:]
    r = n2 / n1
    d = (f2 - f1) / (r ** assumed_order - 1.0)
    return Extrapolation(f2 + d, SAFETY_TWO_GRIDS * abs(d), float(assumed_order), False)
