"""Sweeps: the sweep-file schema and its expansion into runs, and the executors that run them (a
local process pool, Dask distributed). The run names and the manifest OUT/sweep.json are
sphcli.manifest's; each finished run's summary is sphcli.analysis.summary's.

A sweep file (YAML)::

    name: re_kernel_study            # optional; default: the file's stem
    base: standing_wave.yaml         # a case file (relative to this file) or an inline mapping
    out: runs/re_kernel_study        # optional; default runs/<name> (relative to the working dir)
    cluster: {queue: compute, cores: 16, memory: 32GB}   # optional; job settings of
                                     #   `--cluster slurm|pbs` (sphcli.cluster_options)
    overrides:                       # optional; case keys set for every run
      time.periods: 5                #   (a mapping, or a list of "key=value" strings)
    axes:                            # cartesian product over these (in this order)
      physics.Re: [500, 5000]
      discretization.kernel: [wendland_c2, renormalized_gaussian]
    zip:                             # groups of keys that move together (equal-length lists),
      - discretization.H_dx: [50, 100, 50]       # each group one more product dimension
        discretization.dx_h: [0.5, 0.5, 0.222]

Each run gets the directory OUT/<name>, its name made of the swept keys only, in the order
above (axes, then zip groups), e.g. ``Re500_wendland_c2_Hdx50_dxh0.5`` (sphcli.manifest).

Running a sweep skips runs whose run.h5 says finished, resumes the others from their checkpoint
(`run_case(resume=True)`) and starts the rest; every run's outcome, error included, is kept in
OUT/sweep.json. Executors run `execute_run(task)` on a small, picklable task dict and get back a
small JSON-able summary; the run directories are the only large data and never travel.
"""
from __future__ import annotations

import copy
import datetime as _dt
import difflib
import itertools
import json
import math
import os
import re
import socket
import time
import traceback
import uuid
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Optional

from .case import NAME_PATTERN, Case, CaseError, _parse_override, _parse_yaml, _show, case_from_dict, \
    case_to_yaml, load_case, read_text_file, set_key
from .jsonsafe import clean
from .manifest import Manifest, run_name

SWEEP_KEYS = ("name", "base", "axes", "zip", "overrides", "out", "cluster")
ATTEMPTS_FILE = ".sweep_attempts.jsonl"   # one line per attempt at a run: token, host, pid, time
LOG_FILE = "sweep.log"                    # a local-pool run's stdout/stderr
ERROR_FILE = "sweep_error.log"            # traceback of an unexpected error in a run
MAX_RUNS = 10000
RETRIES = 1                               # a run whose worker dies is retried this many times

# Cost model of the dry run (issue 4): ~1.0e6 particle-steps/s on 2 threads at dx/h = 0.5
# (44 lattice neighbours), ~5x slower per particle-step at dx/h = 0.222 (248 neighbours):
# seconds per particle-step per thread = (NB_OFFSET + neighbours) / (NB_OFFSET + 44) / RATE.
RATE_PER_THREAD = 5.0e5
NB_OFFSET = 7.0
UMAX_FACTOR = 0.09   # max |u| ~ 0.09 sqrt(gH) eps / 0.1 (0.0888 at eps 0.1: docs/method.md §2.1)

STATUS_DONE = ("finished",)
STATUS_FAILED = ("failed", "unstable", "lost")


class SweepError(CaseError):
    """A user error in a sweep file or its use; the message is one line."""


