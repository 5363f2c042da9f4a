"""sphwave: weakly-compressible SPH for the viscous standing wave (Macià et al. 2011)."""

__version__ = "0.1.0"

from pathlib import Path as _Path

from ._jit_cache import clear_stale_numba_cache as _clear_stale_numba_cache

_clear_stale_numba_cache(_Path(__file__).resolve().parent)
