"""`LocalPool`: the runs of a sweep in processes on this host, at most `jobs` at a time."""
from __future__ import annotations

import datetime as _dt
import os
import time
from collections import deque
from pathlib import Path
from typing import Callable

from ..case import Case
from ..rundir.layout import SWEEP_LOG_FILE
from ..rundir.status import SweepRunStatus
from .cores import available_cores
from .executor import RETRIES, died_summary
from .worker import RunTask, execute_run, one_line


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

    def run(self, tasks: list[RunTask], on_event: Callable, stop: Callable[[], bool]):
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
                        on_event("done", t["name"], dict(name=t["name"], status=SweepRunStatus.PENDING,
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
                        on_event("done", name, dict(name=name, status=SweepRunStatus.INTERRUPTED,
                                                    error=reason + " while the sweep was stopping"))
                    elif attempts[name] <= RETRIES:
                        on_event("retry", name, dict(reason=reason, attempt=attempts[name] + 1))
                        queue.appendleft(task)
                    else:
                        on_event("done", name, died_summary(task, reason, attempts[name]))
        except BaseException:
            for r in running:   # a second Ctrl-C, or an error here: leave no orphans
                if r["proc"].is_alive():
                    r["proc"].kill()
                r["proc"].join(5)
            raise


def _local_child(task: RunTask, conn):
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
        fd = os.open(Path(task["run_dir"]) / SWEEP_LOG_FILE, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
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
        result = dict(name=task["name"], status=SweepRunStatus.FAILED,
                      error=one_line(f"{type(exc).__name__}: {exc}"))
    try:
        conn.send(("done", result))
        conn.close()
    except OSError:   # nobody is listening any more
        pass
