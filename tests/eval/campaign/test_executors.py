"""Executors: serial, local worker processes and Ray give the same records; a missing Ray is
one line."""

from __future__ import annotations

import os
import sys
import warnings
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.errors import InputError  # noqa: E402
from agrilogic.eval.campaign.definition import plan_trials  # noqa: E402
from agrilogic.eval.campaign.executors import LocalExecutor, SerialExecutor, Work, make_executor  # noqa: E402
from agrilogic.eval.records.log import strip_timing  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

CFG = TrialConfig(perception="noise:paper_sgdet", mix="ripe_leaf_occluded=1,heavy_foliage=1", width=160,
                  height=90, arms="proxy")
PLANNERS = (PlannerSpec("rules"), PlannerSpec("asp"))


def work() -> list[Work]:
    return [Work(s, CFG, PLANNERS, None) for s in plan_trials(None, CFG.mix, 4)]


def run_all(executor: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    try:
        for item, records in executor.run(work()):
            assert [r["config"]["pair"] for r in records] == [item.spec.pair_id] * len(PLANNERS)
            out.update({r["trial_id"]: strip_timing(r) for r in records})
    finally:
        executor.close()
    return out


@pytest.fixture(scope="module")
def serial() -> dict[str, Any]:
    return run_all(SerialExecutor())


def test_local_processes_match_serial(serial: dict[str, Any]) -> None:
    assert sorted(serial) == ["t0000-asp", "t0000-rules", "t0001-asp", "t0001-rules"]
    assert run_all(LocalExecutor(2)) == serial


def test_make_executor(monkeypatch: pytest.MonkeyPatch) -> None:
    from agrilogic.eval.campaign import executors

    monkeypatch.setattr(executors, "max_threads", lambda: 4)  # a 4-CPU machine
    assert isinstance(make_executor("local", 1), SerialExecutor)
    assert isinstance(make_executor("local", 3), LocalExecutor)
    for kind, jobs in (("local", 0), ("slurm", 1)):
        with pytest.raises(InputError):
            make_executor(kind, jobs)


def test_missing_ray_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(InputError) as exc:
        make_executor("ray", 1)
    line = exc.value.one_line()
    assert line.startswith("--executor ray:") and "pip install ray" in line and "\n" not in line


def test_ray_matches_serial(serial: dict[str, Any]) -> None:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import ray
    except Exception as exc:  # noqa: BLE001 - any failure to import is a reason to skip
        pytest.skip(f"ray cannot be imported here ({type(exc).__name__}: {exc}); pip install ray")
    from agrilogic.eval.campaign.executors import RayExecutor

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Ray's own deprecation chatter is not ours to fail on
        ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False,
                 runtime_env={"env_vars": {"MUJOCO_GL": "egl"}})
        try:
            executor = RayExecutor(jobs=1)  # joins the instance the test started
            assert not executor._started
            got = run_all(executor)
            assert ray.is_initialized()  # not ours to shut down
        finally:
            ray.shutdown()
    assert got == serial


def test_a_domain_error_in_a_worker_comes_back_as_its_one_line() -> None:
    import pickle

    from agrilogic.eval.campaign.executors import WorkerError

    err = pickle.loads(pickle.dumps(WorkerError("RUN/trials", "cannot write (No space left on device)", 2)))
    assert isinstance(err, InputError) and err.one_line() == "RUN/trials: cannot write (No space left on device)"
    assert err.exit_code == 2


@pytest.mark.parametrize("jobs", [1, 2])
def test_an_unwritable_run_directory_is_one_line_in_the_campaign_and_in_a_worker(tmp_path: Any, jobs: int) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "trials").write_text("a file where the trials' folder belongs")
    items = [Work(s, CFG, (PlannerSpec("rules"),), str(run)) for s in plan_trials(2, CFG.mix, 4)]
    executor = make_executor("local", jobs)
    with pytest.raises(InputError, match=r"cannot write the trial's image \(") as err:
        try:
            list(executor.run(items))
        finally:
            executor.close()
    assert "\n" not in err.value.one_line() and str(run / "trials") in err.value.one_line()


def test_more_local_workers_than_cpus_is_one_line(monkeypatch: Any) -> None:
    from agrilogic.eval.campaign import executors

    monkeypatch.setattr(executors, "max_threads", lambda: 2)
    with pytest.raises(InputError, match=r"at most 2 on this machine .its CPUs., got 100000"):
        make_executor("local", 100000)
    with pytest.raises(InputError, match="at most 2"):
        make_executor("ray", 3)  # a local Ray instance runs on this machine too
    assert isinstance(make_executor("local", 2), executors.LocalExecutor)
