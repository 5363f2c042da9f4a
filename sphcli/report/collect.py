"""Collecting a sweep for the report: the manifest (or a stand-in made from the run directories
found) and one `Row` per run, with its summary (sphcli.analysis.summary, cached in
RUN_DIR/summary.json)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

from ..analysis.summary import cached_run_summary
from ..rundir.status import FAILED_STATUSES, RunStatus


class ReportError(Exception):
    """A report that cannot be built as asked (no sweep directory, no runs); one-line message."""


@dataclass
class Row:
    """One run in the report: manifest entry plus summary (None when the run has no run.h5)."""

    name: str
    dir: Path
    status: str
    error: Optional[str]
    params: dict
    summary: Optional[dict]
    wall_time: Optional[float] = None

    def get(self, key, default=None):
        if self.summary is not None and self.summary.get(key) is not None:
            return self.summary[key]
        short = {"kernel": "discretization.kernel", "Re": "physics.Re", "H_dx": "discretization.H_dx",
                 "dx_h": "discretization.dx_h"}.get(key)
        if short and short in self.params:
            return self.params[short]
        return default

    def metric(self, key: str, fit: str):
        if self.summary is None:
            return None
        if key in ("beta_over_lighthill", "beta_over_exact", "Re_eff"):
            fits = self.summary.get("fits") or {}
            return (fits.get(fit) or {}).get(key)
        return self.summary.get(key)


def collect(sweep_dir: str | Path, progress: Callable[[str], None] | None = None,
            refresh: bool = False) -> tuple[dict, list[Row]]:
    """The manifest (or a stand-in made from the run directories found) and one Row per run."""
    from ..rundir.layout import RUN_FILE
    from ..rundir.manifest import read_manifest
    from ..rundir.runfile import RunFileError

    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise ReportError(f"{sweep_dir}: no such directory" if not sweep_dir.exists()
                          else f"{sweep_dir}: not a directory")
    manifest = read_manifest(sweep_dir)
    if manifest is None:
        dirs = sorted(p.parent for p in sweep_dir.glob(f"*/{RUN_FILE}"))
        if (sweep_dir / RUN_FILE).exists():
            dirs = [sweep_dir]
        if not dirs:
            raise ReportError(f"{sweep_dir}: not a sweep directory (no sweep.json and no run "
                              "directories with run.h5)")
        manifest = dict(sweep=sweep_dir.name, runs=[dict(name=p.name, dir=str(p.relative_to(sweep_dir))
                                                          if p != sweep_dir else ".", params={},
                                                          status=None, error=None) for p in dirs])
    entries = manifest.get("runs") or []
    if not entries:
        raise ReportError(f"{sweep_dir}: the sweep manifest lists no runs")
    rows = []
    for e in entries:
        d = sweep_dir / str(e.get("dir") or e["name"])
        summary = None
        status = e.get("status")
        error = e.get("error")
        if (d / RUN_FILE).exists():
            if progress is not None:
                progress(e["name"])
            try:
                summary = cached_run_summary(d, refresh=refresh)
                rs = summary.get("status")
                if rs == RunStatus.FINISHED or status not in FAILED_STATUSES:
                    status = rs or status
            except RunFileError as exc:
                error = error or str(exc)
                status = status or "unreadable"
        rows.append(Row(name=e["name"], dir=d, status=status or "missing", error=error,
                        params=e.get("params") or {}, summary=summary,
                        wall_time=(summary or {}).get("wall_time") or e.get("wall_time")))
    return manifest, rows
