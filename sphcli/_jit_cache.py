"""Keep numba's on-disk cache in step with the sources.

Numba checks a cached function against its own file only: when a function it calls from
another module changes, the stale compiled code is still loaded (numba docs, "Cache invalidation
fails to recognize changes in functions defined in a different file") and computes with the old
code or crashes. So one fingerprint covers every source file of the package; when it changes,
the package's numba cache files (`__pycache__/*.nbi|*.nbc` beside the sources) are removed before
any is loaded. A cache kept elsewhere (NUMBA_CACHE_DIR) is the user's to clear.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

STAMP = "numba-sources.sha1"


def fingerprint(package_dir: Path) -> str:
    """SHA-1 over the names and contents of the package's .py files."""
    h = hashlib.sha1()
    for path in sorted(package_dir.rglob("*.py")):
        h.update(str(path.relative_to(package_dir)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def clear_stale_numba_cache(package_dir: Path) -> int:
    """Remove the numba cache files under package_dir unless they were made from the sources as
    they are now; return how many were removed. Never raises (a read-only install is left as is)."""
    try:
        stamp = package_dir / "__pycache__" / STAMP
        now = fingerprint(package_dir)
        if stamp.is_file() and stamp.read_text() == now:
            return 0
        removed = 0
        for pattern in ("*.nbi", "*.nbc"):
            for f in package_dir.rglob(f"__pycache__/{pattern}"):
                f.unlink()
                removed += 1
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(now)
        return removed
    except OSError:
        return 0
