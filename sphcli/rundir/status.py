"""The status vocabularies, each one enum whose values are the strings on disk.

`RunStatus` is what run.h5 records (root attribute `status`); `SweepRunStatus` is what a
sweep's manifest records for each of its runs. Both are `str` enums: a member equals, prints
and serialises (JSON, HDF5) as its value, so files written before them read the same.
"""
from __future__ import annotations

from enum import Enum


class _StrEnum(str, Enum):
    __str__ = str.__str__
    __format__ = str.__format__


class RunStatus(_StrEnum):
    """run.h5's status: how the run's writer last left it."""

    RUNNING = "running"
    FINISHED = "finished"
    INTERRUPTED = "interrupted"    # stopped by SIGINT/SIGTERM after writing a checkpoint
    UNSTABLE = "unstable"          # stopped by the health check; the last good state is kept


class SweepRunStatus(_StrEnum):
    """A run's status in OUT/sweep.json."""

    PENDING = "pending"
    RUNNING = "running"
    FINISHED = "finished"
    INTERRUPTED = "interrupted"
    UNSTABLE = "unstable"
    FAILED = "failed"              # the case, the run directory, a run file, memory, disk
    LOST = "lost"                  # its worker died, retries used up


FAILED_STATUSES = (SweepRunStatus.FAILED, SweepRunStatus.UNSTABLE, SweepRunStatus.LOST)
