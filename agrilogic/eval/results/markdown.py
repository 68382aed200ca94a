"""RESULTS.md: the runs, every published metric beside ours, the readings, the replays, the
perception table, and a paragraph generated from the numbers (with hand-written reasons).

Everything here is rendered from :class:`~agrilogic.eval.results.collect.RowResult` values and
the shipped model's ``eval.json``; nothing is typed in by hand except :data:`REASONS`, which
is only printed where the generated comparison says it applies.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from agrilogic.eval.metrics.paper import PUBLISHED
from agrilogic.eval.metrics.rate import Rate
from agrilogic.eval.metrics.wilson import with_interval
from agrilogic.eval.replay.summary import PlannerReplayJson
from agrilogic.eval.report.cooperation import cooperation_section
from agrilogic.eval.report.readings import reading_rows, verdict_text
from agrilogic.eval.results.collect import RowResult
from agrilogic.eval.results.rows import InvocationJson, Settings, new_records
from perception.evaluate import PAPER_TABLE6

#: The comparison groups, by the start of a published number's source.
GROUPS: tuple[tuple[str, str], ...] = (
    ("Table 5", "Tables 5 and 7: validity, agreement, execution"), ("Table 8", "Table 8: task strata"),
    ("Table 9", "Table 9: cooperation-flip attribution"), ("Section 4.7", "Section 4.7: flips"),
    ("Table 10", "Table 10: against the rule baseline"), ("Table 11", "Table 11: execution outcomes"),
    ("Table 13", "Table 13: validity-aware reinterpretation"), ("Section 4.3", "Section 4.3: the trial mix"),
)
#: Headline metrics for the generated paragraph: (key, name, higher is better).
HEADLINE: tuple[tuple[str, str, bool], ...] = (
    ("psr", "PSR", True), ("fne", "FnE", True), ("cas", "CAS", True), ("v_plan", "V_plan", True),
    ("v_strict", "V_strict", True), ("da", "DA", True), ("cda", "CDA", True), ("tsa", "TSA", True),
    ("hr", "HR", False), ("asr", "ASR", True), ("ss", "successful-and-safe", True))
#: Hand-written reasons, printed only where the numbers show the direction:
#: (metric, ahead?, row label | planner kind | perception spec | "*") -> text; the row label's own reason
#: wins (``llm-free``: the paper's free-decoding protocol), then the planner's, then the perception's, then
#: the general one.
REASONS: dict[tuple[str, bool, str], str] = {
    ("hr", True, "*"): "HR: the rules and asp planners read nothing but the FACT set, so they cannot cite an absent "
                       "entity; with `--decoding choices` the language model picks from a menu of verified decisions.",
    ("hr", False, "*"): "HR: the embedded Gemma 3 270M is a 270M-parameter base model, against the paper's "
                        "Llama-3.1-8B-Instruct; free decoding lets it cite ids and tokens outside the FACTs.",
    ("da", True, "*"): "DA/CDA/TSA: the reference decision comes from the same rule sheet (asp/reference.lp) the "
                       "rule planner implements, so on ground-truth FACTs agreement is high by construction.",
    ("da", False, "gt"): "DA/CDA/TSA on ground-truth FACTs: the reference takes the rule sheet's first candidate the "
                         "motion gate accepts; the rules planner keeps Algorithm 1's first choice even when the gate "
                         "then rejects it, and the llm picks among verified decisions, not always the reference's "
                         "(ARI counts the valid ones that executed).",
    ("da", False, "*"): "DA/CDA/TSA: perception errors (missing or false `occluded` FACTs, missed detections) change "
                        "the decision; the attribution and the oracle replay's headroom say how much.",
    ("asr", True, "*"): "ASR: execution is simulated (MuJoCo, docs/sim.md): no actuation noise, slipping or "
                        "deformable fruit, and a plan is only executed after the motion gate accepted it.",
    ("asr", False, "*"): "ASR: plans the motion gate rejects are aborted (Table 11), and a target on a false "
                         "detection can execute but never succeeds.",
    ("fne", True, "*"): "FnE: the planner re-plans around a primitive the motion gate rejects (asp: one repair per "
                        "rejection; llm: the rejection is a repair message), so its accepted plans are feasible.",
    ("fne", False, "rules"): "FnE (rules): Algorithm 1's decision is fixed; when the motion gate rejects it the trial "
                             "aborts as infeasible, where the asp planner re-plans around it.",
    ("fne", False, "llm-free"): "V_plan/FnE (llm free, the paper's protocol): the embedded Gemma 3 270M base model "
                                "ends no trial with a valid plan within its four attempts: an answer either does "
                                "not parse as a plan or breaks a check (most often evidence citing an attribute "
                                "that is not a FACT, a push on the plan's own target, a push without cooperation; "
                                "every attempt's verdict is in the log). The paper's model is "
                                "Llama-3.1-8B-Instruct; `--decoding choices` is our answer to the small model.",
    ("asr", False, "llm-free"): "ASR (llm free): without a valid plan no trial executes (see V_plan).",
    ("da", False, "llm-free"): "DA/TSA (llm free): a trial without a valid plan has no decision to agree; CDA "
                               "counts its missing cooperation as 'no push', which matches the non-cooperative "
                               "references.",
    ("fne", False, "*"): "FnE: the gate rejects plans whose IK or collision check fails on this arm; the RB-Y1 rows "
                         "show how much of it is the robot model.",
}
#: Which reason explains a headline metric.
REASON_OF = {"cda": "da", "tsa": "da", "v_plan": "fne", "v_strict": "fne", "ss": "asr"}


MAPPED_NOTE = ("Under `--perception sgg` the detections carry ids of their own. The logged TSA and DA, and the "
               "oracle replay's logged DA, read the planned target through the record's `gt_id` (the IoU >= 0.5 "
               "match the simulator records on every perceived object; `agrilogic/eval/records/log.py`); a target "
               "on a false detection never agrees.")


def _pct(x: float) -> str:
    return "–" if x != x else f"{100 * x:.1f}"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(_cell(c) for c in r) + " |" for r in rows), ""]


def _wall(s: float) -> str:
    return f"{s / 60:.1f} min" if s >= 60 else f"{s:.0f} s"


def runs_table(results: Sequence[RowResult]) -> list[str]:
    """One line per row: command, N, wall time, machine, commit, status.

    The commit column lists every commit whose invocation added trials to the row's campaign, oldest
    first (a resumed campaign's trials may come from several; a resume that found every trial done
    adds none). Where no logged invocation added any (the campaign folder was run outside
    ``agrilogic results``), the commit is "not logged", as are the command and machine without a log."""
    rows = []
    for r in results:
        last: InvocationJson = r.runs[-1] if r.runs else {}
        m: Mapping[str, object] = last.get("machine") or {}
        campaign_wall = sum(float(x.get("wall_s", 0.0)) for x in r.runs)
        n = f"{r.report.n} / {r.row.trials}" if r.report else f"0 / {r.row.trials}"
        unlogged = "not logged" if r.report else "–"
        wall = "–"
        if r.report:
            wall = f"{_wall(r.trials_wall_s)} (trials); campaign {_wall(campaign_wall) if r.runs else 'not logged'}"
        cmd = f"`{last['command']}`" if last.get("command") and r.report else unlogged
        commits = list(dict.fromkeys(str(x["commit"]) for x in r.runs if x.get("commit") and new_records(x) != 0))
        rows.append([r.row.key, r.row.perception, "RB-Y1" if r.row.robot else "embedded", n, cmd, wall,
                     f"{m.get('cores', '?')} cores, {m.get('cpu', '?')}" if m else unlogged,
                     ", ".join(commits) if commits else unlogged, r.status])
    return _table(("row", "perception", "arm", "N (done / planned)", "command", "wall time", "machine", "commit",
                   "status"), rows)


#: The summary's five lines: (metric key, name).
SUMMARY: tuple[tuple[str, str], ...] = (("v_plan", "V_plan"), ("da", "DA"), ("cda", "CDA"), ("asr", "ASR"),
                                        ("hr", "HR"))


def summary(results: Sequence[RowResult]) -> list[str]:
    """Five lines above the tables: V_plan, DA, CDA, ASR and HR of every measured row, 95 % Wilson
    intervals beside the rates, the paper's value first."""
    done = [r for r in results if r.report is not None]
    if not done:
        return ["## Summary", "", "No row has been measured yet (every row: not run in this session).", ""]
    paper = {p.key: p.printed for p in PUBLISHED if p.unit == "rate"}
    lines = []
    for key, name in SUMMARY:
        cells = [f"{r.row.key} {with_interval(r.report.values[key])}" for r in done
                 if r.report is not None and key in r.report.values]
        lines.append(f"- **{name}** (paper {paper.get(key, 'n/a: not published')}): " + "; ".join(cells))
    return ["## Summary", "", f"{len(done)} of {len(results)} rows measured; 95% Wilson score intervals beside "
            "the rates (a row's N is in the runs table).", "", *lines, ""]


