"""Where a campaign's trials run: this process, local worker processes, or a Ray cluster.

Every executor takes work items (one trial, the planners still missing for it) and yields
``(item, records)`` as trials finish, in completion order; the campaign alone writes the log,
so records are appended by one writer whatever runs them. Workers keep the robot model, the
rules and the language model loaded between trials (module-level caches in
:mod:`agrilogic.eval.trial.run`).

* ``serial``: in this process (``--jobs 1``, the default).
* ``local``: ``concurrent.futures.ProcessPoolExecutor`` with ``--jobs K`` spawned workers
  (spawn, not fork: MuJoCo's EGL context and llama.cpp must not be inherited).
* ``ray``: one Ray task per trial (``--executor ray``). Ray is imported only here, lazily; a
  missing Ray is a one-line :class:`~agrilogic.errors.InputError`. Without ``--ray-address``
  a local Ray instance is started (``num_cpus`` = ``--jobs``) and shut down at the end; with it,
  the campaign joins that cluster, whose workers need agrilogic installed.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from types import ModuleType
from typing import Protocol

from agrilogic.errors import AgrilogicError, InputError
from agrilogic.eval.records.trial_json import TrialJson
from agrilogic.eval.trial.run import run_trial
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec
from agrilogic.threads import max_threads

EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class Work:
    """One trial and the planners it still needs (a picklable unit of work)."""

    spec: TrialSpec
    config: TrialConfig
    planners: tuple[PlannerSpec, ...]
    run_dir: str | None


#: The records one trial wrote (one per planner), as the runner builds them: checked against the
#: schema by the campaign before they reach the log (:func:`agrilogic.eval.campaign.runner.validate_record`).
Records = list[TrialJson]


class Executor(Protocol):
    """What runs a campaign's work items: :class:`SerialExecutor`, :class:`LocalExecutor`, :class:`RayExecutor`."""

    name: str
    jobs: int

    def run(self, items: Sequence[Work]) -> Iterator[tuple[Work, Records]]: ...

    def close(self) -> None: ...

class WorkerError(InputError):
    """A domain error raised in a worker, carried back to the campaign: ``where``, ``problem`` and
    ``exit_code`` survive pickling (an :class:`~agrilogic.errors.InputError` subclass's own
    arguments need not), so a full disk in a worker is the same one line as in the campaign."""

    def __init__(self, where: str, problem: str, exit_code: int = 2) -> None:
        super().__init__(where, problem)
        self.exit_code = exit_code

    def __reduce__(self) -> tuple[Callable[[str, str, int], WorkerError], tuple[str, str, int]]:
        return (WorkerError, (self.where, self.problem, self.exit_code))


def run_work(work: Work) -> Records:
    """Run one work item (what every executor calls)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    return run_trial(work.spec, work.config, work.planners, work.run_dir)


def run_work_carried(work: Work) -> Records:
    """:func:`run_work` in a worker process or Ray task.

    Raises:
        WorkerError: any :class:`~agrilogic.errors.AgrilogicError` of the trial, as one line.
    """
    try:
        return run_work(work)
    except AgrilogicError as exc:
        where, problem = (exc.where, exc.problem) if isinstance(exc, InputError) else (work.spec.pair_id, str(exc))
        raise WorkerError(where, problem, exc.exit_code) from None


class SerialExecutor:
    """Trials one after the other, in this process."""

    name = "serial"
    jobs = 1

    def run(self, items: Sequence[Work]) -> Iterator[tuple[Work, Records]]:
        for item in items:
            yield item, run_work(item)

    def close(self) -> None:
        pass


def _worker_init() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")


class LocalExecutor:
    """``jobs`` spawned worker processes; at most ``jobs`` trials are in flight."""

    name = "local"

    def __init__(self, jobs: int) -> None:
        if jobs < 1:
            raise InputError("--jobs", f"must be >= 1, got {jobs}")
        self.jobs = jobs
        self._pool: ProcessPoolExecutor | None = None

    def run(self, items: Sequence[Work]) -> Iterator[tuple[Work, Records]]:
        self._pool = ProcessPoolExecutor(max_workers=self.jobs, mp_context=multiprocessing.get_context("spawn"),
                                         initializer=_worker_init)
        queue = list(items)
        running: dict[Future[Records], Work] = {}
        try:
            while queue or running:
                while queue and len(running) < self.jobs:
                    item = queue.pop(0)
                    running[self._pool.submit(run_work_carried, item)] = item
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=lambda f: running[f].spec.index):
                    item = running.pop(fut)
                    yield item, fut.result()
        except BaseException:  # Ctrl-C, SIGTERM, SIGHUP (campaign/signals.py) or a failed trial
            self.stop()
            raise
        finally:
            self.close()

    def stop(self) -> None:
        """Stop the workers now (an interrupted campaign): terminate them, drop the trials in
        flight (their records were never written; a resume runs them) and every queued one."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        # the pool's worker processes (Python 3.14 has pool.terminate_workers(); 3.11 keeps them here)
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            with contextlib.suppress(Exception):  # already gone
                proc.terminate()
        for proc in procs:
            with contextlib.suppress(Exception):
                proc.join(timeout=5)
                if proc.is_alive():
                    proc.kill()
                    proc.join(timeout=5)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _import_ray() -> ModuleType:
    try:
        import ray
    except ImportError as exc:
        raise InputError("--executor ray", f"Ray is not installed ({exc}); pip install ray, "
                         "or use --executor local") from None
    return ray


