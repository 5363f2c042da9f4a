"""The job settings of `sphwave sweep --cluster slurm|pbs` (sphcli.cluster): the keys, their
checks and one-line errors, read from `--cluster-opt key=value` and the sweep file's `cluster:`
section (the command line wins). No Dask needed; sphcli.sweep checks a file's section here.
"""
from __future__ import annotations

import re
from typing import Any, Callable

from ..case import CaseError
from .executor import RETRIES

KINDS = ("slurm", "pbs")
INSTALL_HINT = "pip install 'sphwave[hpc]'"
LOG_DIR = ".cluster-logs"   # the jobs' stdout/stderr, under the sweep's output directory


class ClusterOptionError(CaseError):
    """A bad --cluster / --cluster-opt / cluster: setting; the message is one line."""


def _int(lo: int) -> Callable[[Any], int]:
    def conv(v):
        if isinstance(v, bool) or not isinstance(v, (int, str)):
            raise ValueError("must be a whole number")
        try:
            n = int(v)
        except ValueError:
            raise ValueError("must be a whole number") from None
        if n < lo:
            raise ValueError(f"must be >= {lo}")
        return n
    return conv


def _text(v):
    if isinstance(v, bool) or not isinstance(v, (str, int, float)) or not str(v).strip():
        raise ValueError("must be a non-empty string")
    return str(v).strip()


_UNITS = {"": 1, "k": 10**3, "m": 10**6, "g": 10**9, "t": 10**12,
          "ki": 2**10, "mi": 2**20, "gi": 2**30, "ti": 2**40}


def parse_memory(text: str) -> int:
    """Bytes in '16GB', '3.5GiB', '512M', '1000000' (no Dask needed); ValueError otherwise."""
    m = re.fullmatch(r"\s*(\d+(?:\.\d*)?)\s*([kmgt]i?)?b?\s*", str(text), re.IGNORECASE)
    if not m:
        raise ValueError(text)
    return int(float(m.group(1)) * _UNITS[(m.group(2) or "").lower()])


def _memory(v):
    s = _text(v)
    try:
        if parse_memory(s) <= 0:
            raise ValueError
    except ValueError:
        raise ValueError("must be an amount of memory such as 16GB or 3.5GiB") from None
    return s


def _walltime(v):
    s = _text(v)
    if not re.fullmatch(r"(\d+-)?\d+(:\d{1,2}){0,2}", s):
        raise ValueError("must be a time such as 04:00:00, 90 (minutes) or 1-12:00:00")
    return s


def _lines(v):
    items = v if isinstance(v, list) else [v]
    return [_text(x) for x in items]


# key: (converter, help); list-valued keys accumulate when given more than once
OPTIONS: dict[str, tuple[Callable, str]] = {
    "queue": (_text, "partition (SLURM) or queue (PBS)"),
    "account": (_text, "account / project to charge"),
    "walltime": (_walltime, "wall-time limit of each job, e.g. 04:00:00"),
    "cores": (_int(1), "cores booked per job"),
    "memory": (_memory, "memory booked per job, e.g. 16GB"),
    "jobs": (_int(1), "most jobs at once (default: one per run to do)"),
    "runs_per_job": (_int(1), "runs at a time in one job (default 1); each gets cores/runs_per_job "
                              "threads"),
    "retries": (_int(0), f"reruns of a run whose job was lost (default {RETRIES})"),
    "interface": (_text, "network interface of the scheduler and workers, e.g. ib0"),
    "python": (_text, "python on the compute nodes (default: this one)"),
    "log_directory": (_text, f"the jobs' output files (default OUT/{LOG_DIR})"),
    "local_directory": (_text, "workers' scratch directory on the nodes"),
    "death_timeout": (_int(1), "seconds a worker outlives a vanished scheduler (default 60)"),
    "job_extra": (_lines, "an extra #SBATCH / #PBS directive (repeatable)"),
    "prologue": (_lines, "a shell line run before the worker, e.g. 'module load hdf5' "
                         "(repeatable)"),
    "resource_spec": (_text, "PBS -l resource list (default select=1:ncpus=CORES:mem=MEMORY)"),
}
LIST_KEYS = ("job_extra", "prologue")
REQUIRED = ("cores", "memory")


