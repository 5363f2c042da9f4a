"""Cores: how many this process may use, and the numba threads of a worker's run."""
from __future__ import annotations

import os


def available_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def set_numba_threads(threads: int):
    """Use `threads` numba threads here; sizes numba's pool too when numba is not yet imported."""
    if threads and threads > 0:
        import sys

        if "numba" not in sys.modules:
            os.environ.setdefault("NUMBA_NUM_THREADS", str(threads))
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
