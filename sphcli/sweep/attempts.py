"""The attempt journal RUN_DIR/.sweep_attempts.jsonl: one line per attempt at a run (token of the
sweep invocation, host, pid, time), appended by the worker, read by the executors to count
starts and retries (a lost Dask worker's run is rerun by the scheduler, not by us)."""
from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path

from ..rundir.layout import ATTEMPTS_FILE


def record_attempt(run_dir: Path, token: str) -> int:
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