def _published_rows(results: Sequence[RowResult]) -> list[str]:
    done = [r for r in results if r.report is not None]
    out: list[str] = []
    comparisons = [{c.published.source + c.published.key: c.ours for c in r.report.comparison}
                   for r in done if r.report is not None]
    for prefix, title in GROUPS:
        pubs = [p for p in PUBLISHED if p.source.startswith(prefix)]
        if not pubs:
            continue
        out += [f"### {title}", ""]
        rows = [[p.label, p.printed, *(c.get(p.source + p.key, "–") for c in comparisons)] for p in pubs]
        out += _table(("metric", "paper", *(r.row.key for r in done)), rows)
    return out


def _logged_and_oracle(rp: PlannerReplayJson, key: str) -> tuple[list[int], list[int]]:
    """The replay's [agreeing, N] pairs of one reading (``decision`` or ``cooperation``), logged and oracle."""
    if key == "decision":
        return rp["logged_decision"], rp["oracle_decision"]
    return rp["logged_cooperation"], rp["oracle_cooperation"]


def _extra_rows(results: Sequence[RowResult]) -> list[str]:
    done = [r for r in results if r.report is not None]
    if not done:
        return []
    per = [reading_rows(r.report.values) for r in done if r.report is not None]
    rows = [[f"{a[0]}, {a[1]}, {a[2]}" if a[1] != "–" else a[0], a[4], *(p[i][3] for p in per)]
            for i, a in enumerate(per[0])]
    for key, label in (("decision", "DA"), ("cooperation", "CDA")):
        line = [f"Oracle replay: {label} logged → on ground-truth FACTs (headroom)", "–"]
        for r in done:
            rp = r.replay
            if rp is None or not rp.get("oracle_run"):
                line.append("not run" if rp is None else "oracle off for this row (docs/evaluation.md)")
            else:
                (a, n), (b, _) = _logged_and_oracle(rp, key)
                line.append(f"{a}/{n} → {b}/{n} ({b - a:+d})")
        rows.append(line)
    line = ["Counterfactual replay: flips resolved by editing the suspected occluded FACT", "–"]
    for r in done:
        rp = r.replay
        line.append("not run" if rp is None else f"{rp['flips_resolved']}/{rp['flips']} "
                                                 f"({rp['flips_editable']} editable)")
    rows.append(line)
    return ["### Both readings of the paper's ambiguous definitions, and the replays", "",
            *_table(("metric", "paper", *(r.row.key for r in done)), rows), verdict_text(), "",
            *([MAPPED_NOTE, ""] if any(r.row.perception.startswith("sgg") for r in done) else [])]


