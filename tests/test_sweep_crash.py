"""A sweep killed at a random moment (issue 14, part 6): OUT/sweep.json is still a complete,
readable manifest (every write is temp + fsync + rename + directory fsync), and the same command
again finishes the sweep, each run from where its checkpoint left it."""
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sphcli.rundir.layout import MANIFEST_FILE
from sphcli.rundir.manifest import read_manifest
from sphcli.sweep.spec import load_sweep

from process_helpers import checkpoint_step, group_alive

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"

# 4 runs of 392-512 particles, ~600 steps each, a checkpoint every 13 steps: ~1 s a run on one
# thread, about 5 s for the sweep on 2 jobs with the processes' start
SWEEP = """
base: {smoke}
overrides: {{time.periods: 2, output.checkpoint_every_steps: 13, output.snapshot_every: 0.25}}
axes:
  discretization.kernel: [wendland_c2, renormalized_gaussian]
  discretization.H_dx: [14, 16]
"""
STATUSES = {"pending", "running", "finished", "interrupted", "failed", "unstable", "lost"}




@pytest.mark.parametrize("seed, what", [(1, "group"), (3, "sweep process")])
def test_a_sweep_killed_at_a_random_moment_leaves_a_readable_manifest_and_resumes(tmp_path, seed,
                                                                                   what):
    """kill -9 at a random moment (0-2.5 s after the first run has checkpointed part way, while
    the sweep still runs): of the whole process group (a machine or batch job gone), or of the sweep
    process alone (its local-pool workers then checkpoint and stop by themselves). Then the
    manifest parses and lists every run; rerunning exits 0 with every run finished, each one
    that had checkpointed part way resumed from exactly that step."""
    path = tmp_path / "s.yaml"
    path.write_text(SWEEP.format(smoke=CASES / "smoke.yaml"))
    out = tmp_path / "out"
    runs = load_sweep(path, out=out).runs
    cmd = [sys.executable, "-m", "sphcli.cli", "sweep", str(path), "--out", str(out), "-q",
           "--jobs", "2", "--threads", "1"]
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         cwd=ROOT, env=env, start_new_session=True)
    try:
        deadline = time.time() + 60
        while not any(checkpoint_step(r.run_dir) > 0 for r in runs):
            assert p.poll() is None, p.communicate()[1]
            assert time.time() < deadline
            time.sleep(0.005)
        time.sleep(random.Random(seed).uniform(0.0, 2.5))
        assert p.poll() is None, "the sweep ended before the kill; make it longer"
        if what == "group":
            os.killpg(p.pid, signal.SIGKILL)
        else:
            os.kill(p.pid, signal.SIGKILL)
        p.wait(10)
        deadline = time.time() + 30          # orphaned workers: checkpoint, stop, exit
        while group_alive(p.pid):
            assert time.time() < deadline, "local-pool workers outlived the sweep"
            time.sleep(0.05)
    finally:
        if group_alive(p.pid):
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == -signal.SIGKILL

    m = json.loads((out / MANIFEST_FILE).read_text())        # complete JSON, not a torn write
    assert [e["name"] for e in m["runs"]] == [r.name for r in runs]
    assert all(e["status"] in STATUSES for e in m["runs"])
    assert m["all_finished"] is False
    left = {r.name: checkpoint_step(r.run_dir) for r in runs}
    finished_before = {e["name"] for e in m["runs"] if e["status"] == "finished"}
    if what == "sweep process":   # the orphaned workers stopped themselves at a checkpoint
        from sphcli.rundir.runfile import open_run

        states = [str(open_run(r.run_dir).attrs["status"]) for r in runs if left[r.name] >= 0]
        assert "interrupted" in states and set(states) <= {"interrupted", "finished"}, states

    again = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
    assert again.returncode == 0, again.stderr
    m2 = read_manifest(out)
    assert m2["all_finished"] and len(m2["runs"]) == len(runs)
    for e in m2["runs"]:
        assert e["status"] == "finished", e
        if e["name"] in finished_before:
            assert e["skipped"]
        elif not e["skipped"]:
            # new (no checkpoint: -1 -> 0) or resumed from exactly the checkpoint it left
            assert e["resumed_from_step"] == max(left[e["name"]], 0), (e, left)
