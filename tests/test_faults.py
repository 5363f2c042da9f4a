"""Faults at the command line (reliability issue): fuzzed case and sweep files, damaged run
directories and snapshot files, a full disk in the middle of a run, SIGTERM and --resume,
--overwrite.

Every user mistake must end with exit code 2 and one line `error: ...` (README); a run killed
or stopped must leave a run directory that opens and resumes.
"""
from __future__ import annotations

import errno
import math
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
import traceback
from collections import Counter
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from sphcli.case import KERNEL_NAMES, SECTIONS, CaseError, load_case
from sphcli.cli import app
from sphcli.rundir.runfile import open_run

ROOT = Path(__file__).resolve().parent.parent
SMOKE = ROOT / "cases" / "smoke.yaml"
SWEEP_TINY = ROOT / "cases" / "sweep_tiny.yaml"
TINY = ["--set", "discretization.H_dx=8", "--set", "time.periods=0.01"]
runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def _tb(res) -> str:
    if res.exc_info is None or isinstance(res.exception, SystemExit):
        return ""
    return "".join(traceback.format_exception(*res.exc_info))


def assert_one_line_error(res, *needles, code=2):
    """Exit `code`, exactly one non-empty output line (stdout and stderr), `error: ...`."""
    report = f"exit {res.exit_code}\n--- output:\n{res.output}\n{_tb(res)}"
    assert res.exit_code == code, report
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), report
    assert "Traceback" not in res.output and res.stdout.strip() == "", report
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def snapshot_periods(run) -> list[float]:
    T = run.case.period
    return [round(t / T, 9) for _, t, _ in run.snapshot_index()]


def tmp_files(d: Path) -> list[Path]:
    return [p for p in Path(d).rglob("*") if ".tmp" in p.name]


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    """A real run of cases/smoke.yaml: snapshots at 0, 0.1, 0.2, 0.3 periods."""
    out = tmp_path_factory.mktemp("smoke") / "run"
    res = invoke("run", SMOKE, "--out", out, "-q")
    assert res.exit_code == 0, res.output + _tb(res)
    return out


# =============================================================================================
# 1. fuzzed case and sweep files
# =============================================================================================
FIELDS = [(s, k) for s, m in SECTIONS.items() for k in m.model_fields]
EXTREME = [0, -0.0, -1, 1, 7, 8, 2000, 2001, 0.5, 1e-300, -1e-300, 5e-324, 1e300, -1e300,
           1.7976931348623157e308, math.inf, -math.inf, math.nan, 2 ** 63, 10 ** 400, -10 ** 30,
           True, False, None, "", "0.5", "1e-4", ".inf", "wendland_c2", [], {}, [1, 2], {"a": 1}]
# values a case accepts for each key (with H_dx = 8 forced), so that a share of the mutated
# cases is valid and really runs
LEGAL = {
    "Re": [100, 500.0, 1e4, math.inf], "epsilon": [0.0, 0.05, 0.1, 0.3], "H": [0.5, 1, 2.0],
    "L": [None, 1.0, 2.0, 3.0], "g": [1.0, 9.81, 20], "rho0": [1.0, 1000.0],
    "c0_factor": [5, 10.0, 20], "eos": ["linear", "tait"], "tait_gamma": [1.5, 7.0],
    "kernel": list(KERNEL_NAMES), "H_dx": [8, 10, 50], "dx_h": [0.222, 0.25, 0.5, 1.0],
    "viscous_term": ["monaghan", "morris"], "density_diffusion": [0, 0.1, 1.0],
    "viscous_eta2": [1e-4, 0.01], "shifting": [{"form": "none"}, {"form": "sun2017"},
                                               {"form": "sun2017", "R": 0.0, "correct": False}],
    "ghost_hydrostatic": [True, False], "lateral": ["mirror", "periodic"],
    "ghost_velocity": ["free_slip", "no_slip"], "gradient_correction": ["none", "rkgc", "ccsph"],
    "wall_repulsion": [0.0, 0.02, 0.1],
    "periods": [0.01, 1, 3.0], "cfl": [0.5, 1, 2.0],
    "integrator": ["rk4", "kdk"],
    "energy_every": [1, 10], "snapshot_every": [0.005, 0.1, 0.5], "vtu": [True, False],
    "checkpoint_every_steps": [1, 2000], "checkpoint_every_minutes": [0.001, 10.0],
    "energy_flush_seconds": [0.001, 60.0], "progress_every_seconds": [0.001, 60.0],
    "neighbour_skin": [0.0, 0.1, 1.0], "threads": [0, 1, 2],
    "pair_loop": ["runs", "reference"], "name": ["fuzz", "a.b-c_1"],
}
assert {k for _s, k in FIELDS} | {"name"} == set(LEGAL)

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=20), st.sampled_from(EXTREME),
    st.binary(max_size=12).map(lambda b: b.decode("utf-8", errors="surrogateescape")),
)
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=3)
                      | st.dictionaries(st.text(max_size=8) | st.integers(), inner, max_size=3),
                      max_leaves=12)
