"""The rows of the results page and the campaigns that produce them (``agrilogic results``).

A :class:`Row` is one planner label under one perception setting; rows that share a campaign
(``rules`` and ``asp`` are run paired on the same trials) share its folder. :func:`run_campaign_of`
runs (or resumes: the campaign runner skips what its log already holds) one campaign in a
subprocess with fixed seeds, and appends what it did to ``results-runs.jsonl`` in the
campaign folder: the command, wall time, machine and git commit, so the page can say them.
"""

from __future__ import annotations

import json
import os
import platform
import re
import shlex
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TypedDict

RBY1_URDF = "../shared/robots/rby1a/model.urdf"
RUNS_NAME = "results-runs.jsonl"
#: Trials per row (full run): the issue's N >= 100 for rules/asp, >= 50 for llm; --quick: 10.
FULL_N = {"rules": 100, "asp": 100, "llm": 50}
QUICK_N = 10
PERCEPTIONS: tuple[tuple[str, str], ...] = (("gt", "gt"), ("sgdet-noise", "noise:paper_sgdet"), ("sgg", "sgg"))


def work_dir() -> Path:
    """Where the rows run and what relative paths mean: the current directory, never the installed package
    (from a checkout's root, the RB-Y1 path ``../shared/...`` resolves as it always did)."""
    return Path.cwd().resolve()


@dataclass(frozen=True)
class Row:
    """One line of the results page.

    Attributes:
        key: ``rules-gt``, ``llm-free-sgg`` ... (what ``--only`` names).
        label: the campaign's planner label of this row (``rules``, ``asp``, ``llm-choices``).
        campaign: the campaign folder name (shared by paired rows).
        planners: the campaign's ``--planner``/``--decoding`` arguments (every paired row's).
        perception: the ``--perception`` spec.
        trials: N.
        robot: a ``--robot`` URDF (relative to the current directory), or None for the embedded arm.
        oracle: run the oracle replay (every trial re-planned twice; off for the llm ``free`` rows: the
            embedded model ends none of their trials with a valid plan, so there is no decision to re-plan).
        loop: ``single`` (the paper's single-shot protocol: one plan, executed open loop) or ``closed``
            (look again after every push and revise, ``campaign --loop closed``; the ``asp-closed-*`` rows).
        second_view: None (the paper's one look) or ``always`` (``campaign --second-view always``: every
            trial looks a second time, 0.12 m along the row, before deciding; the ``*-sgg-always`` rows).
        cart: ``reach`` (the cart moves only for a target out of reach) or ``push`` (``campaign --cart push``:
            also for a reference push the gate ranks poorly; the ``*-cart`` rows).
    """

    key: str
    label: str
    campaign: str
    planners: tuple[str, ...]
    perception: str
    trials: int
    robot: str | None = None
    oracle: bool = True
    loop: str = "single"
    second_view: str | None = None
    cart: str = "reach"

    @property
    def kind(self) -> str:
        """``rules``, ``asp`` or ``llm``."""
        return self.label.split("-")[0]


