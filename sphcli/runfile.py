"""The run directory and its HDF5 files: writer (crash-safe) and reader.

Layout of a run directory DIR:

    DIR/run.h5                 root attrs: case (YAML), sphwave_version, created, status
                               /energy/{t, step, Ek, Ep, Ec, Em, Pnu, Wnu}   1-D float64
                               /snapshots/NNNNNN -> external link to snapshots/NNNNNN.h5
                               /checkpoint       -> external link to checkpoint.h5
                               /analysis/...     written by `sphwave analyze`
    DIR/snapshots/NNNNNN.h5    /snapshot/{x, y, u, v, rho, p, m}, attrs t, step
    DIR/checkpoint.h5          /checkpoint/{x, y, u, v, rho, m, y_init, xb, yb}, attrs

Every file is written to a temporary name, flushed to disk and renamed over the old one,
so a process killed at any moment leaves the previous complete version of each file.
h5py follows the external links transparently: f["snapshots/000003/x"] reads the array.
"""
from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path

import h5py
import numpy as np

from . import __version__

ENERGY_KEYS = ("t", "step", "Ek", "Ep", "Ec", "Em", "Pnu", "Wnu")
SNAPSHOT_KEYS = ("x", "y", "u", "v", "rho", "p", "m")
RUN_FILE = "run.h5"
CHECKPOINT_FILE = "checkpoint.h5"


class RunFileError(Exception):
    """A run file or directory that cannot be used; the message is one line."""


def snapshot_name(index: int) -> str:
    return f"{index:06d}"