keys = st.one_of(st.text(max_size=12), st.integers(), st.none(), st.booleans(), st.floats(),
                 st.sampled_from([k for _s, k in FIELDS] + list(SECTIONS) + ["name"]))


def _dump(doc) -> bytes | None:
    try:
        return yaml.safe_dump(doc, allow_unicode=True, sort_keys=False).encode("utf-8",
                                                                             "surrogateescape")
    except Exception:  # not representable in YAML (e.g. lone surrogates)
        return None


@st.composite
def mutated_case(draw):
    """The smoke case or a full default case, with keys changed, deleted and added."""
    base = draw(st.sampled_from(["smoke", "full"]))
    d = (yaml.safe_load(SMOKE.read_text()) if base == "smoke" else
         load_case(SMOKE).model_dump())
    for _ in range(draw(st.integers(0, 4))):
        section, key = draw(st.sampled_from(FIELDS))
        value = draw(st.one_of(st.sampled_from(LEGAL[key]), st.sampled_from(LEGAL[key]),
                               values))
        if isinstance(d.get(section), dict):
            d[section][key] = value
        else:
            d[section] = {key: value}
    for _ in range(draw(st.integers(0, 2))):
        section, key = draw(st.sampled_from(FIELDS))
        if draw(st.booleans()):
            d.pop(section, None)
        elif isinstance(d.get(section), dict):
            d[section].pop(key, None)
    if draw(st.integers(0, 4)) == 0:   # an extra key, at the top level or in a section
        where = draw(st.sampled_from([None] + list(SECTIONS)))
        target = d if where is None else d.setdefault(where, {})
        if isinstance(target, dict):
            target[draw(keys)] = draw(values)
    if draw(st.integers(0, 5)) == 0:
        d["name"] = draw(st.one_of(st.sampled_from(LEGAL["name"]), values))
    return d


@st.composite
def case_files(draw):
    """(kind, bytes) of a candidate case file."""
    kind = draw(st.sampled_from(["mutated case", "mutated case", "mutated case",
                                 "random document", "random text", "random bytes",
                                 "deep nesting", "corrupted case"]))
    if kind == "mutated case":
        data = _dump(draw(mutated_case()))
    elif kind == "random document":
        data = _dump(draw(values))
    elif kind == "random text":
        data = draw(st.text(max_size=200)).encode("utf-8", "surrogatepass")
    elif kind == "random bytes":
        data = draw(st.binary(max_size=300))
    elif kind == "deep nesting":
        n = draw(st.integers(1, 3000))
        data = draw(st.sampled_from([
            "[" * n, "[" * n + "]" * n, "{a: " * n + "1" + "}" * n, "a: " * n + "1",
            "physics:\n" + "".join("  " * (i + 1) + f"k{i}:\n" for i in range(min(n, 300))),
            "- " * n + "x", "&a [*a]", "a: &a [*a, *a]"])).encode()
    else:   # a valid case file with bytes replaced or inserted (non-UTF-8 among them)
        data = bytearray(_dump(draw(mutated_case())) or b"")
        for _ in range(draw(st.integers(1, 3))):
            pos = draw(st.integers(0, len(data)))
            chunk = draw(st.binary(min_size=1, max_size=4))
            if draw(st.booleans()):
                data[pos:pos + len(chunk)] = chunk
            else:
                data[pos:pos] = chunk
        data = bytes(data)
    if data is None:
        data = b"physics: {Re: -1}\n"
    return kind, data


MAX_PARTICLE_STEPS = 3e6   # a valid fuzzed case runs when cheaper than this (well under a second)