def all_rows(quick: bool = False) -> tuple[Row, ...]:
    """Every row, in the order they run: rules/asp first (cheap), then llm choices, then llm free."""
    def n(kind: str) -> int:
        return QUICK_N if quick else FULL_N[kind]

    rows: list[Row] = []
    for short, spec in PERCEPTIONS:
        for label in ("rules", "asp"):
            rows.append(Row(f"{label}-{short}", label, f"rules-asp_{short}", ("--planner", "rules,asp"), spec,
                            n(label)))
    # the shipped model with a second look before every decision (docs/perception.md "Two views")
    for label in ("rules", "asp"):
        rows.append(Row(f"{label}-sgg-always", label, "rules-asp_sgg-always", ("--planner", "rules,asp"), "sgg",
                        n(label), second_view="always"))
    # the cart parked for the push (docs/sim.md "Parking for the push"), on the ground truth and from pixels
    for short, spec in (("gt", "gt"), ("sgg", "sgg")):
        for label in ("rules", "asp"):
            rows.append(Row(f"{label}-{short}-cart", label, f"rules-asp_{short}-cart", ("--planner", "rules,asp"),
                            spec, n(label), cart="push"))
    for label in ("rules", "asp"):
        rows.append(Row(f"{label}-rby1", label, "rules-asp_rby1", ("--planner", "rules,asp"), "gt", n(label),
                        robot=RBY1_URDF))
    # the closed loop beside the single-shot rows: asp on gt, on the shipped model and on the RB-Y1
    for short, spec, robot in (("gt", "gt", None), ("sgg", "sgg", None), ("rby1", "gt", RBY1_URDF)):
        rows.append(Row(f"asp-closed-{short}", "asp", f"asp-closed_{short}", ("--planner", "asp"), spec, n("asp"),
                        robot=robot, loop="closed"))
    rows.append(Row("asp-closed-sgg-always", "asp", "asp-closed_sgg-always", ("--planner", "asp"), "sgg", n("asp"),
                    loop="closed", second_view="always"))
    for decoding in ("choices", "free"):
        for short, spec in PERCEPTIONS:
            rows.append(Row(f"llm-{decoding}-{short}", f"llm-{decoding}", f"llm-{decoding}_{short}",
                            ("--planner", "llm", "--decoding", decoding), spec, n("llm"),
                            oracle=quick or decoding == "choices"))
    return tuple(rows)


def select_rows(rows: Sequence[Row], only: Sequence[str]) -> tuple[Row, ...]:
    """The rows named by ``--only`` (repeatable or comma-separated), in run order.

    Raises:
        ValueError: a name that is no row (the message lists them).
    """
    names = [n.strip() for item in only for n in item.split(",") if n.strip()]
    keys = {r.key for r in rows}
    bad = [n for n in names if n not in keys]
    if bad:
        raise ValueError(f"no row {bad[0]!r} (rows: {', '.join(r.key for r in rows)})")
    return tuple(r for r in rows if not names or r.key in names)


def with_trials(rows: Sequence[Row], trials: int | None) -> tuple[Row, ...]:
    """The rows with N replaced (``--trials``, for tests and smoke runs)."""
    return tuple(rows) if trials is None else tuple(replace(r, trials=trials) for r in rows)


@dataclass(frozen=True)
class Settings:
    """What every campaign of a results run shares (the page prints them)."""

    seed: int = 0
    width: int = 640
    height: int = 360
    arms: str = "robot"
    jobs: int = 1


# The closed-loop rows approach when no push is left without a clear view, the pushing arm withdrawn
# first (--at-max-pushes withdraw): issue #26 measured 35 of 44 cooperative successes with ``approach``
# against 26 with ``stop``, and ``withdraw`` one more than ``approach`` on seed 0 (none fewer on seeds 13,
# 1) for 2-5 s more simulated time per cooperative trial (BENCHMARKS.md).
CLOSED_AT_MAX_PUSHES = "withdraw"


def campaign_argv(row: Row, rows: Sequence[Row], out: Path, s: Settings) -> list[str]:
    """``agrilogic campaign ...`` for the row's campaign: the paired rows selected run together."""
    paired = [r for r in rows if r.campaign == row.campaign]
    planners = list(row.planners)
    if planners[:1] == ["--planner"] and "," in planners[1]:
        planners[1] = ",".join(r.label for r in paired)  # --only rules-gt runs rules alone (asp is added later)
    argv = ["campaign", "--trials", str(max(r.trials for r in paired)), *planners,
            "--perception", row.perception, "--mix", "paper", "--seed", str(s.seed),
            "--width", str(s.width), "--height", str(s.height), "--arms", s.arms, "--jobs", str(s.jobs),
            "--no-progress", "--out", str(out / row.campaign)]
    if row.robot:
        argv += ["--robot", row.robot]
    if row.loop != "single":  # closed-loop defaults: ranked, --aim access; withdraw: approach when no push is left
        argv += ["--loop", row.loop, "--at-max-pushes", CLOSED_AT_MAX_PUSHES]
    if row.second_view is not None:
        argv += ["--second-view", row.second_view]
    if row.cart != "reach":
        argv += ["--cart", row.cart]
    return argv