class RayExecutor:
    """One Ray task per trial, on a local instance started here or on ``address``."""

    name = "ray"

    def __init__(self, jobs: int = 1, address: str | None = None) -> None:
        ray = _import_ray()
        self.ray = ray
        self.jobs = jobs
        self._started = False
        if not ray.is_initialized():
            env = {"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}}
            kwargs: dict[str, object] = {"include_dashboard": False, "log_to_driver": False,
                                         "runtime_env": env}
            if address:
                kwargs["address"] = address
            else:
                kwargs["num_cpus"] = max(1, jobs)
            try:
                ray.init(**kwargs)
            except Exception as exc:  # Ray raises many kinds (ConnectionError, RuntimeError, ...)
                raise InputError("--executor ray", f"cannot start or join Ray ({type(exc).__name__}: "
                                 f"{' '.join(str(exc).split())[:300]})") from None
            self._started = True
        self._remote = ray.remote(num_cpus=1)(run_work_carried)

    def run(self, items: Sequence[Work]) -> Iterator[tuple[Work, Records]]:
        ray = self.ray
        refs = {self._remote.remote(item): item for item in items}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    yield refs[ref], ray.get(ref)
        finally:
            for ref in pending:
                with contextlib.suppress(Exception):  # best effort on the way out
                    ray.cancel(ref, force=True)

    def close(self) -> None:
        if self._started and self.ray.is_initialized():
            self.ray.shutdown()
            self._started = False


def make_executor(kind: str = "local", jobs: int = 1, ray_address: str | None = None) -> Executor:
    """``local`` (serial for ``jobs == 1``, else worker processes) or ``ray``."""
    if jobs < 1:
        raise InputError("--jobs", f"must be >= 1, got {jobs}")
    if kind not in EXECUTORS:
        raise InputError("--executor", f"unknown executor {kind!r} (expected one of: {', '.join(EXECUTORS)})")
    if (kind == "local" or ray_address is None) and jobs > max_threads():
        # workers on this machine (~280 MB each): more than its CPUs only slows the campaign and can exhaust
        # memory (--jobs 100000 started one worker per trial); a Ray cluster (--ray-address) may have more
        raise InputError("--jobs", f"at most {max_threads()} on this machine (its CPUs), got {jobs}; a Ray "
                                   "cluster given by --ray-address may take more")
    if kind == "ray":
        return RayExecutor(jobs, ray_address)
    return SerialExecutor() if jobs == 1 else LocalExecutor(jobs)


__all__ = ["EXECUTORS", "Executor", "LocalExecutor", "RayExecutor", "Records", "SerialExecutor", "Work", "WorkerError",
           "make_executor", "run_work"]