def _run_cost(case) -> tuple[float, float]:
    """(particle-steps x neighbours, neighbour radius in dx) of a case: an upper estimate."""
    from sphcli.solver.constants import constants_from_case, time_step

    c = constants_from_case(case)
    dt = time_step(c, case.time.cfl, 0.0)
    steps = case.t_end / dt + case.time.periods / case.output.snapshot_every + 2
    r = (2.0 * c.h + c.skin) / c.dx
    return case.n_fluid * steps * (1.0 + r * r), r


FUZZ = settings(max_examples=500, deadline=None, database=None,
                suppress_health_check=list(HealthCheck))


def test_fuzzed_case_files_give_exit_2_and_one_error_line_or_a_finished_run(tmp_path, capsys):
    import numba

    threads = numba.get_num_threads()
    counts = Counter()
    seq = iter(range(10 ** 9))

    @FUZZ
    @given(case_files())
    def check(kind_data):
        kind, data = kind_data
        n = next(seq)
        f = tmp_path / "case.yaml"
        f.write_bytes(data)
        out = tmp_path / f"out{n}"
        try:   # what the library says about this file, to decide what the CLI must do
            case = load_case(f, TINY[1::2])
            expected = None
        except CaseError as exc:
            case, expected = None, str(exc)
        if case is not None:
            cost, radius = _run_cost(case)
            if cost > MAX_PARTICLE_STEPS or radius > 60:
                counts[kind, "valid, too costly here (not run)"] += 1
                return
        res = invoke("run", f, "--out", out, "-q", *TINY)
        try:
            if case is None:
                line = assert_one_line_error(res)
                assert line == f"error: {expected}", (line, expected)
                assert not out.exists()
                counts[kind, "rejected (exit 2)"] += 1
            elif res.exit_code == 3:   # valid but numerically unstable: one line, last good state
                assert_one_line_error(res, "999999", code=3)
                counts[kind, "valid, unstable (exit 3)"] += 1
            else:
                assert res.exit_code == 0, f"{res.output}\n{_tb(res)}"
                assert "Traceback" not in res.output and "finished" in res.stdout
                run = open_run(out)
                assert run.attrs["status"] == "finished" and run.case == case
                counts[kind, "valid, ran (exit 0)"] += 1
        finally:
            shutil.rmtree(out, ignore_errors=True)
            numba.set_num_threads(threads)

    check()
    _print_counts("case files (sphwave run FILE --out DIR -q " + " ".join(TINY) + ")",
                  counts, capsys)
    total = Counter()
    for (kind, outcome), c in counts.items():
        total[outcome.split(",")[0].split(" ")[0]] += c
    assert counts["mutated case", "valid, ran (exit 0)"] >= 20, counts
    assert total["rejected"] >= 100, counts


def _print_counts(title, counts, capsys):
    with capsys.disabled():
        print(f"\n{title}: {sum(counts.values())} examples")
        for (kind, outcome), c in sorted(counts.items()):
            print(f"  {kind:16s} {outcome:52s} {c:4d}")


# ---------------------------------------------------------------------------------- sweeps
SWEEP_KEYS = ["name", "base", "axes", "zip", "overrides", "out"]
DOTTED = [f"{s}.{k}" for s, k in FIELDS]


@st.composite
def sweep_doc(draw):
    d = yaml.safe_load(SWEEP_TINY.read_text())
    plausible = lambda key: st.sampled_from(LEGAL[key.split(".")[-1]])  # noqa: E731
    if draw(st.booleans()):
        d["base"] = draw(st.one_of(st.sampled_from(["smoke.yaml", "missing.yaml", "", ".",
                                                    "sub/", "../x.yaml"]),
                                   mutated_case(), values))
    if draw(st.booleans()):   # new axes: dotted keys (or anything) to lists of values
        axes = {}
        for _ in range(draw(st.integers(0, 3))):
            key = draw(st.one_of(st.sampled_from(DOTTED), keys))
            axes[key] = draw(st.one_of(
                st.lists(plausible(key) if key in DOTTED else values, min_size=1, max_size=3,
                         unique_by=repr),
                values))
        d["axes"] = draw(st.one_of(st.just(axes), values))
    if draw(st.integers(0, 2)) == 0:
        key = draw(st.sampled_from(DOTTED))
        n = draw(st.integers(1, 3))
        group = {key: draw(st.lists(plausible(key), min_size=n, max_size=n))}
        d["zip"] = draw(st.one_of(st.just([group]), st.just(group), values))
    if draw(st.integers(0, 2)) == 0:
        key = draw(st.sampled_from(DOTTED))
        d["overrides"] = draw(st.one_of(
            st.just({key: draw(plausible(key))}),
            st.just([f"{key}={draw(plausible(key))}"]), values))
    for k in draw(st.lists(st.sampled_from(SWEEP_KEYS), max_size=2)):
        d.pop(k, None)
    if draw(st.integers(0, 4)) == 0:
        d[draw(st.one_of(st.sampled_from(SWEEP_KEYS + ["physics", "runs"]), keys))] = draw(values)
    return d


