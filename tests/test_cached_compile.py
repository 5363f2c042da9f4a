"""sphcli.solver.cached_compile's fallbacks: where numba keeps no cache, or its internals are not
as expected, the process compiles for itself and no child is started (the child compile itself,
from an empty cache, is tests/test_pair_runs.py's)."""
import numba as nb
import pytest

from sphcli.solver import cached_compile


def _no_child(*args):
    raise AssertionError("a child process was started")


def test_a_function_numba_does_not_cache_compiles_here_without_a_child(monkeypatch):
    monkeypatch.setattr(cached_compile, "_compile_in_child", _no_child)
    monkeypatch.delenv(cached_compile._CHILD, raising=False)
    twice = cached_compile.compile_in_child(nb.njit(lambda x: 2 * x))
    assert twice(21) == 42


def test_unexpected_numba_internals_fall_back_to_compiling_here(monkeypatch):
    def broken(dispatcher, sig):
        raise AttributeError("numba moved its cache index")

    monkeypatch.setattr(cached_compile, "_compile_in_child", _no_child)
    monkeypatch.setattr(cached_compile, "_cached", broken)
    monkeypatch.setattr(cached_compile, "_caches", lambda dispatcher: True)
    monkeypatch.delenv(cached_compile._CHILD, raising=False)
    thrice = cached_compile.compile_in_child(nb.njit(lambda x: 3 * x))
    assert thrice(14) == 42


def test_a_cached_function_missing_from_the_cache_is_compiled_by_a_child(monkeypatch):
    calls = []
    monkeypatch.setattr(cached_compile, "_compile_in_child", lambda *a: calls.append(a))
    monkeypatch.setattr(cached_compile, "_caches", lambda dispatcher: True)
    monkeypatch.setattr(cached_compile, "_cached", lambda dispatcher, sig: False)
    monkeypatch.delenv(cached_compile._CHILD, raising=False)
    four = cached_compile.compile_in_child(nb.njit(lambda x: 4 * x))
    assert four(10) == 40 and four(11) == 44
    assert len(calls) == 1                      # once per signature and process
    assert calls[0][0] == __name__