# ================================================================= the sweep file


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its directory name, swept parameters and validated case."""

    name: str
    params: dict
    case: Case
    case_yaml: str
    run_dir: Path


@dataclass
class Sweep:
    """A parsed sweep: its name, output directory and the expanded runs (in sweep order)."""

    name: str
    out: Path
    runs: list[RunSpec]
    keys: list[str]                 # swept keys, in naming order
    source: Optional[str] = None    # the sweep file, when read from one
    base: Optional[str] = None      # the base case file, when given as a path
    overrides: list[str] = field(default_factory=list)
    cluster: dict = field(default_factory=dict)   # the file's cluster: job settings (sphcli.cluster)


def _suggest(key: Any, valid: Iterable[str]) -> str:
    valid = list(valid)
    if isinstance(key, str):
        m = difflib.get_close_matches(key, valid, n=1)
        if m:
            return f"did you mean '{m[0]}'?"
    return "allowed keys: " + ", ".join(valid)


def _check_key(key: Any, where: str) -> str:
    """Check a dotted case key (physics.Re) by setting it on a scratch dict."""
    if not isinstance(key, str):
        raise SweepError(f"{where}: key {_show(key)} is not allowed; keys are dotted case keys "
                         "such as physics.Re")
    if key == "name":
        raise SweepError(f"{where}.name: the case name cannot be set here; each run is named "
                         "from its swept parameters")
    try:
        set_key({}, key, None)
    except CaseError as exc:
        raise SweepError(f"{where}.{exc}") from None
    if "." not in key:
        raise SweepError(f"{where}.{key}: is a whole section; name one key, e.g. physics.Re")
    return key


def _is_scalar(v: Any) -> bool:
    return v is None or isinstance(v, (bool, int, float, str))


def _value_list(values: Any, where: str) -> list:
    if not isinstance(values, list):
        raise SweepError(f"{where}: {_show(values)} is not allowed; must be a list of values, "
                         "e.g. [500, 5000]")
    if not values:
        raise SweepError(f"{where}: the list is empty; give at least one value")
    for v in values:
        if not _is_scalar(v):
            raise SweepError(f"{where}: {_show(v)} is not allowed; each value must be a single "
                             "number, string or boolean")
    return values


def _no_repeats(tuples: list[tuple], where: str):
    seen = set()
    for t in tuples:
        key = tuple((type(x).__name__ if isinstance(x, bool) else "", x) for x in t)
        if key in seen:
            shown = t[0] if len(t) == 1 else t
            raise SweepError(f"{where}: {_show(shown)} is listed twice")
        seen.add(key)


def _parse_file_overrides(raw: Any, where: str) -> list[tuple[str, Any]]:
    if raw is None:
        return []
    pairs: list[tuple[str, Any]] = []
    if isinstance(raw, dict):
        items = list(raw.items())
    elif isinstance(raw, list):
        items = []
        for text in raw:
            try:
                items.append(_parse_override(text))
            except CaseError as exc:
                raise SweepError(f"{where}: {exc}") from None
    else:
        raise SweepError(f"{where}: {_show(raw)} is not allowed; must be a mapping of case keys "
                         "(physics.Re: 1000) or a list of key=value strings")
    for key, value in items:
        pairs.append((_check_key(key, where), value))
    return pairs


def _load_base(raw: Any, where: str, base_dir: Path) -> tuple[dict, Optional[str]]:
    """The base case as a validated plain dict, and its path when it came from a file."""
    if raw is None:
        return Case().model_dump(), None
    if isinstance(raw, str):
        path = Path(raw).expanduser()
        if not path.is_absolute():
            path = base_dir / path
        try:
            return load_case(path).model_dump(), str(path)
        except CaseError as exc:
            raise SweepError(f"{where}: base: {exc}") from None
    if isinstance(raw, dict):
        try:
            return case_from_dict(raw).model_dump(), None
        except CaseError as exc:
            raise SweepError(f"{where}: base.{exc}") from None
    raise SweepError(f"{where}: base: {_show(raw)} is not allowed; give a case file path or an "
                     "inline case mapping")


def sweep_from_dict(d: Any, where: str = "<sweep>", base_dir: str | Path = ".",
                    overrides: Iterable[str] = (), out: str | Path | None = None,
                    default_name: str = "sweep") -> Sweep:
    """Validate a sweep mapping (as read from YAML) and expand it into its runs.

    `overrides` are 'key=value' strings applied to every run (the CLI's --set); `out` replaces
    the file's output directory. Every problem is a SweepError with a one-line message.
    """
    if isinstance(overrides, str):
        overrides = [overrides]
    overrides = list(overrides)
    if d is None:
        d = {}
    if not isinstance(d, dict):
        raise SweepError(f"{where}: {_show(d)} is not allowed; a sweep file is a mapping with "
                         f"keys {', '.join(SWEEP_KEYS)}")
    for key in d:
        if key not in SWEEP_KEYS:
            if key in ("physics", "discretization", "time", "output", "solver"):
                raise SweepError(f"{where}: {key}: not a sweep key; case settings go under base: "
                                 "or overrides:")
            raise SweepError(f"{where}: {_show(key) if not isinstance(key, str) else key}: "
                             f"unknown key; {_suggest(key, SWEEP_KEYS)}")

    name = d.get("name", default_name)
    if not isinstance(name, str) or not re.match(NAME_PATTERN, name) or len(name) > 100:
        raise SweepError(f"{where}: name: {_show(name)} is not allowed; use letters, digits, "
                         "'_', '.', '-' (at most 100 characters)")

    base, base_path = _load_base(d.get("base"), where, Path(base_dir))
    file_over = _parse_file_overrides(d.get("overrides"), f"{where}: overrides")

    # dimensions of the product: each axis one, each zip group one
    dims: list[tuple[tuple[str, ...], list[tuple]]] = []
    owner: dict[str, str] = {}

    def claim(key: str, place: str):
        if key in owner:
            raise SweepError(f"{where}: {place}.{key}: also swept under {owner[key]}; "
                             "a key can be swept only once")
        owner[key] = place

    axes = d.get("axes")
    if axes is not None:
        if not isinstance(axes, dict):
            raise SweepError(f"{where}: axes: {_show(axes)} is not allowed; must be a mapping of "
                             "case keys to lists of values")
        for key, values in axes.items():
            _check_key(key, f"{where}: axes")
            claim(key, "axes")
            vals = _value_list(values, f"{where}: axes.{key}")
            tuples = [(v,) for v in vals]
            _no_repeats(tuples, f"{where}: axes.{key}")
            dims.append(((key,), tuples))

    zips = d.get("zip")
    if zips is not None:
        groups = [zips] if isinstance(zips, dict) else zips
        if not isinstance(groups, list):
            raise SweepError(f"{where}: zip: {_show(zips)} is not allowed; must be a list of "
                             "groups, each a mapping of case keys to equal-length lists")
        for gi, group in enumerate(groups):
            place = f"zip[{gi}]"
            if not isinstance(group, dict) or not group:
                raise SweepError(f"{where}: {place}: {_show(group)} is not allowed; must be a "
                                 "mapping of case keys to equal-length lists")
            keys, cols = [], []
            for key, values in group.items():
                _check_key(key, f"{where}: {place}")
                claim(key, place)
                keys.append(key)
                cols.append(_value_list(values, f"{where}: {place}.{key}"))
            lengths = {len(c) for c in cols}
            if len(lengths) > 1:
                shown = ", ".join(f"{k}: {len(c)}" for k, c in zip(keys, cols))
                raise SweepError(f"{where}: {place}: the lists have different lengths ({shown}); "
                                 "keys in a zip group move together and need equal lengths")
            tuples = list(zip(*cols))
            _no_repeats(tuples, f"{where}: {place}")
            dims.append((tuple(keys), tuples))

    for key, _v in file_over:
        if key in owner:
            raise SweepError(f"{where}: overrides.{key}: is swept under {owner[key]}; "
                             "set it in one place")
    for text in overrides:
        try:
            key, _value = _parse_override(text)
        except CaseError as exc:
            raise SweepError(f"--set: {exc}") from None
        if key in owner:
            raise SweepError(f"--set {text}: {key} is swept by {where} ({owner[key]}); "
                             "a swept key cannot be overridden")

    n_runs = math.prod(len(v) for _k, v in dims) if dims else 1
    if n_runs > MAX_RUNS:
        raise SweepError(f"{where}: the sweep has {n_runs} runs; at most {MAX_RUNS} are allowed")

    out_raw = d.get("out")
    if out is not None:
        out_dir = Path(out)
    elif out_raw is None:
        out_dir = Path("runs") / name
    elif isinstance(out_raw, str) and out_raw.strip():
        out_dir = Path(out_raw).expanduser()
    else:
        raise SweepError(f"{where}: out: {_show(out_raw)} is not allowed; must be a directory path")

    from .cluster_options import validate_section

    cluster = validate_section(d.get("cluster"), where)
    keys = [k for ks, _v in dims for k in ks]
    runs: list[RunSpec] = []
    names: dict[str, dict] = {}
    for combo in itertools.product(*[v for _k, v in dims]):
        params = {k: v for (ks, _vals), tup in zip(dims, combo) for k, v in zip(ks, tup)}
        rname = run_name(params) if dims else (base.get("name") or "base")
        if rname in names:
            raise SweepError(f"{where}: runs {_show(names[rname])} and {_show(params)} get the same "
                             f"directory name {rname}; make the values distinct")
        names[rname] = params
        data = copy.deepcopy(base)
        data["name"] = rname[:100]
        try:
            for key, value in file_over:
                set_key(data, key, value)
            for key, value in params.items():
                set_key(data, key, value)
            case = case_from_dict(data, overrides)
        except CaseError as exc:
            raise SweepError(f"{where}: run {rname}: {exc}") from None
        runs.append(RunSpec(rname, params, case, case_to_yaml(case), out_dir / rname))
    return Sweep(name=name, out=out_dir, runs=runs, keys=keys, source=None, base=base_path,
                 overrides=[f"{k}={json.dumps(clean(v))}" for k, v in file_over] + overrides,
                 cluster=cluster)


def load_sweep(path: str | Path, overrides: Iterable[str] = (), out: str | Path | None = None) -> Sweep:
    """Read and expand a sweep file; every problem is a SweepError with a one-line message."""
    where = str(path)
    p = Path(path)
    text = read_text_file(p, "sweep file", SweepError)
    try:
        d = _parse_yaml(text, where, "sweep file")
    except CaseError as exc:
        raise SweepError(str(exc)) from None
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", p.stem).lstrip(".-") or "sweep"
    sw = sweep_from_dict(d, where, p.parent, overrides, out, default_name=stem)
    sw.source = str(p.resolve())
    return sw


# ================================================================= run state, estimates


def run_state(run_dir: Path, case_yaml: str) -> tuple[str, str]:
    """What a sweep must do with a run directory: ('new' | 'finished' | 'resume' | 'conflict', note)."""
    from .runfile import CHECKPOINT_FILE, RUN_FILE, RunFileError, open_run

    run_dir = Path(run_dir)
    if not (run_dir / RUN_FILE).exists():
        return "new", ""
    try:
        run = open_run(run_dir)
    except RunFileError as exc:
        return "conflict", str(exc)
    if run.case_yaml != case_yaml:
        return "conflict", (f"{run_dir}: holds a run of a different case (did the sweep file or "
                            "its base change?); move that directory away to rerun it")
    status = str(run.attrs.get("status", ""))
    if status == "finished":
        return "finished", ""
    if not (run_dir / CHECKPOINT_FILE).exists():
        return "new", f"{status}, no checkpoint"
    try:
        import h5py

        with h5py.File(run_dir / CHECKPOINT_FILE, "r") as f:
            step = int(f["checkpoint"].attrs["step"])
    except (OSError, KeyError, ValueError):
        return "resume", status
    return "resume", f"{status} at step {step}"


def lattice_neighbours(dx_h: float) -> int:
    """Lattice points within the support 0 < r < 2h of a point of a square lattice of spacing dx."""
    r = 2.0 / dx_h
    m = int(math.floor(r))
    return sum(1 for i in range(-m, m + 1) for j in range(-m, m + 1)
               if (i or j) and i * i + j * j < r * r * (1 - 1e-12))


def estimate_run(case: Case, threads: int = 2) -> dict:
    """Particles, neighbours, time steps and wall-time estimate of one run (cost model above)."""
    from .solver.constants import constants_from_case, time_step

    p = case.physics
    c = constants_from_case(case)
    umax = UMAX_FACTOR * math.sqrt(p.g * p.H) * p.epsilon / 0.1
    dt = time_step(c, case.time.cfl, umax)
    n_snap = int(math.floor(case.time.periods / case.output.snapshot_every + 1e-9))
    steps = int(math.ceil(case.t_end / dt - 1e-9)) + n_snap
    nb = lattice_neighbours(case.discretization.dx_h)
    ps = case.n_fluid * steps
    per = (NB_OFFSET + nb) / (NB_OFFSET + 44.0) / (RATE_PER_THREAD * max(1, threads))
    return dict(n_fluid=case.n_fluid, neighbours=nb, steps=steps, dt=dt,
                particle_steps=float(ps), seconds=ps * per)


def schedule_makespan(seconds: list[float], slots: int) -> float:
    """Wall time of running jobs of these lengths, longest first (as run_sweep orders them),
    on `slots` parallel slots, each job on the slot that frees first."""
    if not seconds:
        return 0.0
    free = [0.0] * max(1, slots)
    for s in sorted(seconds, reverse=True):
        i = min(range(len(free)), key=free.__getitem__)
        free[i] += s
    return max(free)


def available_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


# ================================================================= running one run (in a worker)


def _one_line(text: str, limit: int = 400) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _record_attempt(run_dir: Path, token: str) -> int:
    """Append this attempt to RUN_DIR/.sweep_attempts.jsonl; return the attempt number in this sweep."""
    path = Path(run_dir) / ATTEMPTS_FILE
    line = json.dumps(dict(token=token, host=socket.gethostname(), pid=os.getpid(),
                           time=time.time())) + "\n"
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line.encode())
    finally:
        os.close(fd)
    return len(read_attempts(run_dir, token))


def read_attempts(run_dir: Path, token: str | None = None) -> list[dict]:
    """The attempts recorded in a run directory (of one sweep invocation when `token` is given)."""
    path = Path(run_dir) / ATTEMPTS_FILE
    out = []
    try:
        with open(path) as fh:
            for line in fh:
                try:
                    rec = json.loads(line)
                except ValueError:
                    continue
                if token is None or rec.get("token") == token:
                    out.append(rec)
    except OSError:
        pass
    return out


def _set_numba_threads(threads: int):
    """Use `threads` numba threads here; sizes numba's pool too when numba is not yet imported."""
    if threads and threads > 0:
        import sys

        if "numba" not in sys.modules:
            os.environ.setdefault("NUMBA_NUM_THREADS", str(threads))
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


def finished_summary(run_dir: Path) -> dict:
    """The summary of a finished run read back from its run.h5 (and summary.json where fresh)."""
    from .runfile import open_run

    run = open_run(run_dir)
    a = run.attrs
    ek = run.energy.get("Ek")
    out = dict(status=str(a.get("status", "")), n_fluid=a.get("n_fluid"), steps=a.get("steps"),
               total_wall_time=a.get("wall_time"),
               ek_ratio=float(ek[-1] / ek[0]) if ek is not None and len(ek) and ek[0] > 0 else None)
    return clean(out)


def _metrics(run_dir: Path) -> dict:
    """The report's per-run figures (beta ratios, budget, noise, clustering), computed and cached
    in RUN_DIR/summary.json (sphcli.analysis.summary)."""
    from .analysis.summary import METRIC_KEYS, cached_run_summary

    s = cached_run_summary(run_dir)
    return {k: s.get(k) for k in METRIC_KEYS}


def _cached_metrics(run_dir: Path) -> dict | None:
    """The report metrics of a run from its fresh summary.json, else None (nothing computed)."""
    try:
        from .analysis.summary import METRIC_KEYS, read_cached_summary

        s = read_cached_summary(run_dir)
    except Exception:
        return None
    return None if s is None else {k: s.get(k) for k in METRIC_KEYS}


def execute_run(task: dict, should_stop: Callable[[], bool] | None = None, progress=None) -> dict:
    """Run (or resume, or skip when finished) the run of `task`; never raises for a run's own
    failure: the returned summary's status is finished, interrupted, unstable, failed or pending.

    task: name, run_dir, case_yaml, threads (0: numba's default), token (this sweep invocation),
    stop_file (polled; when it exists the run checkpoints and stops), analyse (compute the
    report metrics after a finished run).
    """
    t0 = time.time()
    run_dir = Path(task["run_dir"])
    base = dict(name=task["name"], host=socket.gethostname(), pid=os.getpid(),
                threads=task.get("threads", 0), status="failed", error=None, attempt=None)
    stop_file = task.get("stop_file")
    polled = [0.0, False]

    def stop() -> bool:
        if should_stop is not None and should_stop():
            return True
        now = time.monotonic()
        if stop_file and now - polled[0] > 1.0:
            polled[0] = now
            polled[1] = os.path.exists(stop_file)
        return polled[1]

    if stop():
        return dict(base, status="pending", error="not started: the sweep was stopped")
    from .lock import RunDirLocked, run_dir_lock

    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        base["attempt"] = _record_attempt(run_dir, task.get("token", ""))
        lock = run_dir_lock(run_dir, f"sphwave sweep worker ({task['name']})").acquire()
    except RunDirLocked as exc:   # another writer (a `sphwave run`, another sweep) has it
        return dict(base, error=_one_line(exc))
    except OSError as exc:
        return dict(base, error=f"{run_dir}: cannot write ({exc.strerror or exc})")
    try:
        _set_numba_threads(int(task.get("threads") or 0))
        from .case import case_from_yaml_text
        from .errors import run_failure
        from .solver.driver import run_case

        case = case_from_yaml_text(task["case_yaml"], where=str(run_dir))
        state, note = run_state(run_dir, task["case_yaml"])
        if state == "conflict":
            return dict(base, error=note)
        if state == "finished":
            out = dict(base, **finished_summary(run_dir), skipped=True)
        else:
            vtu = None
            if case.output.vtu:
                from .export import export_snapshot_vtu as vtu
            try:
                s = run_case(case, run_dir, resume=True, progress=progress, should_stop=stop,
                             case_yaml=task["case_yaml"], vtu_export=vtu)
            except Exception as exc:
                failure = run_failure(exc, case, run_dir)
                if failure is None:
                    raise
                status, message = failure
                return dict(base, status=status, error=_one_line(message), wall_time=time.time() - t0)
            out = dict(base, **finished_summary(run_dir), skipped=False,
                       wall_time=s.wall_time, resumed_from_step=s.resumed_from_step,
                       particle_steps_per_s=s.particle_steps_per_s)
        out["error"] = None
        if task.get("analyse", True):
            try:
                out["metrics"] = _metrics(run_dir)
            except Exception as exc:  # the run is fine; only its analysis failed
                out["metrics"] = {}
                out["analysis_error"] = _one_line(f"{type(exc).__name__}: {exc}")
        return clean(out)
    except Exception as exc:
        try:
            (run_dir / ERROR_FILE).write_text(traceback.format_exc())
        except OSError:
            pass
        return dict(base, error=_one_line(f"{type(exc).__name__}: {exc} (traceback in "
                                          f"{run_dir / ERROR_FILE})"), wall_time=time.time() - t0)
    finally:
        lock.release()


# ================================================================= executors


def _died_summary(task: dict, reason: str, attempts: int) -> dict:
    return dict(name=task["name"], status="lost", attempt=attempts,
                error=f"{reason}; gave up after {attempts} attempts")


class LocalPool:
    """At most `jobs` runs at a time, each in a fresh process started with 'spawn' (numba's
    OpenMP/TBB layers and fork do not mix), NUMBA_NUM_THREADS set before numba is imported.
    A process that dies without a result (killed, out of memory) is retried once."""

    kind = "local"

    def __init__(self, jobs: int = 1, threads: int = 0):
        self.jobs = max(1, int(jobs))
        cores = available_cores()
        self.threads = int(threads) if threads else max(1, cores // self.jobs)
        self.slots = self.jobs

    def describe(self) -> str:
        return f"local pool, {self.jobs} job(s) x {self.threads} thread(s)"

    def threads_for(self, case: Case) -> int:
        t = case.solver.threads
        return min(t, self.threads) if t else self.threads

    def start(self):
        pass

    def close(self):
        pass

    def run(self, tasks: list[dict], on_event: Callable, stop: Callable[[], bool]):
        import multiprocessing as mp
        from multiprocessing.connection import wait

        ctx = mp.get_context("spawn")
        queue = deque(tasks)
        running: list[dict] = []
        attempts: dict[str, int] = {}
        stopping = False
        try:
            while queue or running:
                if not stopping and stop():
                    stopping = True
                    for r in running:
                        if r["proc"].is_alive():
                            r["proc"].terminate()   # SIGTERM: the run checkpoints and stops
                    while queue:
                        t = queue.popleft()
                        on_event("done", t["name"], dict(name=t["name"], status="pending",
                                                         error="not started: the sweep was stopped"))
                while not stopping and queue and len(running) < self.jobs:
                    task = queue.popleft()
                    attempts[task["name"]] = attempts.get(task["name"], 0) + 1
                    parent, child = ctx.Pipe(duplex=False)
                    proc = ctx.Process(target=_local_child, args=(task, child),
                                       name=f"sphwave-{task['name']}", daemon=False)
                    proc.start()
                    child.close()
                    running.append(dict(proc=proc, conn=parent, task=task, result=None))
                    on_event("start", task["name"], dict(attempt=attempts[task["name"]], pid=proc.pid))
                if not running:
                    continue
                wait([r["conn"] for r in running] + [r["proc"].sentinel for r in running], timeout=0.5)
                for r in list(running):
                    alive = r["proc"].is_alive()
                    try:
                        while r["conn"].poll():
                            kind, data = r["conn"].recv()
                            if kind == "progress":
                                on_event("progress", r["task"]["name"], dict(fraction=data))
                            elif kind == "done":
                                r["result"] = data
                    except (EOFError, OSError):
                        pass
                    if alive:
                        continue
                    r["proc"].join()
                    r["conn"].close()
                    running.remove(r)
                    task, name = r["task"], r["task"]["name"]
                    if r["result"] is not None:
                        r["result"]["attempt"] = attempts[name]
                        on_event("done", name, r["result"])
                        continue
                    code = r["proc"].exitcode
                    reason = (f"worker process died (signal {-code})" if code is not None and code < 0
                              else f"worker process died (exit code {code})")
                    if stopping:
                        on_event("done", name, dict(name=name, status="interrupted",
                                                    error=reason + " while the sweep was stopping"))
                    elif attempts[name] <= RETRIES:
                        on_event("retry", name, dict(reason=reason, attempt=attempts[name] + 1))
                        queue.appendleft(task)
                    else:
                        on_event("done", name, _died_summary(task, reason, attempts[name]))
        except BaseException:
            for r in running:   # a second Ctrl-C, or an error here: leave no orphans
                if r["proc"].is_alive():
                    r["proc"].kill()
                r["proc"].join(5)
            raise


def _local_child(task: dict, conn):
    """Entry point of a local-pool process: output to RUN_DIR/sweep.log, SIGINT/SIGTERM stop the
    run at the end of the step (checkpoint written), the summary goes back through `conn`."""
    import signal

    threads = int(task.get("threads") or 0)
    if threads:
        os.environ["NUMBA_NUM_THREADS"] = str(threads)
    flag = [False]

    def handle(_signum, _frame):
        flag[0] = True

    signal.signal(signal.SIGINT, handle)
    signal.signal(signal.SIGTERM, handle)
    try:
        Path(task["run_dir"]).mkdir(parents=True, exist_ok=True)
        fd = os.open(Path(task["run_dir"]) / LOG_FILE, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        os.write(fd, f"--- {_dt.datetime.now().isoformat(timespec='seconds')} pid {os.getpid()}\n".encode())
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        os.close(fd)
    except OSError:
        pass
    last = [0.0]

    def progress(sim, t_end):
        now = time.monotonic()
        if now - last[0] >= 0.5:
            last[0] = now
            try:
                conn.send(("progress", float(sim.t / t_end)))
            except (OSError, ValueError):
                pass

    parent = os.getppid()   # the sweep killed (kill -9, OOM): checkpoint and stop, as on SIGTERM

    try:
        result = execute_run(task, should_stop=lambda: flag[0] or os.getppid() != parent,
                             progress=progress)
    except BaseException as exc:  # pragma: no cover - execute_run catches what it can
        result = dict(name=task["name"], status="failed", error=_one_line(f"{type(exc).__name__}: {exc}"))
    try:
        conn.send(("done", result))
        conn.close()
    except OSError:   # nobody is listening any more
        pass


def _dask_task(task: dict) -> dict:
    """What a Dask worker runs: one run, its summary back to the client."""
    threads = int(task.get("threads") or 0)
    if not threads:
        try:
            from distributed import get_worker

            w = get_worker()
            nthreads = getattr(getattr(w, "state", None), "nthreads", None) or getattr(w, "nthreads", 1)
            threads = max(1, available_cores() // max(1, int(nthreads)))
        except Exception:
            threads = 0
        task = dict(task, threads=threads)
    return execute_run(task)


class ExecutorError(Exception):
    """The executor cannot be used (no scheduler at the address...); one-line message."""


class DaskExecutor:
    """Runs on Dask distributed: an existing scheduler (`scheduler='tcp://host:port'`) or a
    LocalCluster of `local_workers` one-thread worker processes. Workers must share the sweep's
    output directory (a shared file system) and have sphwave installed; only the small task and
    summary dicts travel. A worker lost while running a run: the scheduler reruns the run on
    another worker (once for the LocalCluster: allowed-failures = 1; the cluster's own setting
    for an existing scheduler), resuming from its checkpoint."""

    kind = "dask"

    def __init__(self, scheduler: str | None = None, local_workers: int | None = None,
                 threads: int = 0):
        if (scheduler is None) == (local_workers is None):
            raise ValueError("give exactly one of scheduler, local_workers")
        self.scheduler = scheduler
        self.local_workers = local_workers
        self.threads_opt = int(threads or 0)
        self.client = None
        self.cluster = None
        self.slots = local_workers or 0
        self.threads = self.threads_opt or (max(1, available_cores() // local_workers)
                                            if local_workers else 0)

    def describe(self) -> str:
        where = self.scheduler or f"LocalCluster of {self.local_workers} worker(s)"
        th = (f"{self.threads} thread(s) per run" if self.threads
              else "threads per run: cores / worker threads on each host")
        return f"Dask ({where}), {th}"

    def threads_for(self, case: Case) -> int:
        t = case.solver.threads
        if self.threads:
            return min(t, self.threads) if t else self.threads
        return t

    def start(self):
        import logging

        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:
            raise ExecutorError("Dask is not installed; pip install 'dask[distributed]'") from None
        try:
            if self.local_workers:
                with dask.config.set({"distributed.scheduler.allowed-failures": RETRIES,
                                      "distributed.scheduler.worker-saturation": 1.0}):
                    self.cluster = LocalCluster(
                        n_workers=self.local_workers, threads_per_worker=1, processes=True,
                        dashboard_address=None, silence_logs=logging.ERROR,
                        env={"NUMBA_NUM_THREADS": str(self.threads)})
                self.client = Client(self.cluster)
            else:
                self.client = Client(self.scheduler, timeout=10)
                self.slots = sum(self.client.nthreads().values())
                if not self.threads_opt:
                    self.threads = self._threads_per_run()
        except (OSError, TimeoutError, ValueError) as exc:
            self.close()
            target = self.scheduler or "a LocalCluster"
            raise ExecutorError(f"cannot connect to {target}: {_one_line(exc, 200)}") from None

    def _threads_per_run(self) -> int:
        """Numba threads per run on an existing cluster: on every host, cores / worker threads
        there (so that runs on one host never oversubscribe it); 1 when that cannot be learnt."""
        try:
            workers = self.client.scheduler_info()["workers"]
            cores = self.client.run(available_cores)
        except Exception:
            return 1
        hosts: dict[str, list] = {}
        for addr, w in workers.items():
            h = hosts.setdefault(w.get("host", addr), [0, cores.get(addr, 1)])
            h[0] += int(w.get("nthreads", 1))
        return max(1, min((c // max(1, n) for n, c in hosts.values()), default=1))

    def close(self):
        for obj in (self.client, self.cluster):
            if obj is not None:
                try:
                    obj.close()
                except Exception:
                    pass
        self.client = self.cluster = None

    def run(self, tasks: list[dict], on_event: Callable, stop: Callable[[], bool]):
        try:
            from distributed import KilledWorker
        except ImportError:  # pragma: no cover
            from distributed.scheduler import KilledWorker

        futures = {}
        for t in tasks:
            f = self.client.submit(_dask_task, t, key=f"sphwave-{t['name']}-{t['token'][:8]}",
                                   pure=False, retries=0)
            futures[f] = t
        pending = set(futures)
        seen: dict[str, int] = {}

        def check_attempts(t: dict) -> int:
            """Report starts and retries (attempts after a lost worker) from the attempt records."""
            n = len(read_attempts(t["run_dir"], t["token"]))
            if n > seen.get(t["name"], 0):
                if seen.get(t["name"], 0) > 0 or n > 1:
                    on_event("retry", t["name"], dict(reason="Dask worker lost", attempt=n))
                on_event("start", t["name"], dict(attempt=n))
                seen[t["name"]] = n
            return n

        try:
            self._wait(futures, pending, check_attempts, on_event, stop, KilledWorker)
        except BaseException:   # a second Ctrl-C: queued runs must not start any more
            try:
                self.client.cancel(list(pending))
            except Exception:
                pass
            raise

    def _wait(self, futures, pending, check_attempts, on_event, stop, KilledWorker):
        from distributed import wait

        last_poll = 0.0
        while pending:
            now = time.monotonic()
            if now - last_poll > 0.5:
                last_poll = now
                for f in pending:
                    check_attempts(futures[f])
            stop()   # the stop file is the workers' signal; here we only keep waiting
            try:
                done, _ = wait(list(pending), timeout=0.5, return_when="FIRST_COMPLETED")
            except Exception as exc:   # timeout
                if "timeout" not in type(exc).__name__.lower() and not isinstance(exc, TimeoutError):
                    raise
                continue
            for f in done:
                pending.discard(f)
                t = futures[f]
                name = t["name"]
                n = check_attempts(t)
                if f.status == "finished":
                    res = f.result()
                    res["attempt"] = n
                elif f.status == "cancelled":
                    res = dict(name=name, status="interrupted", error="cancelled on the Dask cluster")
                else:
                    exc = f.exception()
                    if isinstance(exc, KilledWorker):
                        res = _died_summary(t, "Dask worker lost while running it (KilledWorker)",
                                            max(1, n))
                    else:
                        res = dict(name=name, status="failed", attempt=n,
                                   error=_one_line(f"{type(exc).__name__}: {exc}"))
                f.release()   # its summary is here now: a worker lost later must not rerun it
                on_event("done", name, res)


# ================================================================= the sweep


@dataclass
class SweepResult:
    sweep: Sweep
    runs: dict            # name -> manifest entry
    manifest_path: Path
    interrupted: bool = False

    @property
    def ok(self) -> bool:
        return all(r["status"] in STATUS_DONE for r in self.runs.values())

    def counts(self) -> dict:
        out: dict[str, int] = {}
        for r in self.runs.values():
            out[r["status"]] = out.get(r["status"], 0) + 1
        return out


def plan_sweep(sweep: Sweep, threads: int = 2) -> list[dict]:
    """Per run: name, params, state (new/finished/resume/conflict), note and the cost estimate."""
    rows = []
    for r in sweep.runs:
        state, note = run_state(r.run_dir, r.case_yaml)
        est = estimate_run(r.case, threads)
        rows.append(dict(name=r.name, params=r.params, state=state, note=note, **est,
                         periods=r.case.time.periods, kernel=r.case.discretization.kernel))
    return rows


def run_sweep(sweep: Sweep, executor, reporter=None, stop: Callable[[], bool] | None = None,
              analyse: bool = True) -> SweepResult:
    """Run every unfinished run of `sweep` on `executor` (LocalPool or DaskExecutor, already
    started); finished runs are skipped, stopped ones resumed from their checkpoint.

    reporter (optional) gets begin(rows, executor), event(kind, name, data) and end(result).
    stop() -> bool is polled; when true, running runs checkpoint and stop (status interrupted).
    """
    from .lock import run_dir_lock

    # one sweep at a time writes OUT/sweep.json (RunDirLocked, naming the holder, otherwise)
    with run_dir_lock(sweep.out, f"sphwave sweep {sweep.name}"):
        return _run_sweep_locked(sweep, executor, reporter, stop, analyse)


def _run_sweep_locked(sweep: Sweep, executor, reporter, stop, analyse) -> SweepResult:
    token = uuid.uuid4().hex
    stop_file = sweep.out / f".stop-{token}"
    manifest = Manifest(sweep, executor.describe(), token)
    threads = max(1, executor.threads or available_cores())
    plan = {row["name"]: row for row in plan_sweep(sweep, threads)}
    tasks = []
    for r in sweep.runs:
        p = plan[r.name]
        if p["state"] == "finished":
            try:
                s = finished_summary(r.run_dir)
            except Exception as exc:  # pragma: no cover - checked by run_state just before
                s = dict(error=str(exc))
            prev = manifest.previous.get(r.name) or {}
            if prev.get("status") == "finished":   # keep what the run's own sweep recorded
                manifest.update(r.name, **{k: v for k, v in prev.items()
                                           if k not in ("name", "dir", "params")})
            manifest.update(r.name, status="finished", skipped=True, error=None,
                            wall_time=s.get("total_wall_time"), n_fluid=s.get("n_fluid"),
                            steps=s.get("steps"), ek_ratio=s.get("ek_ratio"))
            metrics = _cached_metrics(r.run_dir)
            if metrics is not None:
                manifest.update(r.name, metrics=metrics)
        elif p["state"] == "conflict":
            manifest.update(r.name, status="failed", error=p["note"])
        else:
            manifest.update(r.name, status="pending")
            if p["note"]:
                manifest.update(r.name, note=f"resumed ({p['note']})" if p["state"] == "resume"
                                else p["note"])
            tasks.append(dict(name=r.name, run_dir=str(r.run_dir), case_yaml=r.case_yaml,
                              threads=executor.threads_for(r.case), token=token,
                              stop_file=str(stop_file), analyse=analyse))
    tasks.sort(key=lambda t: -plan[t["name"]]["seconds"])   # longest first: shorter makespan
    manifest.write()
    if reporter is not None:
        reporter.begin([plan[t["name"]] for t in tasks], list(manifest.runs.values()), executor)
    stopped = [False]

    def poll_stop() -> bool:
        if not stopped[0] and stop is not None and stop():
            stopped[0] = True
            try:
                stop_file.touch()
            except OSError:
                pass
        return stopped[0]

    def on_event(kind: str, name: str, data: dict):
        if kind == "start":
            manifest.update(name, status="running", attempts=data.get("attempt", 1), error=None)
            manifest.write()
        elif kind == "retry":
            manifest.update(name, retried=data.get("reason"), attempts=data.get("attempt"))
            manifest.write()
        elif kind == "done":
            entry = dict(status=data.get("status", "failed"), error=data.get("error"),
                         attempts=data.get("attempt") or manifest.runs[name].get("attempts"),
                         wall_time=data.get("total_wall_time", data.get("wall_time")))
            for k in ("n_fluid", "steps", "ek_ratio", "resumed_from_step", "particle_steps_per_s",
                      "host", "threads", "metrics", "analysis_error", "skipped"):
                if k in data:
                    entry[k] = data[k]
            manifest.update(name, **entry)
            manifest.write()
        if reporter is not None:
            reporter.event(kind, name, data)

    interrupted = False
    try:
        if tasks:
            executor.run(tasks, on_event, poll_stop)
    except KeyboardInterrupt:
        interrupted = True
        for r in manifest.runs.values():
            if r["status"] in ("running", "pending"):
                r["status"] = "interrupted" if r["status"] == "running" else "pending"
                r["error"] = r["error"] or "the sweep was stopped"
    finally:
        if not interrupted:   # runs still out on a cluster keep seeing it, and stop
            stop_file.unlink(missing_ok=True)
        manifest.write()
    result = SweepResult(sweep, manifest.runs, manifest.path, interrupted=interrupted or stopped[0])
    if reporter is not None:
        reporter.end(result)
    return result