@st.composite
def sweep_files(draw):
    kind = draw(st.sampled_from(["mutated sweep", "mutated sweep", "mutated sweep",
                                 "random document", "random bytes", "corrupted sweep"]))
    if kind == "mutated sweep":
        data = _dump(draw(sweep_doc()))
    elif kind == "random document":
        data = _dump(draw(values))
    elif kind == "random bytes":
        data = draw(st.binary(max_size=300))
    else:
        data = bytearray(_dump(draw(sweep_doc())) or b"")
        pos = draw(st.integers(0, len(data)))
        data[pos:pos] = draw(st.binary(min_size=1, max_size=4))
        data = bytes(data)
    return kind, data if data is not None else b"axes: 5\n"


def test_fuzzed_sweep_files_dry_run_gives_exit_2_and_one_error_line_or_a_plan(tmp_path, capsys):
    from sphcli.sweep.spec import load_sweep

    if invoke("sweep", "--help").exit_code != 0:
        pytest.skip("no sphwave sweep")
    shutil.copy(SMOKE, tmp_path / "smoke.yaml")
    (tmp_path / "sub").mkdir()
    counts = Counter()
    seq = iter(range(10 ** 9))

    @FUZZ
    @given(sweep_files())
    def check(kind_data):
        kind, data = kind_data
        f = tmp_path / "sweep.yaml"
        f.write_bytes(data)
        out = tmp_path / f"sw{next(seq)}"
        try:
            n_runs, expected = len(load_sweep(f, [], out).runs), None
        except CaseError as exc:
            n_runs, expected = 0, str(exc)
        res = invoke("sweep", f, "--dry-run", "--out", out)
        if expected is not None:
            line = assert_one_line_error(res)
            assert line == f"error: {expected}", (line, expected)
            counts[kind, "rejected (exit 2)"] += 1
        else:
            assert res.exit_code == 0, f"{res.output}\n{_tb(res)}"
            assert "Traceback" not in res.output and "dry run: nothing was run" in res.stdout
            assert f"{n_runs} run(s)" in res.stdout
            counts[kind, "valid, planned (exit 0)"] += 1
        assert not out.exists(), "a dry run created the output directory"

    check()
    _print_counts("sweep files (sphwave sweep FILE --dry-run --out DIR)", counts, capsys)
    assert counts["mutated sweep", "valid, planned (exit 0)"] >= 20, counts
    assert sum(c for (_k, o), c in counts.items() if o.startswith("rejected")) >= 100, counts


# regressions of bugs found by this file's fuzzing (fixed in cli/run.py, cli/sweep.py, solver/driver.py)
def test_a_still_tank_runs_to_the_end(tmp_path):
    res = invoke("run", SMOKE, "--out", tmp_path / "still", "-q", *TINY,
                 "--set", "physics.epsilon=0")
    assert res.exit_code == 0, res.output + _tb(res)


def test_a_tiny_lattice_with_a_huge_h_runs_within_memory(tmp_path):
    """dx_h = 1e-4 on H_dx 8: every particle neighbours every other; the neighbour list is capped
    at the particle count, so the run fits in 8 GiB of address space and the preflight does not
    warn about memory (it once estimated 859 GiB and then died of a MemoryError traceback)."""
    import resource

    def limit():   # whatever the machine's overcommit policy, 8 GiB of address space at most
        resource.setrlimit(resource.RLIMIT_AS, (8 << 30, 8 << 30))

    res = subprocess.run([sys.executable, "-m", "sphcli.cli", "run", str(SMOKE), "--out",
                          str(tmp_path / "big"), "-q", *TINY, "--set", "discretization.dx_h=1e-4"],
                         capture_output=True, text=True, timeout=300, preexec_fn=limit)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "memory" not in res.stderr and "Traceback" not in res.stderr


