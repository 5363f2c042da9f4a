"""The numba cache is cleared when any source of the package changes (numba only checks a
function's own file, so a changed callee in another module would leave stale compiled code)."""
from sphcli._jit_cache import STAMP, clear_stale_numba_cache


def _cache_files(pkg):
    return sorted(p.name for p in pkg.rglob("__pycache__/*.nb[ic]"))


def test_stale_numba_cache_is_removed_when_any_source_changes(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub" / "__pycache__").mkdir(parents=True)
    (pkg / "caller.py").write_text("def f(): pass\n")
    (pkg / "sub" / "callee.py").write_text("def g(): return 1\n")
    entries = ["caller.f-1.py311.nbi", "caller.f-1.py311.1.nbc"]
    (pkg / "__pycache__").mkdir()
    for name in entries:
        (pkg / "__pycache__" / name).write_bytes(b"x")
    (pkg / "sub" / "__pycache__" / "callee.g-1.py311.nbi").write_bytes(b"x")

    assert clear_stale_numba_cache(pkg) == 3            # no stamp: provenance unknown
    assert _cache_files(pkg) == [] and (pkg / "__pycache__" / STAMP).is_file()

    for name in entries:                                 # "numba" caches again
        (pkg / "__pycache__" / name).write_bytes(b"x")
    assert clear_stale_numba_cache(pkg) == 0             # same sources: kept
    assert _cache_files(pkg) == sorted(entries)

    (pkg / "sub" / "callee.py").write_text("def g(): return 2\n")   # only the callee changes
    assert clear_stale_numba_cache(pkg) == 2
    assert _cache_files(pkg) == []
    assert clear_stale_numba_cache(pkg) == 0