def paragraph(results: Sequence[RowResult]) -> list[str]:
    """Where each row is ahead of the paper and where behind (from the numbers), then the reasons that apply."""
    paper = {p.key: p for p in PUBLISHED if p.unit == "rate" and p.denominator}
    lines: list[str] = []
    used: set[tuple[str, bool, str]] = set()
    for r in results:
        if r.report is None:
            continue
        ahead: list[str] = []
        behind: list[str] = []
        for key, name, higher in HEADLINE:
            v, p = r.report.values.get(key), paper.get(key)
            if not isinstance(v, Rate) or p is None or not v.denominator or p.denominator is None:
                continue
            ours, theirs = v.rate, (p.numerator or 0) / p.denominator
            if math.isclose(ours, theirs, abs_tol=0.005):
                continue
            better = (ours > theirs) == higher
            (ahead if better else behind).append(f"{name} {_pct(ours)} vs {_pct(theirs)}")
            reason = REASON_OF.get(key, key)
            for kind in (r.row.label, r.row.kind, r.row.perception, "*"):
                if (reason, better, kind) in REASONS:
                    used.add((reason, better, kind))
                    break
        lines.append(f"* **{r.row.key}** (N = {r.report.n}): ahead on {', '.join(ahead) or 'nothing'}; "
                     f"behind on {', '.join(behind) or 'nothing'}.")
    if used:
        lines += ["", "Why (hand-written, shown where the numbers above show the direction):", ""]
        lines += [f"* {REASONS[k]}" for k in REASONS if k in used]
    return [*lines, ""]