def test_a_case_error_with_markup_like_text_is_printed_as_is(tmp_path):
    f = tmp_path / "case.yaml"
    f.write_text('physics:\n  "[/x]": 1\n')
    assert_one_line_error(invoke("run", f, "--out", tmp_path / "o"), "[/x]")


def test_a_sweep_error_with_markup_like_text_is_printed_as_is(tmp_path):
    f = tmp_path / "sweep.yaml"
    f.write_text('name: "[/x]"\n')
    assert_one_line_error(invoke("sweep", f, "--dry-run", "--out", tmp_path / "o"), "[/x]")


def test_an_analysis_error_with_markup_like_text_is_printed_as_is(tmp_path):
    d = tmp_path / "[" / "]x"            # "[/]" in the message: rich's closing tag
    d.mkdir(parents=True)
    for cmd in (["analyze", "energy"], ["analyze", "rdf"], ["export"]):
        assert_one_line_error(invoke(*cmd, d), f"{d}: not a sphwave run directory")
    assert_one_line_error(invoke("export", tmp_path / "[bold]y"), "[bold]y: no such file")
    assert_one_line_error(invoke("analyze", "vorticity", tmp_path / ":thumbs_up:"),
                          ":thumbs_up:")


# =============================================================================================
# 2. damaged run directories and snapshot files
# =============================================================================================
COMMANDS = {
    "energy": ["analyze", "energy"],
    "vorticity": ["analyze", "vorticity", "--at", "0.1"],
    "rdf": ["analyze", "rdf", "--at", "0.1"],
    "export": ["export"],
}


def _copy(src, dst) -> Path:
    shutil.copytree(src, dst)
    return dst


