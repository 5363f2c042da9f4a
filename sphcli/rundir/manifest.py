"""A sweep's manifest OUT/sweep.json: the sweep and every run's parameters, status, error,
wall time and summary. The sweep writes it (sphcli.sweep.orchestrate); the report reads it
(sphcli.report.collect); the run directories' names are sphcli.rundir.naming's.
"""
from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

from ..atomic import write_json_atomically
from .layout import MANIFEST_FILE
from .status import SweepRunStatus


def read_manifest(sweep_dir: str | Path) -> dict | None:
    """OUT/sweep.json as a dict, or None when there is none (or it is unreadable)."""
    try:
        return json.loads((Path(sweep_dir) / MANIFEST_FILE).read_text())
    except (OSError, ValueError):
        return None


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


class Manifest:
    """OUT/sweep.json: the sweep and every run's params, status, error, wall time, summary;
    rewritten atomically (sphcli.atomic) whenever a run changes state."""

    def __init__(self, sweep, executor_desc: str, token: str):
        self.path = sweep.out / MANIFEST_FILE
        self.sweep = sweep
        old = read_manifest(sweep.out) or {}
        self.created = old.get("created") or _now()
        self.head = dict(sweep=sweep.name, source=sweep.source, base=sweep.base,
                         out=str(sweep.out), swept_keys=sweep.keys, overrides=sweep.overrides,
                         executor=executor_desc, token=token, created=self.created)
        self.previous = {e.get("name"): e for e in old.get("runs") or [] if isinstance(e, dict)}
        self.runs: dict[str, dict] = {
            r.name: dict(name=r.name, dir=r.name, params=r.params, status=SweepRunStatus.PENDING, error=None,
                         attempts=0, wall_time=None)
            for r in sweep.runs}

    def update(self, name: str, **fields):
        self.runs[name].update(fields)

    def write(self):
        counts: dict[str, int] = {}
        for r in self.runs.values():
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        write_json_atomically(self.path, dict(
            self.head, updated=_now(), counts=counts,
            all_finished=all(r["status"] == SweepRunStatus.FINISHED for r in self.runs.values()),
            runs=list(self.runs.values())))
