"""`DaskExecutor`: the runs of a sweep on Dask distributed (an existing scheduler or a
LocalCluster); only the small task and result dicts travel."""
from __future__ import annotations

import time
from typing import Callable

from ..case import Case
from ..rundir.status import SweepRunStatus
from .attempts import read_attempts
from .cores import available_cores
from .executor import RETRIES, ExecutorError, died_summary
from .worker import RunResult, RunTask, execute_run, one_line


def _dask_task(task: RunTask) -> RunResult:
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
            raise ExecutorError(f"cannot connect to {target}: {one_line(exc, 200)}") from None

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

    def run(self, tasks: list[RunTask], on_event: Callable, stop: Callable[[], bool]):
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
                    res = dict(name=name, status=SweepRunStatus.INTERRUPTED,
                               error="cancelled on the Dask cluster")
                else:
                    exc = f.exception()
                    if isinstance(exc, KilledWorker):
                        res = died_summary(t, "Dask worker lost while running it (KilledWorker)",
                                            max(1, n))
                    else:
                        res = dict(name=name, status=SweepRunStatus.FAILED, attempt=n,
                                   error=one_line(f"{type(exc).__name__}: {exc}"))
                f.release()   # its summary is here now: a worker lost later must not rerun it
                on_event("done", name, res)
