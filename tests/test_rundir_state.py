"""The new / resume / finished / conflict decision for a run directory (sphcli.rundir.state),
shared by `sphwave run` and the sweep."""
import pytest
import yaml

from sphcli.case import case_to_yaml, load_case
from sphcli.rundir.state import RunDirState, run_dir_state
from sphcli.rundir.status import RunStatus
from sphcli.rundir.writer import RunWriter
from sphcli.rundir.policy import RunDirectoryError, prepare_run_dir


def stored_run(path, case_yaml, status=RunStatus.FINISHED):
    w = RunWriter(path, case_yaml)
    w.add_energy(dict(t=0.0, Ek=1.0, Em=1.0))
    w.status = status
    w.flush()
    return path


def older_yaml(case):
    """The case as a version before the shifting, eta^2, lateral, ghost-velocity,
    gradient-correction and wall-repulsion options would have stored it."""
    d = case.model_dump()
    for key in ("shifting", "viscous_eta2", "lateral", "ghost_velocity", "gradient_correction",
                "wall_repulsion"):
        del d["discretization"][key]
    return yaml.safe_dump(d, sort_keys=False)


def test_a_run_stored_before_an_option_existed_is_the_same_case(tmp_path):
    case = load_case("cases/smoke.yaml")
    run = stored_run(tmp_path / "r", older_yaml(case))
    assert run_dir_state(run, case_to_yaml(case))[0] == RunDirState.FINISHED


def test_a_run_of_another_case_is_a_conflict_for_run_and_sweep(tmp_path):
    case = load_case("cases/smoke.yaml")
    other = load_case("cases/smoke.yaml", ["physics.Re=123"])
    run = stored_run(tmp_path / "r", case_to_yaml(other), RunStatus.INTERRUPTED)
    state, note = run_dir_state(run, case_to_yaml(case))
    assert state == RunDirState.CONFLICT and "different case" in note
    with pytest.raises(RunDirectoryError, match="different case"):
        prepare_run_dir(run, case_to_yaml(case), resume=True, overwrite=False)
    with pytest.raises(RunDirectoryError, match="already holds a run"):
        prepare_run_dir(run, case_to_yaml(case), resume=False, overwrite=False)


def test_resume_without_a_checkpoint_starts_anew(tmp_path):
    case = load_case("cases/smoke.yaml")
    run = stored_run(tmp_path / "r", case_to_yaml(case), RunStatus.INTERRUPTED)
    assert run_dir_state(run, case_to_yaml(case))[0] == RunDirState.NEW
    assert prepare_run_dir(run, case_to_yaml(case), resume=True, overwrite=False).mode == "new"


def test_the_sweeps_identity_names_every_differing_key_and_ignores_only_the_cadence(tmp_path):
    """What is recorded (energy_every, snapshot_every, vtu) is part of a run's identity: a run
    continued with another energy_every would hold a mixed series, so the sweep refuses it in
    one line naming each key with both values; how often it reports and checkpoints is not."""
    case = load_case("cases/smoke.yaml")
    run = stored_run(tmp_path / "r", case_to_yaml(case), RunStatus.INTERRUPTED)
    other = load_case("cases/smoke.yaml", ["output.energy_every=20", "output.vtu=true"])
    state, note = run_dir_state(run, case_to_yaml(other))
    assert state == RunDirState.CONFLICT and "\n" not in note
    assert (f"{run}: holds a run of a different case (output.energy_every 5 there, 20 here, "
            "output.vtu False there, True here); to resume or skip it give the sweep those "
            "values again") in note and "move that directory away" in note
    every = load_case("cases/smoke.yaml", ["output.snapshot_every=0.25"])
    note = run_dir_state(run, case_to_yaml(every))[1]
    assert "(output.snapshot_every 0.1 there, 0.25 here); to resume or skip it give the sweep " \
           "that value again" in note
    with pytest.raises(RunDirectoryError, match="output.snapshot_every 0.1 there, 0.25 here"):
        prepare_run_dir(run, case_to_yaml(every), resume=True, overwrite=False)
    cadence = load_case("cases/smoke.yaml", ["output.checkpoint_every_steps=7",
                                             "output.progress_every_seconds=5"])
    assert run_dir_state(run, case_to_yaml(cadence))[0] == RunDirState.NEW   # no checkpoint here
    done = stored_run(tmp_path / "done", case_to_yaml(case))
    assert run_dir_state(done, case_to_yaml(cadence)) == (RunDirState.FINISHED, "")
