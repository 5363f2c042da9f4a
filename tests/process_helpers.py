"""Helpers of the tests that kill processes (tests/test_cluster.py, tests/test_sweep_crash.py)."""
from __future__ import annotations

import os
from pathlib import Path

import h5py


def checkpoint_step(run_dir: Path) -> int:
    """The step of RUN_DIR/checkpoint.h5, or -1 where there is none (yet) or it is unreadable."""
    try:
        with h5py.File(Path(run_dir) / "checkpoint.h5", "r") as f:
            return int(f["checkpoint"].attrs["step"])
    except (OSError, KeyError):
        return -1


def group_alive(pgid: int) -> bool:
    """Whether a process of the process group still runs (its zombies do not count)."""
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                st = (p / "stat").read_text().rsplit(")", 1)[1].split()
            except (OSError, IndexError):
                continue
            if int(st[2]) == pgid and st[0] not in ("Z", "X"):
                return True
    return False