def _suggest(key: str) -> str:
    import difflib

    m = difflib.get_close_matches(key, OPTIONS, n=1)
    return f"did you mean '{m[0]}'?" if m else "allowed keys: " + ", ".join(OPTIONS)


def _set(opts: dict, key: Any, value: Any, where: str):
    if not isinstance(key, str) or key not in OPTIONS:
        shown = key if isinstance(key, str) else repr(key)
        raise ClusterOptionError(f"{where}{shown}: unknown cluster option; {_suggest(str(key))}")
    conv, _help = OPTIONS[key]
    try:
        v = conv(value)
    except ValueError as exc:
        raise ClusterOptionError(f"{where}{key}: {value!r} is not allowed; {exc}") from None
    if key in LIST_KEYS:
        opts[key] = opts.get(key, []) + v
    else:
        opts[key] = v


def validate_section(raw: Any, where: str) -> dict:
    """The sweep file's `cluster:` mapping, checked and converted (sphcli.sweep calls this)."""
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise ClusterOptionError(f"{where}: cluster: {raw!r} is not allowed; must be a mapping of "
                                 "cluster options, e.g. {queue: compute, cores: 16, memory: 32GB}")
    opts: dict = {}
    for k, v in raw.items():
        _set(opts, k, v, f"{where}: cluster.")
    return opts


def parse_cluster_options(kind: str | None, cli_opts: list[str], section: dict | None) -> dict:
    """The job settings: the sweep file's cluster: section, then each --cluster-opt key=value."""
    if kind is None:
        if cli_opts:
            raise ClusterOptionError("--cluster-opt goes with --cluster slurm|pbs")
        return {}
    if kind not in KINDS:
        raise ClusterOptionError(f"--cluster {kind}: unknown batch system; use one of "
                                 f"{', '.join(KINDS)}")
    opts = {k: (list(v) if isinstance(v, list) else v) for k, v in (section or {}).items()}
    given = set()
    for text in cli_opts:
        key, sep, value = text.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            raise ClusterOptionError(f"--cluster-opt {text}: give key=value, e.g. cores=16")
        if key in LIST_KEYS and key not in given:
            opts.pop(key, None)     # the command line replaces the file's list
        given.add(key)
        _set(opts, key, value, "--cluster-opt ")
    if kind != "pbs" and "resource_spec" in opts:
        raise ClusterOptionError("resource_spec: is a PBS option; with SLURM use cores, memory "
                                 "and job_extra")
    missing = [k for k in REQUIRED if k not in opts and not _jobqueue_config(kind, k)]
    if missing:
        raise ClusterOptionError(f"--cluster {kind}: say what each job books: "
                                 + " ".join(f"--cluster-opt {k}={'16' if k == 'cores' else '32GB'}"
                                            for k in missing)
                                 + " (or a cluster: section in the sweep file)")
    if "cores" not in opts:
        opts["cores"] = int(_jobqueue_config(kind, "cores"))
    if "memory" not in opts:
        opts["memory"] = str(_jobqueue_config(kind, "memory"))
    rpj = opts.get("runs_per_job", 1)
    if rpj > opts["cores"]:
        raise ClusterOptionError(f"runs_per_job {rpj}: more than the {opts['cores']} core(s) of a "
                                 "job; each run needs a core")
    return opts


def _jobqueue_config(kind: str, key: str):
    """A value from the user's dask-jobqueue configuration (~/.config/dask/jobqueue.yaml)."""
    try:
        import dask

        return dask.config.get(f"jobqueue.{kind}.{key}", None)
    except Exception:
        return None
