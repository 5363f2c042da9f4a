"""A sweep's output directory OUT: the run directory names OUT/<run name> and the manifest
OUT/sweep.json (the sweep and every run's parameters, status, error, wall time and summary).

The sweep writes both (sphcli.sweep); the report reads them (sphcli.report). A run's name is made
of its swept keys only, in sweep order: a string value as itself, anything else as the key's last
part without underscores followed by the value, e.g. ``Re500_wendland_c2_Hdx50_dxh0.5``.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import re
from pathlib import Path
from typing import Any

MANIFEST_FILE = "sweep.json"


def _value_text(v: Any) -> str:
    """A swept value as it appears in a run name: 500.0 -> 500, 0.222, inf, on/off."""
    if isinstance(v, bool):
        return "on" if v else "off"
    if v is None:
        return "null"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if v.is_integer() and abs(v) < 1e15:
            return str(int(v))
        return repr(v).replace("+", "")
    return str(v)


def run_name_part(key: str, value: Any) -> str:
    """The part of a run name for one swept key: a string value as itself, otherwise the key's
    last part without underscores followed by the value (Re500, Hdx50, dxh0.5)."""
    label = "" if isinstance(value, str) else key.split(".")[-1].replace("_", "")
    return re.sub(r"[^A-Za-z0-9._-]+", "-", label + _value_text(value))


def run_name(params: dict) -> str:
    """The directory name of a run: its swept parameters joined by '_' (filesystem-safe)."""
    from .case import NAME_PATTERN

    name = "_".join(run_name_part(k, v) for k, v in params.items()) or "base"
    if not re.match(NAME_PATTERN, name):
        name = "run_" + name
    return name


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
            r.name: dict(name=r.name, dir=r.name, params=r.params, status="pending", error=None,
                         attempts=0, wall_time=None)
            for r in sweep.runs}

    def update(self, name: str, **fields):
        self.runs[name].update(fields)

    def write(self):
        from .atomic import write_json_atomically

        counts: dict[str, int] = {}
        for r in self.runs.values():
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        write_json_atomically(self.path, dict(
            self.head, updated=_now(), counts=counts,
            all_finished=all(r["status"] == "finished" for r in self.runs.values()),
            runs=list(self.runs.values())))
