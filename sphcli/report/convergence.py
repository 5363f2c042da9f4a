"""The convergence fit: |β/β_exact - 1| against H/dx per scheme (kernel, Re, dx/h and the
scheme options), its fitted order, and β/β_exact extrapolated to H/dx -> inf (Richardson, with
the grid convergence index; docs/method.md §9.4)."""
from __future__ import annotations

import math

from ..analysis.convergence import FORMAL_ORDER, fitted_order, richardson
from ..rundir.status import RunStatus
from .collect import Row
from .format import kernel_rank


def convergence_series(rows: list[Row], fit: str) -> list[dict]:
    """One series per (kernel, Re, dx/h, scheme) over finished runs: H_dx, the ratios β/β_exact,
    the errors |ratio - 1|, the fitted order p of err ~ (H/dx)^-p (two or more resolutions),
    and `extrapolated` (value, uncertainty, order, observed) or None."""
    series: dict[tuple, dict] = {}
    for r in rows:
        if r.status != RunStatus.FINISHED:
            continue
        ratio = r.metric("beta_over_exact", fit)
        hdx = r.get("H_dx")
        if ratio is None or hdx is None or not math.isfinite(ratio):
            continue
        key = (r.get("kernel"), r.get("Re"), r.get("dx_h"), r.get("scheme", "plain"))
        s = series.setdefault(key, dict(kernel=key[0], Re=key[1], dx_h=key[2], scheme=key[3],
                                        points={}))
        s["points"][int(hdx)] = float(ratio)
    out = []
    for key in sorted(series, key=lambda k: (kernel_rank(k[0]), k[1] or 0, -(k[2] or 0),
                                             str(k[3]))):
        s = series.pop(key)
        pts = sorted(s.pop("points").items())
        s["H_dx"] = [p[0] for p in pts]
        s["ratio"] = [p[1] for p in pts]
        s["error"] = [abs(v - 1.0) for v in s["ratio"]]
        s["order"] = fitted_order(s["H_dx"], s["error"])
        ex = richardson(s["H_dx"], s["ratio"], assumed_order=FORMAL_ORDER)
        s["extrapolated"] = None if ex is None else dict(
            value=ex.value, uncertainty=ex.uncertainty, order=ex.order, observed=ex.observed)
        out.append(s)
    return out