def _truncate(path: Path):
    with open(path, "r+b") as fh:
        fh.truncate(path.stat().st_size // 2)


def _edit(path: Path, fn):
    with h5py.File(path, "a") as f:
        fn(f)


def _damage(kind, smoke, tmp) -> tuple[Path, str]:
    """A damaged copy of the smoke run (or a path that is no run): (path, text the error names)."""
    d = tmp / "d"
    if kind == "missing path":
        return tmp / "nowhere", "no such file"
    if kind == "empty directory":
        d.mkdir()
        return d, "no run.h5"
    if kind == "plain text file":
        (tmp / "notes.txt").write_text("these are not the runs you are looking for\n")
        return tmp / "notes.txt", "notes.txt: not a readable sphwave run file"
    _copy(smoke, d)
    run = d / "run.h5"
    if kind == "truncated run.h5":
        _truncate(run)
        return d, "run.h5: not a readable sphwave run file"
    if kind == "random-bytes run.h5":
        run.write_bytes(np.random.default_rng(7).bytes(run.stat().st_size))
        return d, "run.h5: not a readable sphwave run file"
    if kind == "empty run.h5":
        run.write_bytes(b"")
        return d, "run.h5: not a readable sphwave run file"
    if kind == "run.h5 is a directory":
        run.unlink()
        run.mkdir()
        return d, "run.h5: is a directory"
    if kind == "HDF5 of another program":
        run.unlink()
        with h5py.File(run, "w") as f:
            f["x"] = [1, 2, 3]
        return d, "not a sphwave run file"
    if kind == "energy is not a group":
        _edit(run, lambda f: (f.__delitem__("energy"), f.create_dataset("energy", data=[1.0])))
        return d, "/energy is not a group"
    if kind == "energy series lacks Em":
        _edit(run, lambda f: f.__delitem__("energy/Em"))
        return d, "/energy lacks Em"
    if kind == "energy series of two lengths":
        _edit(run, lambda f: (f.__delitem__("energy/Ek"), f.create_dataset("energy/Ek",
                                                                            data=[1.0, 2.0])))
        return d, "/energy/Ek has 2 values"
    if kind == "energy series is text":
        _edit(run, lambda f: (f.__delitem__("energy/t"), f.create_dataset("energy/t",
                                                                          data=[b"a", b"b"])))
        return d, "/energy/t is not a 1-D numeric series"
    if kind == "case attribute is a number":
        _edit(run, lambda f: f.attrs.__setitem__("case", 5))
        return d, "case attribute is not text"
    if kind == "embedded case is bad YAML":
        _edit(run, lambda f: f.attrs.__setitem__("case", "physics: [1,"))
        return d, "embedded case is invalid"
    if kind == "snapshots is not a group":
        _edit(run, lambda f: (f.__delitem__("snapshots"), f.create_dataset("snapshots",
                                                                           data=[0])))
        return d, "/snapshots is not a group"
    raise AssertionError(kind)


DAMAGE = ["truncated run.h5", "random-bytes run.h5", "empty directory", "missing path",
          "plain text file", "empty run.h5", "run.h5 is a directory", "HDF5 of another program",
          "energy is not a group", "energy series lacks Em", "energy series of two lengths",
          "energy series is text", "case attribute is a number", "embedded case is bad YAML",
          "snapshots is not a group"]


def _listing(p: Path) -> dict:
    if not p.exists():
        return {}
    if p.is_file():
        return {p.name: p.stat().st_size}
    return {str(q.relative_to(p)): (q.stat().st_size if q.is_file() else -1)
            for q in sorted(p.rglob("*"))}


@pytest.mark.parametrize("kind", DAMAGE)
def test_a_damaged_run_is_one_error_line_for_every_analysis_and_export(smoke_run, tmp_path, kind):
    path, needle = _damage(kind, smoke_run, tmp_path)
    before = _listing(path)
    for name, cmd in COMMANDS.items():
        res = invoke(*cmd, path)
        assert_one_line_error(res, needle)
        assert _listing(path) == before, f"{name} changed the damaged run directory"


@pytest.fixture
def cut_snapshot(smoke_run, tmp_path):
    """The smoke run with snapshots/000001.h5 (0.1 periods) cut to half its bytes."""
    d = _copy(smoke_run, tmp_path / "cut")
    _truncate(d / "snapshots" / "000001.h5")
    return d


@pytest.mark.parametrize("cmd", [COMMANDS["vorticity"], COMMANDS["rdf"],
                                 ["export", "--at", "0.1"]], ids=["vorticity", "rdf", "export"])
def test_a_truncated_snapshot_asked_for_is_an_error_naming_the_file(cut_snapshot, cmd):
    res = invoke(*cmd, *(["--no-plot"] if cmd[0] == "analyze" else []), cut_snapshot)
    line = assert_one_line_error(res, str(cut_snapshot / "snapshots" / "000001.h5"),
                                 "0.1 periods", "unreadable")
    assert "truncated" in line      # h5py's reason, first line only


def test_a_truncated_snapshot_not_asked_for_does_not_stop_the_others(cut_snapshot):
    res = invoke("analyze", "vorticity", cut_snapshot, "--at", "0.2", "--no-plot", "--json")
    assert res.exit_code == 0, res.output + _tb(res)
    res = invoke("analyze", "energy", cut_snapshot, "--no-plot", "--json")
    assert res.exit_code == 0, res.output + _tb(res)
    res = invoke("export", cut_snapshot)        # every readable snapshot, a warning for the cut one
    assert res.exit_code == 0, res.output + _tb(res)
    warn = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(warn) == 1 and warn[0].startswith("warning:") and "000001.h5" in warn[0], warn
    vtu = sorted(p.name for p in (cut_snapshot / "vtu").glob("*.vtu"))
    assert vtu == ["snapshot_000000.vtu", "snapshot_000002.vtu", "snapshot_000003.vtu"]


@pytest.mark.parametrize("cmd", [["analyze", "vorticity", "--no-plot"],
                                 ["analyze", "rdf", "--no-plot"], ["export"]],
                         ids=["vorticity", "rdf", "export"])
def test_a_time_without_snapshot_lists_the_snapshot_times(smoke_run, cut_snapshot, cmd):
    assert_one_line_error(invoke(*cmd, smoke_run, "--at", "0.17"),
                          "no snapshot at 0.17 periods", "snapshots exist at 0, 0.1, 0.2, 0.3 "
                                                         "periods")
    line = assert_one_line_error(invoke(*cmd, cut_snapshot, "--at", "0.17"),
                                 "no snapshot at 0.17 periods", "exist at 0, 0.2, 0.3 periods")
    assert "unreadable" in line and "000001.h5" in line


def test_a_damaged_analysis_group_does_not_stop_the_analysis(smoke_run, tmp_path):
    d = _copy(smoke_run, tmp_path / "an")
    _edit(d / "run.h5", lambda f: f.create_dataset("analysis", data=[0.0]))
    for cmd in (["analyze", "vorticity"], ["analyze", "rdf"]):
        res = invoke(*cmd, d, "--at", "0.1", "--no-plot", "--json")
        assert res.exit_code == 0, res.output + _tb(res)
        warn = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert len(warn) == 1 and "not stored" in warn[0], warn
    assert invoke("export", d).exit_code == 0


# =============================================================================================
# 3. a full disk in the middle of a run
# =============================================================================================
def _enospc_after(monkeypatch, target: str, occurrence: int):
    """write_atomically fails with ENOSPC, after writing part of the file, on the
    `occurrence`-th write of a file named `target`; returns the list of files written."""
    from sphcli.rundir import writer as runfile

    real = runfile.write_atomically
    seen = []

    def failing(path, fill):
        seen.append(Path(path).name)
        if Path(path).name == target and seen.count(target) == occurrence:
            def half(f):
                fill(f)
                f.flush()
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            return real(path, half)
        return real(path, fill)

    monkeypatch.setattr(runfile, "write_atomically", failing)
    return seen


# smoke: writes snapshot 0, run.h5, run.h5 + checkpoint (t = 0), then each snapshot + run.h5,
# then run.h5 + checkpoint at the end
@pytest.mark.parametrize("target, occurrence, listed", [
    ("000002.h5", 1, [0.0, 0.1]),          # a snapshot
    ("run.h5", 4, [0.0, 0.1]),             # run.h5 listing snapshot 2
    ("checkpoint.h5", 2, [0, 0.1, 0.2, 0.3]),   # the final checkpoint
], ids=["snapshot", "run.h5", "checkpoint"])
def test_a_full_disk_is_one_line_and_leaves_the_previous_state(
        tmp_path, monkeypatch, target, occurrence, listed):
    out = tmp_path / "full"
    seen = _enospc_after(monkeypatch, target, occurrence)
    res = invoke("run", SMOKE, "--out", out, "-q")
    assert seen.count(target) == occurrence, seen
    assert_one_line_error(res, f"{out}: cannot write", "No space left on device")
    assert tmp_files(out) == []
    run = open_run(out)
    assert snapshot_periods(run) == pytest.approx(listed)
    for index, _t, _s in run.snapshot_index():
        assert run.snapshot(index)["x"].size == run.case.n_fluid
    assert run.checkpoint()["state"]["step"] == 0
    monkeypatch.undo()                      # disk space again: --resume finishes the run
    res = invoke("run", SMOKE, "--out", out, "-q", "--resume")
    assert res.exit_code == 0, res.output + _tb(res)
    run = open_run(out)
    assert run.attrs["status"] == "finished"
    assert snapshot_periods(run) == pytest.approx([0, 0.1, 0.2, 0.3])
    assert np.all(np.diff(run.energy["t"]) > 0)
    assert tmp_files(out) == []


def test_a_full_disk_during_export_is_one_line_and_leaves_no_temporary_file(
        smoke_run, tmp_path, monkeypatch):
    import meshio

    d = _copy(smoke_run, tmp_path / "ex")
    real, calls = meshio.write, []

    def failing(path, mesh, *a, **kw):
        calls.append(path)
        real(path, mesh, *a, **kw)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(meshio, "write", failing)
    res = invoke("export", d)
    assert len(calls) == 2
    assert_one_line_error(res, "cannot write", "No space left on device")
    assert tmp_files(d) == []
    assert [p.name for p in (d / "vtu").glob("*.vtu")] == ["snapshot_000000.vtu"]


# =============================================================================================
# 4. SIGTERM writes a checkpoint, exits 130, and --resume finishes the run
# =============================================================================================
LONG = ["--set", "time.periods=10", "--set", "output.snapshot_every=0.5"]


def test_sigterm_checkpoints_exits_130_and_the_printed_command_resumes(tmp_path):
    out = tmp_path / "term"
    proc = subprocess.Popen([sys.executable, "-m", "sphcli.cli", "run", str(SMOKE), "--out",
                             str(out), "-q", *LONG], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))
    deadline = time.time() + 120
    while not (out / "snapshots" / "000001.h5").exists() and time.time() < deadline:
        time.sleep(0.02)            # the run is stepping (0.5 periods done)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: interrupted"), err
    assert "checkpoint" in lines[0] and "--resume" in lines[0] and "Traceback" not in err
    run = open_run(out)
    assert run.attrs["status"] == "interrupted"
    ck = run.checkpoint()["state"]
    assert 0 < ck["t"] < run.case.t_end and run.energy["step"][-1] <= ck["step"]
    assert snapshot_periods(run)[-1] <= ck["t"] / run.case.period + 1e-9

    command = shlex.split(lines[0].split("resume with: ", 1)[1])
    assert command[:2] == ["sphwave", "run"] and command[-1] == "--resume"
    threads = command[command.index("--threads") + 1]          # bit for bit needs the count
    assert int(threads) >= 1
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        res = runner.invoke(app, command[1:])
    finally:
        os.chdir(cwd)
    assert res.exit_code == 0, res.output + _tb(res)
    assert "resumed at" in res.stdout
    run = open_run(out)
    assert run.attrs["status"] == "finished"
    assert snapshot_periods(run) == pytest.approx([0.5 * i for i in range(21)])
    assert np.all(np.diff(run.energy["t"]) > 0)     # one continuous series, no duplicates

    ref = tmp_path / "ref"                           # ... equal to an uninterrupted run
    assert invoke("run", SMOKE, "--out", ref, "-q", *LONG).exit_code == 0
    a, b = open_run(ref).checkpoint()["state"], open_run(out).checkpoint()["state"]
    assert (a["step"], a["t"], a["w_visc"]) == (b["step"], b["t"], b["w_visc"])
    for k in ("x", "y", "u", "v", "rho"):
        assert np.array_equal(a["arrays"][k], b["arrays"][k]), k
    for k in ("t", "Ek", "Em", "Wnu"):
        assert np.array_equal(open_run(ref).energy[k], open_run(out).energy[k]), k