def robot_missing(row: Row) -> str | None:
    """Why the row cannot run on this machine (its URDF is absent), or None."""
    if row.robot and not (work_dir() / row.robot).is_file():
        return f"{row.robot} is absent on this machine (the RB-Y1 URDF lives in ../shared)"
    return None


class MachineJson(TypedDict):
    """The machine a campaign ran on (no host names, no paths)."""

    cores: int
    cpu: str
    python: str


class InvocationJson(TypedDict, total=False):
    """One logged invocation of a row's campaign (a line of ``results-runs.jsonl``)."""

    command: str
    wall_s: float
    exit: int | None
    started_utc: str
    machine: MachineJson
    commit: str
    tail: list[str]
    new_records: int


#: The campaign's closing line, ``LOG: N new record(s), ...`` (commands.py): logs written before
#: ``new_records`` was recorded are read from their tail.
_NEW_RECORDS = re.compile(r": (\d+) new record\(s\), ")


def new_records(entry: InvocationJson) -> int | None:
    """How many trial records the invocation added (None: not recorded and not in its tail)."""
    n = entry.get("new_records")
    if isinstance(n, int) and not isinstance(n, bool):
        return n
    for line in entry.get("tail") or []:
        m = _NEW_RECORDS.search(str(line))
        if m:
            return int(m.group(1))
    return None


def machine() -> MachineJson:
    """Cores and CPU model of this machine (no host names, no paths)."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cores": os.cpu_count() or 1, "cpu": model, "python": platform.python_version()}


def git_commit() -> str:
    """The short commit of the code that runs, ``+dirty`` when tracked files differ from it ("unknown" when the
    package is not inside a git checkout, e.g. after ``pip install .``)."""
    code = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=code, capture_output=True, text=True,
                              check=True, timeout=30).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=code,
                               capture_output=True, text=True, check=True, timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def shown_command(argv: Sequence[str], out: Path) -> str:
    """The command as the page prints it: ``agrilogic ...`` with the run folder relative to the current directory."""
    parts = []
    here = work_dir()
    for a in argv:
        p = Path(a)
        if p.is_absolute():
            try:
                a = str(p.relative_to(here))
            except ValueError:
                a = f"OUT/{p.relative_to(out)}" if p.is_relative_to(out) else p.name
        parts.append(a)
    return "agrilogic " + " ".join(shlex.quote(a) if a.startswith("OUT/") is False else a for a in parts)


def run_campaign_of(row: Row, rows: Sequence[Row], out: Path, s: Settings) -> InvocationJson:
    """Run or resume the row's campaign; returns (and logs) the invocation's record."""
    argv = campaign_argv(row, rows, out, s)
    folder = out / row.campaign
    folder.mkdir(parents=True, exist_ok=True)
    start = time.time()
    proc = subprocess.Popen([sys.executable, "-m", "agrilogic", *argv], cwd=work_dir(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    interrupted = False
    try:
        text, _ = proc.communicate()
    except KeyboardInterrupt:  # the campaign got the same SIGINT: let it finish its last record, then log
        interrupted = True
        text, _ = proc.communicate()
    entry: InvocationJson = {
        "command": shown_command(argv, out), "wall_s": round(time.time() - start, 1), "exit": proc.returncode,
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(start)), "machine": machine(),
        "commit": git_commit(), "tail": (text or "").strip().splitlines()[-3:]}
    added = new_records(entry)  # the campaign's own count, kept as a number
    if added is not None:
        entry["new_records"] = added
    with open(folder / RUNS_NAME, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(entry) + "\n")
    if interrupted:
        raise KeyboardInterrupt
    return entry


def invocations(folder: Path) -> list[InvocationJson]:
    """Every logged invocation of a campaign folder (oldest first; none when it never ran)."""
    path = folder / RUNS_NAME
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]
