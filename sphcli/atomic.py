"""Crash-safe replacement of a file: the new content goes to a temporary file beside it, which is
fsynced and renamed over the old one, then the directory is fsynced. A process killed at any
moment, or a full disk, leaves the previous complete file (and no temporary).

Used for every file of a run directory (runfile: run.h5, snapshots, checkpoint; xdmf: run.xdmf),
a sweep's manifest (OUT/sweep.json) and a run's summary.json.
"""
from __future__ import annotations

import json
import os
from pathlib import Path


def fsync_dir(path: Path):
    """fsync a directory (so that a rename in it is on disk); silent where that is impossible."""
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


def replace_through_temporary(path: Path, build) -> None:
    """`build(tmp)` writes the new content to a temporary file beside `path`; it is fsynced and
    renamed over `path` (the temporary is removed on any failure, `path` left as it was)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        build(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)


def write_json_atomically(path: str | Path, obj: dict) -> None:
    """Write `obj` (made JSON-safe) as JSON to `path` crash-safely (replace_through_temporary)."""
    from .jsonsafe import clean

    text = json.dumps(clean(obj), indent=1) + "\n"

    def build(tmp: Path):
        with open(tmp, "w") as fh:
            fh.write(text)

    replace_through_temporary(Path(path), build)
