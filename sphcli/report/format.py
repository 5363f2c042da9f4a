"""How the report spells values: kernels, Reynolds numbers, figures, percentages, durations."""
from __future__ import annotations

import math
import re
from typing import Optional

KERNEL_ORDER = ("wendland_c2", "renormalized_gaussian")


def kernel_rank(kernel: str) -> tuple:
    return (KERNEL_ORDER.index(kernel) if kernel in KERNEL_ORDER else len(KERNEL_ORDER), kernel)


def kernel_label(kernel: Optional[str]) -> str:
    from ..kernels import KERNELS

    return KERNELS[kernel].label if kernel in KERNELS else str(kernel)


def fmt_re(x) -> str:
    if x is None:
        return "-"
    return "inf" if isinstance(x, float) and math.isinf(x) else f"{x:g}"


def file_safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "-", text)


def fmt_value(x, fmt="{:.4f}") -> str:
    try:
        return fmt.format(x) if x is not None and math.isfinite(x) else "-"
    except (TypeError, ValueError):
        return str(x)


def fmt_pct(x) -> str:
    return fmt_value(None if x is None else 100.0 * x, "{:+.3f} %")


def format_seconds(s) -> str:
    if s is None or not math.isfinite(s):
        return "-"
    if s < 60:
        return f"{s:.1f} s"
    if s < 3600:
        return f"{s / 60:.1f} min"
    return f"{s / 3600:.2f} h"
