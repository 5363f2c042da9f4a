"""A sweep run's directory name OUT/<run name>, made of its swept keys only, in sweep order: a
string value as itself, anything else as the key's last part without underscores followed by
the value, e.g. ``Re500_wendland_c2_Hdx50_dxh0.5``. The sweep names its runs with it; the report
tags its figures with it.
"""
from __future__ import annotations

import math
import re
from typing import Any


def _value_text(v: Any) -> str:
    """A swept value as it appears in a run name: 500.0 -> 500, 0.222, inf, on/off."""
    if isinstance(v, bool):
        return "on" if v else "off"
    if v is None:
        return "null"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if v.is_integer() and abs(v) < 1e15:
            return str(int(v))
        return repr(v).replace("+", "")
    return str(v)


def run_name_part(key: str, value: Any) -> str:
    """The part of a run name for one swept key: a string value as itself, otherwise the key's
    last part without underscores followed by the value (Re500, Hdx50, dxh0.5)."""
    label = "" if isinstance(value, str) else key.split(".")[-1].replace("_", "")
    return re.sub(r"[^A-Za-z0-9._-]+", "-", label + _value_text(value))


def run_name(params: dict) -> str:
    """The directory name of a run: its swept parameters joined by '_' (filesystem-safe)."""
    from ..case import NAME_PATTERN

    name = "_".join(run_name_part(k, v) for k, v in params.items()) or "base"
    if not re.match(NAME_PATTERN, name):
        name = "run_" + name
    return name