# =============================================================================================
# 5. --overwrite and --resume on damaged or other runs
# =============================================================================================
def test_overwrite_replaces_a_run_of_another_case_entirely(tmp_path):
    out = tmp_path / "ow"
    assert invoke("run", SMOKE, "--out", out, "-q", "--set", "time.periods=0.6").exit_code == 0
    assert invoke("analyze", "vorticity", out, "--no-plot").exit_code == 0   # stores /analysis
    res = invoke("run", SMOKE, "--out", out, "-q", "--set", "physics.Re=1000", "--overwrite")
    assert res.exit_code == 0, res.output + _tb(res)
    run = open_run(out)
    assert run.case.physics.Re == 1000 and run.attrs["status"] == "finished"
    assert snapshot_periods(run) == pytest.approx([0, 0.1, 0.2, 0.3])
    assert sorted(p.name for p in (out / "snapshots").iterdir()) == \
        [f"00000{i}.h5" for i in range(4)]          # the old run's 4..6 are gone
    with h5py.File(run.file, "r") as f:
        assert "analysis" not in f                  # nothing of the old run's analysis
    assert run.checkpoint()["state"]["t"] == pytest.approx(run.case.t_end)
    assert np.isclose(run.energy["t"][-1], run.case.t_end) and run.energy["t"][0] == 0


