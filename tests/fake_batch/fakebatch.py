"""Stand-in batch system for the tests (SLURM: sbatch/squeue/scancel, PBS: qsub/qstat/qdel).

A submitted job script runs at once, here, in the background: `bash SCRIPT` in a new session
(so that its process group is the job), output to STATE/job-N.log. STATE is $FAKE_BATCH_DIR
(required). STATE/N.json records the job: id, pid (= process group), script copy, log, state.
Only the standard library; no network.
"""
import fcntl
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path


def state_dir() -> Path:
    d = os.environ.get("FAKE_BATCH_DIR")
    if not d:
        sys.exit("fakebatch: FAKE_BATCH_DIR is not set")
    p = Path(d)
    p.mkdir(parents=True, exist_ok=True)
    return p


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except (OSError, IndexError):
        return False


def group_alive(pgid: int) -> bool:
    """Whether any process of the job's process group still runs."""
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                st = (p / "stat").read_text().rsplit(")", 1)[1].split()
            except (OSError, IndexError):
                continue
            if int(st[2]) == pgid and st[0] not in ("Z", "X"):
                return True
    return False


def jobs():
    out = []
    for f in sorted(state_dir().glob("[0-9]*.json"), key=lambda f: int(f.stem)):
        try:
            out.append(json.loads(f.read_text()))
        except ValueError:
            pass
    return out


def submit(script: str, kind: str) -> str:
    d = state_dir()
    with open(d / "counter.lock", "a+") as lk:
        fcntl.flock(lk, fcntl.LOCK_EX)
        lk.seek(0)
        n = int(lk.read() or "100") + 1
        lk.seek(0)
        lk.truncate()
        lk.write(str(n))
    text = Path(script).read_text()          # dask-jobqueue removes its file after submitting
    copy = d / f"job-{n}.sh"
    copy.write_text(text)
    log = d / f"job-{n}.log"
    env = dict(os.environ, SLURM_JOB_ID=str(n), PBS_JOBID=f"{n}.fake")
    with open(log, "ab") as fh:
        proc = subprocess.Popen(["bash", str(copy)], stdin=subprocess.DEVNULL, stdout=fh,
                                stderr=subprocess.STDOUT, start_new_session=True, env=env,
                                cwd=os.getcwd())
    rec = dict(id=n, pid=proc.pid, script=str(copy), log=str(log), kind=kind,
               submitted=time.time(), state="running")
    (d / f"{n}.json").write_text(json.dumps(rec))
    return str(n)


def cancel(job_id: str) -> bool:
    d = state_dir()
    f = d / f"{job_id.split('.')[0]}.json"
    if not f.exists():
        return False
    rec = json.loads(f.read_text())
    pgid = rec["pid"]
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):   # like KillWait
        try:
            os.killpg(pgid, sig)
        except ProcessLookupError:
            break
        end = time.time() + wait
        while group_alive(pgid) and time.time() < end:
            time.sleep(0.05)
        if not group_alive(pgid):
            break
    rec["state"] = "cancelled"
    f.write_text(json.dumps(rec))
    return True


def main(argv):
    tool, args = argv[0], argv[1:]
    if tool in ("sbatch", "qsub"):
        if not args:
            sys.exit(f"{tool}: no job script")
        n = submit(args[-1], "slurm" if tool == "sbatch" else "pbs")
        print(f"Submitted batch job {n}" if tool == "sbatch" else f"{n}.fake")
    elif tool in ("scancel", "qdel"):
        bad = [a for a in args if not a.startswith("-") and not cancel(a)]
        if bad:
            sys.exit(f"{tool}: error: Invalid job id specified: {' '.join(bad)}")
    elif tool in ("squeue", "qstat"):
        rows = [j for j in jobs() if j["state"] == "running" and group_alive(j["pid"])]
        if tool == "squeue":
            print(f"{'JOBID':>8} {'PARTITION':>9} {'NAME':>12} {'ST':>2}")
            for j in rows:
                print(f"{j['id']:>8} {'fake':>9} {'dask-worker':>12} {'R':>2}")
        else:
            print("Job id            Name             User              Time Use S Queue")
            for j in rows:
                print(f"{str(j['id']) + '.fake':<17} dask-worker      user              0        R fake")
    else:
        sys.exit(f"fakebatch: unknown tool {tool}")


if __name__ == "__main__":
    main(sys.argv[1:])
