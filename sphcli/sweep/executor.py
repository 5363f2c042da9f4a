"""What every executor shares.

An executor (LocalPool, DaskExecutor) has `kind`, `threads` (numba threads per run, 0: decided
on each host), `slots` (runs at a time, 0: unknown), `describe()`, `threads_for(case)`,
`start()`, `close()` and `run(tasks, on_event, stop)`: it runs `execute_run` on each task and
reports on_event(kind, name, data) with kind start, progress, retry or done (data: the
RunResult); stop() is polled, the workers see the sweep's stop file.
"""
from __future__ import annotations

from .worker import RunResult, RunTask

RETRIES = 1                               # a run whose worker dies is retried this many times


class ExecutorError(Exception):
    """The executor cannot be used (no scheduler at the address...); one-line message."""


def died_summary(task: RunTask, reason: str, attempts: int) -> RunResult:
    """The result of a run whose worker died every time it was tried."""
    from ..rundir.status import SweepRunStatus

    return dict(name=task["name"], status=SweepRunStatus.LOST, attempt=attempts,
                error=f"{reason}; gave up after {attempts} attempts")