def test_overwrite_removes_the_old_runs_vtu_export(tmp_path):
    out = tmp_path / "ow"
    assert invoke("run", SMOKE, "--out", out, "-q", "--set", "time.periods=0.6",
                  "--set", "output.vtu=true").exit_code == 0
    assert invoke("run", SMOKE, "--out", out, "-q", "--overwrite").exit_code == 0
    assert sorted(p.name for p in (out / "vtu").glob("*.vtu")) == []


def test_resume_of_a_run_with_a_damaged_checkpoint_is_one_line_and_overwrite_replaces_it(
        smoke_run, tmp_path):
    """A damaged checkpoint: a finished run is still finished (nothing to resume), extending it
    is refused naming the file and the way on (--overwrite), which replaces the run."""
    d = _copy(smoke_run, tmp_path / "dmg")
    _truncate(d / "checkpoint.h5")
    res = invoke("run", SMOKE, "--out", d, "-q", "--resume")
    assert res.exit_code == 0 and "already finished" in res.stdout, res.output
    assert_one_line_error(invoke("run", SMOKE, "--out", d, "-q", "--resume", "--set",
                                 "time.periods=0.4"),
                          f"{d / 'checkpoint.h5'}", "unreadable", "--overwrite starts it again")
    assert_one_line_error(invoke("run", SMOKE, "--out", d, "-q"),
                          "already holds the finished run of this case")
    res = invoke("run", SMOKE, "--out", d, "-q", "--overwrite")
    assert res.exit_code == 0, res.output + _tb(res)
    run = open_run(d)
    assert run.attrs["status"] == "finished" and snapshot_periods(run) == pytest.approx(
        [0, 0.1, 0.2, 0.3])