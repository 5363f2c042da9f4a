"""Sweeps on a batch system (SLURM, PBS) through dask-jobqueue: `sphwave sweep FILE --cluster
slurm` with the job settings from `--cluster-opt key=value` and the sweep file's `cluster:`
section (the command line wins). Needs the `hpc` extra: pip install 'sphwave[hpc]'.

The scheduler runs in the sweep process; each batch job is one Dask worker process per run slot
(`runs_per_job`, default 1) booking `cores` cores, and every run in it gets cores / runs_per_job
numba threads. The executor keeps as many jobs as there are runs still to do (at most `jobs`):
a job that ends while runs remain (preempted, walltime, node failure) is replaced, an idle one
is given back once fewer runs remain than jobs, and every job is cancelled when the sweep ends,
fails or is stopped (Ctrl-C). A run on a lost job is rerun by the scheduler on another worker
(`retries` times, default sphcli.sweep.executor.RETRIES) and resumes from its checkpoint.
"""
from __future__ import annotations

import importlib.util
import math
import re
import threading
import time
from pathlib import Path
from typing import Any, Callable

from .cluster_options import (INSTALL_HINT, LOG_DIR, ClusterOptionError, parse_cluster_options,
                              parse_memory)
from .dask_executor import DaskExecutor
from .executor import RETRIES, ExecutorError
from .worker import one_line


JOB_GONE_S = 5.0                   # a job whose worker is gone this long has ended


def jobqueue_available() -> bool:
    return importlib.util.find_spec("dask_jobqueue") is not None


def _pbs_memory(mem: str) -> str:
    return f"{math.ceil(parse_memory(mem) / 2**20)}MB"


def cluster_kwargs(kind: str, opts: dict, out_dir: Path, name: str) -> dict:
    """Keyword arguments of dask-jobqueue's SLURMCluster / PBSCluster for these settings."""
    rpj = opts.get("runs_per_job", 1)
    kw: dict[str, Any] = dict(
        cores=rpj, processes=rpj,          # one Dask thread per run slot ...
        memory=opts["memory"],
        job_name=re.sub(r"[^A-Za-z0-9_.-]", "_", f"sphwave-{name}")[:60],
        log_directory=opts.get("log_directory") or str(Path(out_dir).resolve() / LOG_DIR),
        scheduler_options=dict(dashboard_address=None),
    )
    for k in ("queue", "account", "walltime", "interface", "python", "local_directory",
              "death_timeout"):
        if k in opts:
            kw[k] = opts[k]
    if opts.get("job_extra"):
        kw["job_extra_directives"] = list(opts["job_extra"])
    if opts.get("prologue"):
        kw["job_script_prologue"] = list(opts["prologue"])
    if kind == "slurm":
        kw["job_cpu"] = opts["cores"]      # ... but the job books every core
    else:
        kw["resource_spec"] = opts.get("resource_spec") or \
            f"select=1:ncpus={opts['cores']}:mem={_pbs_memory(opts['memory'])}"
    return kw


def _scheduler_view(dask_scheduler=None):
    """(tasks not yet done, {worker name: tasks it is running}), read on the scheduler."""
    todo = sum(1 for ts in dask_scheduler.tasks.values()
               if ts.state not in ("memory", "erred", "forgotten", "released"))
    workers = {str(ws.name): len(ws.processing) for ws in dask_scheduler.workers.values()}
    return todo, workers