def perception_table(eval_json: Path) -> list[str]:
    """Table 6's layout for the shipped model, its frequency baseline, the ceiling and the paper's rows."""
    try:
        ev: dict[str, Any] = json.loads(eval_json.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        return [f"Perception table not available ({eval_json.name}: {exc}).", ""]

    def fmt(row: Sequence[float | None]) -> list[str]:
        return ["GT" if v is None else f"{v:.1f}" for v in row]

    rows: list[list[str]] = []
    for name, part in (("shipped sim-motifs", ev.get("model", {})),
                       ("frequency baseline", ev.get("frequency_baseline", {}))):
        for mode in ("predcls", "sgcls", "sgdet"):
            if mode in part:
                rows.append([f"{name}, {mode}", *fmt(part[mode]["table6_row"])])
    if "ceiling" in ev:
        rows.append(["ceiling (ground truth vs itself)", *fmt(ev["ceiling"]["table6_row"])])
    rows += [[f"paper, {mode}", *fmt(vals)] for mode, vals in PAPER_TABLE6.items()]
    n = next((p.get("num_images") for p in ev.get("model", {}).values() if isinstance(p, Mapping)), "?")
    home = Path(__file__).resolve().parents[3]  # the folder holding the perception package, checkout or site-packages
    where = eval_json.relative_to(home) if eval_json.is_relative_to(home) else eval_json.name
    return ["## Perception (Table 6 layout)", "",
            f"The shipped model (`perception/shipped/sim-motifs`) on the simulated test split ({n} scenes, never "
            f"trained on), read from `{where}` "
            "(not re-evaluated here; `agrilogic sgg eval` recomputes it). The paper's rows come from its field "
            "images, ours from simulated canopies: a different test set, set side by side for the layout only. "
            "The ceiling row scores the ground truth against itself at K = 50: a simulated scene holds 100-300 "
            "relations, so R@50 cannot reach 100 (docs/perception.md).", "",
            *_table(("setting", "OD", "OCA", "Rel R@50", "Rel mR@50", "Attr R@50", "Attr mR@50"), rows)]


def render(results: Sequence[RowResult], settings: Settings, mode: str, generated: str, command: str,
           eval_json: Path) -> str:
    """The whole page."""
    parts = ["# Results", "",
             f"Generated by `{command}` ({mode}) at {generated} from the campaigns listed below: the paper mix "
             f"(11 harvest / 14 prune / 25 thin per 50, 14 cooperative), seed {settings.seed}, "
             f"{settings.width}×{settings.height} images, `--arms {settings.arms}`, `--jobs {settings.jobs}`. "
             "Every rate has its counts; the paper's value is in the second column. The paper's N is 50, so a "
             "count matches only at N = 50: compare rates. Definitions: docs/evaluation.md.", "",
             *summary(results),
             "## Runs", "", *runs_table(results),
             *(["![Headline rates of every measured row; diamonds: the paper (N = 50)](results/summary.svg)", "",
                "Headline rates of every measured row; diamonds: the paper's values (N = 50).", ""]
               if any(r.measured for r in results) else []),
             "## Every published number beside ours", "", *_published_rows(results), *_extra_rows(results),
             *cooperation_section([(r.row.key, r.raw) for r in results if r.raw]),
             "## Ahead of the paper, and behind", "", *paragraph(results)]
    links = [f"[{r.row.key}/{Path(a).name}]({a})" for r in results for a in r.artefacts]
    if links:
        parts += ["## Reports", "", "Per row: " + ", ".join(links) + ". The self-contained HTML reports (every "
                  "trial's image, FACTs and attempts) stay in the campaign folders (`agrilogic report RUN` writes "
                  "report.html).",
                  ""]
    parts += perception_table(eval_json)
    return "\n".join(parts).rstrip() + "\n"