def _fsync_dir(path: Path):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomically(path: Path, fill) -> None:
    """Create `path` through `fill(h5file)` on a temporary file, fsync, then rename over `path`."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with h5py.File(tmp, "w") as f:
            fill(f)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


class RunWriter:
    """Accumulates the energy series in memory and rewrites run.h5 atomically on `flush`."""

    def __init__(self, run_dir: Path, case_yaml: str):
        self.dir = Path(run_dir)
        self.case_yaml = case_yaml
        self.energy = {k: [] for k in ENERGY_KEYS}
        self.snapshots: list[tuple[int, float, int]] = []   # (index, t, step)
        self.created = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        self.status = "running"
        self.extra_attrs: dict[str, object] = {}
        (self.dir / "snapshots").mkdir(parents=True, exist_ok=True)

    # -- series -----------------------------------------------------------------------------
    def add_energy(self, row: dict):
        for k in ENERGY_KEYS:
            self.energy[k].append(float(row[k]))

    def truncate(self, t_max: float, step_max: int):
        """Keep only what was recorded up to the checkpoint (used on resume)."""
        keep = [i for i, s in enumerate(self.energy["step"]) if s <= step_max]
        for k in ENERGY_KEYS:
            self.energy[k] = [self.energy[k][i] for i in keep]
        self.snapshots = [s for s in self.snapshots if s[2] <= step_max]

    def add_snapshot(self, index: int, t: float, step: int, fields: dict):
        def fill(f):
            g = f.create_group("snapshot")
            g.attrs["t"] = t
            g.attrs["step"] = step
            for k in SNAPSHOT_KEYS:
                g.create_dataset(k, data=np.asarray(fields[k], dtype=np.float64))

        write_atomically(self.dir / "snapshots" / f"{snapshot_name(index)}.h5", fill)
        self.snapshots = [s for s in self.snapshots if s[0] != index] + [(index, t, step)]
        self.flush()

    def write_checkpoint(self, state: dict, attrs: dict):
        """Write checkpoint.h5 (after run.h5, so run.h5 never lags the checkpoint)."""
        self.flush()

        def fill(f):
            g = f.create_group("checkpoint")
            for k, v in state["arrays"].items():
                g.create_dataset(k, data=v)
            for k in ("t", "step", "w_visc"):
                g.attrs[k] = state[k]
            for k, v in attrs.items():
                g.attrs[k] = v

        write_atomically(self.dir / CHECKPOINT_FILE, fill)

    # -- the run file -----------------------------------------------------------------------
    def flush(self):
        old = self.dir / RUN_FILE

        def fill(f):
            f.attrs["case"] = self.case_yaml
            f.attrs["sphwave_version"] = __version__
            f.attrs["created"] = self.created
            f.attrs["status"] = self.status
            for k, v in self.extra_attrs.items():
                f.attrs[k] = v
            e = f.create_group("energy")
            for k in ENERGY_KEYS:
                e.create_dataset(k, data=np.asarray(self.energy[k], dtype=np.float64))
            s = f.create_group("snapshots")
            for index, _t, _step in sorted(self.snapshots):
                name = snapshot_name(index)
                s[name] = h5py.ExternalLink(f"snapshots/{name}.h5", "/snapshot")
            f["checkpoint"] = h5py.ExternalLink(CHECKPOINT_FILE, "/checkpoint")
            if old.exists():   # keep what `sphwave analyze` stored
                try:
                    with h5py.File(old, "r") as fo:
                        if "analysis" in fo:
                            fo.copy("analysis", f)
                except OSError:
                    pass

        write_atomically(old, fill)

    @classmethod
    def reopen(cls, run_dir: Path) -> "RunWriter":
        """Writer that continues an existing run directory (resume)."""
        run = open_run(run_dir)
        w = cls(run.dir, run.case_yaml)
        w.created = run.attrs.get("created", w.created)
        for k in ENERGY_KEYS:
            w.energy[k] = list(run.energy.get(k, []))
        w.snapshots = [(i, t, s) for i, t, s in run.snapshot_index()]
        return w


# ---------------------------------------------------------------------------------------------
class Run:
    """Read access to a run directory (or its run.h5); raises RunFileError with one line."""

    def __init__(self, path):
        p = Path(path)
        if not p.exists():
            raise RunFileError(f"{path}: no such file or directory")
        self.file = p / RUN_FILE if p.is_dir() else p
        self.dir = self.file.parent
        if not self.file.exists():
            raise RunFileError(f"{path}: not a sphwave run directory (no {RUN_FILE})")
        try:
            with h5py.File(self.file, "r") as f:
                if "case" not in f.attrs or "energy" not in f:
                    raise RunFileError(f"{self.file}: not a sphwave run file (no case or energy)")
                self.attrs = {k: (v.decode() if isinstance(v, bytes) else v)
                              for k, v in f.attrs.items()}
                self.energy = {k: f["energy"][k][()] for k in f["energy"]}
                self._snap_names = sorted(f["snapshots"]) if "snapshots" in f else []
        except RunFileError:
            raise
        except (OSError, KeyError, ValueError) as exc:
            raise RunFileError(f"{self.file}: not a readable sphwave run file "
                               f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
        self.case_yaml = str(self.attrs["case"])
        self._case = None
        self._snap_meta = None

    @property
    def case(self):
        if self._case is None:
            from .case import CaseError, case_from_yaml_text

            try:
                self._case = case_from_yaml_text(self.case_yaml)
            except CaseError as exc:
                raise RunFileError(f"{self.file}: embedded case is invalid ({exc})") from None
        return self._case

    def snapshot_index(self) -> list[tuple[int, float, int]]:
        """(index, t, step) of every readable snapshot."""
        if self._snap_meta is None:
            meta = []
            for name in self._snap_names:
                path = self.dir / "snapshots" / f"{name}.h5"
                try:
                    with h5py.File(path, "r") as f:
                        a = f["snapshot"].attrs
                        meta.append((int(name), float(a["t"]), int(a["step"])))
                except (OSError, KeyError):
                    continue
            self._snap_meta = meta
        return self._snap_meta

    def snapshot_times(self) -> np.ndarray:
        return np.array([t for _, t, _ in self.snapshot_index()])

    def snapshot(self, index: int) -> dict:
        path = self.dir / "snapshots" / f"{snapshot_name(index)}.h5"
        try:
            with h5py.File(path, "r") as f:
                g = f["snapshot"]
                out = {k: g[k][()] for k in SNAPSHOT_KEYS}
                out["t"] = float(g.attrs["t"])
                out["step"] = int(g.attrs["step"])
                return out
        except (OSError, KeyError) as exc:
            raise RunFileError(f"{path}: snapshot unreadable ({type(exc).__name__})") from None

    def snapshot_at(self, periods: float, tol: float = 1e-6) -> int:
        """Index of the snapshot at `periods` wave periods; error listing those that exist."""
        T = self.case.period
        idx = self.snapshot_index()
        for i, t, _ in idx:
            if abs(t / T - periods) <= tol * max(1.0, abs(periods)) + 1e-9:
                return i
        have = ", ".join(f"{t / T:g}" for _, t, _ in idx) or "none"
        raise RunFileError(f"{self.file}: no snapshot at {periods:g} periods; "
                           f"snapshots exist at {have} periods")

    def checkpoint(self) -> dict | None:
        path = self.dir / CHECKPOINT_FILE
        if not path.exists():
            return None
        try:
            with h5py.File(path, "r") as f:
                g = f["checkpoint"]
                state = dict(arrays={k: g[k][()] for k in g},
                             t=float(g.attrs["t"]), step=int(g.attrs["step"]),
                             w_visc=float(g.attrs["w_visc"]))
                attrs = {k: g.attrs[k] for k in g.attrs if k not in ("t", "step", "w_visc")}
                return dict(state=state, attrs=attrs)
        except (OSError, KeyError) as exc:
            raise RunFileError(f"{path}: checkpoint unreadable ({type(exc).__name__})") from None


def open_run(path) -> Run:
    return Run(path)