class JobQueueExecutor(DaskExecutor):
    """DaskExecutor on a dask-jobqueue cluster that it starts, keeps sized to the runs still to
    do, and shuts down (every job cancelled) in close()."""

    kind = "dask"

    def __init__(self, batch: str, opts: dict, out_dir: Path, sweep_name: str = "sweep",
                 threads: int = 0, n_runs: int = 0):
        super().__init__(scheduler=f"{batch} jobs", threads=threads)
        self.batch, self.opts = batch, dict(opts)
        self.out_dir, self.sweep_name = Path(out_dir), sweep_name
        self.runs_per_job = int(opts.get("runs_per_job", 1))
        per_run = max(1, int(opts["cores"]) // self.runs_per_job)
        self.threads = min(self.threads_opt, per_run) if self.threads_opt else per_run
        self.max_jobs = opts.get("jobs")
        jobs = self.max_jobs or max(1, math.ceil(n_runs / self.runs_per_job))
        self.slots = jobs * self.runs_per_job
        self.retries = int(opts.get("retries", RETRIES))
        self.events: list[str] = []          # what the keeper did (jobs replaced, given back)
        self._halt = threading.Event()
        self._keeper = None
        self._on_event = None

    def describe(self) -> str:
        o = self.opts
        where = ", ".join(f"{k} {o[k]}" for k in ("queue", "account", "walltime") if k in o)
        return (f"Dask on {self.batch.upper()} jobs of {o['cores']} core(s), {o['memory']}"
                + (f", {where}" if where else "")
                + f"; {self.runs_per_job} run(s) per job, {self.threads} thread(s) per run")

    def start(self):
        import logging

        if not jobqueue_available():
            raise ExecutorError(f"--cluster {self.batch} needs dask-jobqueue; {INSTALL_HINT}")
        import signal

        held = signal.getsignal(signal.SIGINT)
        try:
            import dask
            import dask_jobqueue
            from distributed import Client
        except ImportError as exc:
            raise ExecutorError(f"--cluster {self.batch}: {exc}; {INSTALL_HINT}") from None
        finally:   # dask_jobqueue.runner sets SIGINT to sys.exit() on import: keep the sweep's
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, held)
        cls = dask_jobqueue.SLURMCluster if self.batch == "slurm" else dask_jobqueue.PBSCluster
        kw = cluster_kwargs(self.batch, self.opts, self.out_dir, self.sweep_name)
        Path(kw["log_directory"]).mkdir(parents=True, exist_ok=True)
        try:
            with dask.config.set({"distributed.scheduler.allowed-failures": self.retries,
                                  "distributed.scheduler.worker-saturation": 1.0}):
                self.cluster = cls(silence_logs=logging.ERROR, **kw)
            self.client = Client(self.cluster, timeout=30)
        except (OSError, TimeoutError, ValueError, RuntimeError) as exc:
            self.close()
            raise ExecutorError(f"cannot start the {self.batch.upper()} cluster: "
                                f"{one_line(exc, 300)}") from None

    def job_script(self) -> str:
        return self.cluster.job_script() if self.cluster is not None else ""

    # ---------------------------------------------------------------- sizing the cluster

    def _target(self, todo: int) -> int:
        n = math.ceil(todo / self.runs_per_job)
        return min(n, self.max_jobs) if self.max_jobs else n

    def _note(self, text: str):
        self.events.append(text)
        if self._on_event is not None:
            try:
                self._on_event("cluster", "", dict(message=text))
            except Exception:
                pass

    def _job_of(self, worker_name: str) -> str:
        """The job (worker_spec name) a worker belongs to: 'name' or 'name-i' with processes > 1."""
        spec = self.cluster.worker_spec
        if worker_name in spec:
            return worker_name
        base = worker_name.rsplit("-", 1)[0]
        return base if base in spec else worker_name

    def keep(self, seen: dict) -> None:
        """One look at the cluster: replace jobs that ended, give back idle ones, and scale to
        the runs not yet done. `seen`: job name -> when its worker was last connected."""
        c = self.cluster
        todo, workers = self.client.run_on_scheduler(_scheduler_view)
        now = time.monotonic()
        busy: dict[str, int] = {}
        for wname, n in workers.items():
            job = self._job_of(wname)
            busy[job] = busy.get(job, 0) + n
            seen[job] = now
        job_ids = {n: getattr(w, "job_id", None) for n, w in list(c.workers.items())}
        spec = list(c.worker_spec)
        remove = []
        for name in spec:   # its worker came and went (a nanny restart takes a second or two)
            if name in seen and name not in busy and now - seen[name] > JOB_GONE_S:
                remove.append(name)
                if todo:
                    self._note(f"job {job_ids.get(name) or name} ended while {todo} run(s) remain; "
                               "submitting a replacement")
        left = [n for n in spec if n not in remove]
        target = self._target(todo)
        if len(left) > target:
            queued = [n for n in left if n not in seen]            # not started yet
            idle = [n for n in left if busy.get(n) == 0]
            for name in (queued + idle)[: len(left) - target]:
                remove.append(name)
                if todo:
                    self._note(f"job {job_ids.get(name) or name} given back: {todo} run(s) "
                               f"remain for {target} job(s)")
        if remove or len(left) < target:
            from distributed.utils import sync

            sync(c.loop, self._apply, remove, target, callback_timeout=60)

    async def _apply(self, remove: list, target: int):
        """On the cluster's event loop: drop these jobs (retired, then cancelled) and top the
        cluster up to `target` jobs."""
        c = self.cluster
        for name in remove:
            c.worker_spec.pop(name, None)
        # a new job needs a name never used: SpecCluster would reuse a removed one (its counter
        # only moves past names still in the spec), and a reused name starts no job
        used = [int(n.rsplit("-", 1)[1]) for n in list(c.workers) + list(c.worker_spec) + remove
                if str(n).rsplit("-", 1)[-1].isdigit()]
        c._i = max([c._i] + [u + 1 for u in used])
        if len(c.worker_spec) < target:
            c.scale(jobs=target)
        else:
            c.scale(jobs=len(c.worker_spec))    # only closes what left the spec

    def _keep_loop(self):
        seen: dict = {}
        while not self._halt.wait(1.0):
            try:
                self.keep(seen)
            except Exception as exc:   # the sweep goes on; the next look may succeed
                self.events.append(f"keeper: {one_line(exc, 200)}")

    def run(self, tasks: list[dict], on_event: Callable, stop: Callable[[], bool]):
        self._on_event = on_event
        self.cluster.scale(jobs=self._target(len(tasks)))
        self._halt.clear()
        self._keeper = threading.Thread(target=self._keep_loop, name="sphwave-cluster-keeper",
                                        daemon=True)
        self._keeper.start()
        try:
            super().run(tasks, on_event, stop)
        finally:
            self._halt.set()
            self._keeper.join(10)

    def close(self):
        self._halt.set()
        if self._keeper is not None and self._keeper.is_alive():
            self._keeper.join(10)
        super().close()        # client, then the cluster: every job cancelled (scancel / qdel)


def cluster_executor(kind: str, cli_opts: list[str], sweep, threads: int = 0) -> JobQueueExecutor:
    """The executor of `sphwave sweep --cluster KIND`; ClusterOptionError for bad settings or a
    missing dask-jobqueue."""
    opts = parse_cluster_options(kind, cli_opts, getattr(sweep, "cluster", None) or {})
    if not jobqueue_available():
        raise ClusterOptionError(f"--cluster {kind} needs dask-jobqueue; {INSTALL_HINT}")
    return JobQueueExecutor(kind, opts, sweep.out, sweep.name, threads=threads,
                            n_runs=len(sweep.runs))
