"""The convergence fit: |β/β_exact - 1| against H/dx per (kernel, Re, dx/h) and its order."""
from __future__ import annotations

import math

from ..rundir.status import RunStatus
from .collect import Row
from .format import kernel_rank


def convergence_series(rows: list[Row], fit: str) -> list[dict]:
    """|β/β_exact - 1| against H/dx per (kernel, Re, dx/h) over finished runs, with the fitted
    order p of err ~ (H/dx)^-p (least squares in log-log; needs two or more resolutions)."""
    series: dict[tuple, dict] = {}
    for r in rows:
        if r.status != RunStatus.FINISHED:
            continue
        ratio = r.metric("beta_over_exact", fit)
        hdx = r.get("H_dx")
        if ratio is None or hdx is None or not math.isfinite(ratio):
            continue
        err = abs(ratio - 1.0)
        if err <= 0:
            continue
        key = (r.get("kernel"), r.get("Re"), r.get("dx_h"))
        s = series.setdefault(key, dict(kernel=key[0], Re=key[1], dx_h=key[2], points={}))
        s["points"][int(hdx)] = err
    out = []
    for key in sorted(series, key=lambda k: (kernel_rank(k[0]), k[1] or 0, -(k[2] or 0))):
        s = series[key]
        pts = sorted(s["points"].items())
        s["H_dx"] = [p[0] for p in pts]
        s["error"] = [p[1] for p in pts]
        s["order"] = None
        if len(pts) >= 2:
            import numpy as np

            x = np.log(np.array(s["H_dx"], dtype=float))
            y = np.log(np.array(s["error"]))
            slope = np.polyfit(x, y, 1)[0]
            s["order"] = float(-slope)
        del s["points"]
        out.append(s)
    return out
