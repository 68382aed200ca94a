"""A campaign folder replayed: both replays over its log, their summary per planner
(``replay.json``) and its Markdown (``replay.md``)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import NotRequired, TypedDict

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog, disk_errors, record_key, write_json
from agrilogic.eval.replay.counterfactual import FlipJson, FlipRow, counterfactual_replay
from agrilogic.eval.replay.oracle import OracleJson, OracleRow, oracle_replay
from agrilogic.eval.replay.trust import Trust, trusted_records

REPLAY_VERSION = 1


def _rate(num: int, den: int) -> str:
    return f"{num / den:.2f} ({num}/{den})" if den else "n/a (0/0)"


def _decision(replanned: Sequence[str | bool | int | None] | None) -> str:
    """A re-planned (task, cooperation, target) as words: no Python None or bool in the table."""
    if replanned is None:
        return "–"
    task, coop, target = replanned
    if task is None:
        return "no plan (planning failed)"
    return f"{task} {'no target' if target is None else target} coop {'yes' if coop else 'no'}"


class PlannerReplayJson(TypedDict):
    """One planner's part of ``replay.json``: [agreeing, N] per reading, and the flips."""

    n: int
    logged_decision: list[int]
    oracle_decision: list[int]
    logged_cooperation: list[int]
    oracle_cooperation: list[int]
    logged_task: list[int]
    oracle_task: list[int]
    logged_target: list[int]
    oracle_target: list[int]
    reproduced: list[int]
    flips: int
    flips_editable: int
    flips_resolved: int
    resolved_by_deductive_cause: dict[str, list[int]]  # cause -> [resolved, flips]
    flips_n_records: NotRequired[int]  # the two keys RESULTS.md's cache adds (agrilogic/eval/results/collect.py)
    oracle_run: NotRequired[bool]


class ReplayJson(TypedDict):
    """``replay.json``: the summary per planner, then every oracle row and every flip."""

    replay_version: int
    planners: dict[str, PlannerReplayJson]
    oracle: list[OracleJson]
    flips: list[FlipJson]
    written: NotRequired[list[str]]  # replay.json and replay.md (in what replay_run returns, not in the file)


def _planner_part(rows: Sequence[OracleRow], mine: Sequence[FlipRow]) -> PlannerReplayJson:
    n = len(rows)

    def pair(agreeing: Iterable[bool]) -> list[int]:
        return [sum(agreeing), n]

    by_cause: dict[str, list[int]] = {}
    for f in mine:
        c = by_cause.setdefault(f.deductive, [0, 0])
        c[0] += f.resolved
        c[1] += 1
    return {"n": n,
            "logged_decision": pair(r.logged_agrees["decision"] for r in rows),
            "oracle_decision": pair(r.oracle_agrees["decision"] for r in rows),
            "logged_cooperation": pair(r.logged_agrees["cooperation"] for r in rows),
            "oracle_cooperation": pair(r.oracle_agrees["cooperation"] for r in rows),
            "logged_task": pair(r.logged_agrees["task"] for r in rows),
            "oracle_task": pair(r.oracle_agrees["task"] for r in rows),
            "logged_target": pair(r.logged_agrees["target"] for r in rows),
            "oracle_target": pair(r.oracle_agrees["target"] for r in rows),
            "reproduced": pair(r.reproduced for r in rows),
            "flips": len(mine),
            "flips_editable": sum(1 for f in mine if f.edits),
            "flips_resolved": sum(1 for f in mine if f.resolved),
            "resolved_by_deductive_cause": by_cause}


def summarise(oracle: Sequence[OracleRow], flips: Sequence[FlipRow]) -> ReplayJson:
    labels = sorted({r.planner for r in oracle} | {f.planner for f in flips})
    planners = {label: _planner_part([r for r in oracle if r.planner == label],
                                     [f for f in flips if f.planner == label]) for label in labels}
    return {"replay_version": REPLAY_VERSION, "planners": planners, "oracle": [r.to_json() for r in oracle],
            "flips": [f.to_json() for f in flips]}


def to_markdown(summary: ReplayJson) -> str:
    lines = ["# Interventional replay", "",
             "Oracle: every trial re-planned on the ground-truth FACTs (same planner, seed, rules, gates). "
             "Counterfactual: each cooperation flip re-planned with the suspected `occluded` FACT edited.", ""]
    head = "| planner | N | DA logged | DA oracle | CDA logged | CDA oracle | reproduced | flips | edited | resolved |"
    lines += [head, "|" + "---|" * 10]
    for label, p in summary["planners"].items():
        lines.append("| " + " | ".join([
            label, str(p["n"]), _rate(*p["logged_decision"]), _rate(*p["oracle_decision"]),
            _rate(*p["logged_cooperation"]), _rate(*p["oracle_cooperation"]), _rate(*p["reproduced"]),
            str(p["flips"]), str(p["flips_editable"]), _rate(p["flips_resolved"], p["flips"])]) + " |")
    if summary["flips"]:
        lines += ["", "## Flips", "",
                  "| trial | kind | deductive cause | observed cause | edit | re-planned | resolved |",
                  "|---|---|---|---|---|---|---|"]
        for f in summary["flips"]:
            rp = f["replanned"]
            lines.append("| " + " | ".join([
                f["trial_id"], "MC" if f["kind"] == "missed" else "UCM", f["deductive_cause"],
                f["observed_cause"] or "–", "; ".join(f["edits"]) or "nothing to edit",
                _decision(rp), "yes" if f["resolved"] else "no"]) + " |")
    return "\n".join(lines) + "\n"


def replay_run(run_dir: str | Path, out: str | Path | None = None, oracle: bool = True,
               counterfactual: bool = True, planners: Sequence[str] = (), trust: Trust | None = None) -> ReplayJson:
    """Replay a campaign folder; writes ``replay.json`` and ``replay.md`` into ``out``
    (default ``RUN_DIR/replay``). ``trust``: the rules, robot, model and server the user named
    (:mod:`agrilogic.eval.replay.trust`; by default a record naming any of them is refused).

    Raises:
        InputError: a damaged log, a record naming what the user did not name again, or an
            ``out`` that cannot be created or written (an existing file, a read-only folder).
    """
    root = Path(run_dir)
    path = root / LOG_NAME if root.is_dir() else root
    load_campaign(path)  # refuses a damaged or inconsistent log with file:line
    records = [r for r in TrialLog(path).records() if not planners or record_key(r)[1] in planners]
    if not records:
        raise InputError(str(path), "no records to replay" + (f" for {', '.join(planners)}" if planners else ""))
    records = trusted_records(records, trust or Trust(), str(path))
    target = Path(out) if out else (root if root.is_dir() else root.parent) / "replay"
    with disk_errors(target, "create the replay folder"):
        target.mkdir(parents=True, exist_ok=True)
    rows = oracle_replay(records) if oracle else []
    flips = counterfactual_replay(records) if counterfactual else []
    summary = summarise(rows, flips)
    write_json(target / "replay.json", summary)
    with disk_errors(target / "replay.md", "write"):
        write_atomic(target / "replay.md", to_markdown(summary))
    summary["written"] = [str(target / "replay.json"), str(target / "replay.md")]
    return summary
