"""The benchmark scripts a user runs (benchmarks/): they use only the package's public names (no
`from sphcli.x import _y`, no `obj._attr`) and every one compiles."""
from __future__ import annotations

import ast
import py_compile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "benchmarks").glob("*.py"))


def private_uses(source: str) -> list[str]:
    """The private names a script takes from sphcli: imported `_x` names or modules, and any
    `something._x` attribute (dunders such as __doc__ and __version__ are public)."""
    hits = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("sphcli"):
            parts = node.module.split(".") + [a.name for a in node.names]
            hits += [f"line {node.lineno}: from {node.module} import {p}" for p in parts
                     if p.startswith("_") and not p.startswith("__")]
        elif isinstance(node, ast.Import):
            hits += [f"line {node.lineno}: import {a.name}" for a in node.names
                     if a.name.startswith("sphcli") and any(
                         p.startswith("_") and not p.startswith("__") for p in a.name.split("."))]
        elif isinstance(node, ast.Attribute):
            if node.attr.startswith("_") and not node.attr.startswith("__"):
                hits.append(f"line {node.lineno}: .{node.attr}")
    return hits


def test_private_uses_are_recognised():
    assert private_uses("from sphcli.solver.simulation import _step\n")
    assert private_uses("import sphcli.solver._internal\n")
    assert private_uses("x = sim._buffers\n")
    assert not private_uses("from sphcli.case import load_case\nprint(__doc__, sphcli.__version__)\n")


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_benchmarks_compile_and_use_only_public_names(script, tmp_path):
    py_compile.compile(str(script), cfile=str(tmp_path / "x.pyc"), doraise=True)
    assert not private_uses(script.read_text()), (script.name, private_uses(script.read_text()))
