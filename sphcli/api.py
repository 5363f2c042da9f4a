"""The Python API: load a case, run it, open what it wrote.

    from sphcli.api import load_case, run_case, open_run

    case = load_case("cases/standing_wave.yaml", ["physics.Re=1000"])   # overrides as --set
    summary = run_case(case, "runs/re1000")            # the run directory's writer lock is held
    run = open_run("runs/re1000")                      # energies, snapshots, checkpoint
    print(summary.ek_ratio, run.energy["Ek"][-1])

Errors are the command line's: CaseError (bad case), RunDirectoryError (a directory holding
another run), RunDirLocked (another writer), UnstableRun; each message is one line.
"""
from __future__ import annotations

from pathlib import Path

from .case import CaseError, load_case
from .lock import RunDirLocked, run_dir_lock
from .rundir.runfile import open_run
from .solver.driver import RunDirectoryError, RunSummary
from .solver.simulation import UnstableRun

__all__ = ["load_case", "run_case", "open_run", "CaseError", "RunDirectoryError", "RunDirLocked",
           "RunSummary", "UnstableRun"]


def run_case(case, run_dir, *, resume: bool = False, overwrite: bool = False,
             progress=None) -> RunSummary:
    """Integrate `case` into `run_dir` (as `sphwave run`), holding the directory's lock."""
    from .solver import driver

    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    with run_dir_lock(run_dir, "sphcli.api.run_case"):
        return driver.run_case(case, run_dir, resume=resume, overwrite=overwrite,
                               progress=progress)
