"""JSON-safe values: `clean(o)` turns what the analyses and the sweep produce (numpy scalars and
arrays, non-finite floats, paths) into plain JSON (numbers, null, strings, lists, objects)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any


def clean(o: Any) -> Any:
    """JSON-safe copy: numpy scalars to Python, non-finite floats to None, paths to str."""
    if isinstance(o, dict):
        return {str(k): clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [clean(v) for v in o]
    if isinstance(o, Path):
        return str(o)
    if isinstance(o, bool) or o is None or isinstance(o, str):
        return o
    if isinstance(o, int):
        return int(o)
    if isinstance(o, float):
        return float(o) if math.isfinite(o) else None
    try:
        import numpy as np

        if isinstance(o, np.bool_):
            return bool(o)
        if isinstance(o, np.integer):
            return int(o)
        if isinstance(o, np.floating):
            f = float(o)
            return f if math.isfinite(f) else None
        if isinstance(o, np.ndarray):
            return clean(o.tolist())
    except ImportError:  # pragma: no cover
        pass
    return str(o)
