"""The report as one self-contained HTML page: tables, plots embedded as base64, and every trial.

For a campaign log each trial gets a section with its image (embedded when it is an image
file inside the run, :mod:`agrilogic.eval.report.embed`; else the reason why not), the scene
graph's relations, the admitted FACTs set against the ground truth (missing and false atoms
marked), every attempt with its violations and repair, and the outcome. For a plain table
each trial is one row of flags.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from html import escape
from pathlib import Path

from agrilogic.eval.metrics.breakdown import outcome_of
from agrilogic.eval.records.record import TrialRecord
from agrilogic.eval.records.table import COLUMNS
from agrilogic.eval.records.trial_json import TrialJson
from agrilogic.eval.report.embed import image_html, img_tag
from agrilogic.eval.report.html_filters import data_attrs, filter_bar, script
from agrilogic.eval.report.html_looks import second_view_html, second_view_on
from agrilogic.eval.report.html_pushes import pushes_html
from agrilogic.eval.report.tables import Report, Table

PLOT_CAPTIONS: dict[str, str] = {
    "fig7.png": "End-to-end summary (paper Fig. 7); hollow diamonds: the paper's values.",
    "fig9.png": "Raw vs validity-gated outcomes (paper Fig. 9), over both denominators.",
    "trials.png": "Every trial's indicators.",
    "sgg_recall.png": "Per-predicate recall of the admitted relations against the ground-truth FACTs "
                      "(perception.recall).",
}


def caption(name: str) -> str:
    """The caption of a plot file, also when a planner label is prefixed (``rules-fig7.png``)."""
    return next((text for key, text in PLOT_CAPTIONS.items() if name == key or name.endswith("-" + key)), name)
STYLE = """
body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1200px;color:#222;line-height:1.4}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f2f2f2} td.no{color:#b03a2e;font-weight:600} td.yes{color:#2e7d32}
.note{color:#555;font-size:.9em;max-width:70em} img{max-width:100%} pre{white-space:pre-wrap;background:#f7f7f7;
padding:.5em;font-size:.8em;max-height:20em;overflow:auto} details{margin:.4em 0;border:1px solid #ddd;padding:.4em}
summary{cursor:pointer;font-weight:600} .missing{color:#b03a2e} .false{color:#a66d00} .ok{color:#2e7d32}
.filters{background:#f7f7f7;padding:.5em;border:1px solid #ddd} .filters label{margin-right:1em}
"""


def table_html(t: Table) -> str:
    """One report table as HTML; a 'Match' column is coloured."""
    match_col = t.header.index("Match") if "Match" in t.header else -1
    head = "".join(f"<th>{escape(h)}</th>" for h in t.header)
    body = []
    for row in t.rows:
        cells = "".join(f'<td class="{c}">{escape(c)}</td>' if i == match_col else f"<td>{escape(c)}</td>"
                        for i, c in enumerate(row))
        body.append(f"<tr>{cells}</tr>")
    note = f'<p class="note">{escape(t.note)}</p>' if t.note else ""
    return f'<h2 id="{escape(t.key)}">{escape(t.title)}</h2><table><tr>{head}</tr>{"".join(body)}</table>{note}'


def _flag_table(trials: Sequence[TrialRecord]) -> str:
    cols = list(COLUMNS)
    head = "".join(f"<th>{escape(c)}</th>" for c in cols) + "<th>outcome</th>"
    rows = []
    seen: dict[tuple[type, object], str] = {}  # the cells repeat (true/false/ids): escape each value once

    def cell(v: object) -> str:
        key = (type(v), v)
        text = seen.get(key)
        if text is None:
            shown = "" if v is None else escape(str(v).lower() if isinstance(v, bool) else str(v))
            text = seen[key] = f"<td>{shown}</td>"
        return text

    for t in trials:
        rows.append(f"<tr{data_attrs(t)}>{''.join(cell(getattr(t, c)) for c in cols)}{cell(outcome_of(t))}</tr>")
    return (f'<h2 id="trials">Trials</h2><div id="trials-list">{filter_bar(trials)}<table><tr>{head}</tr>'
            f'{"".join(rows)}</table></div>{script("trials-list")}')


def _atoms(raw: TrialJson) -> str:
    facts = raw.get("facts", {})
    gt, admitted = set(facts.get("ground_truth", [])), set(facts.get("admitted", []))
    rel = sorted(a for a in gt | admitted if a.startswith("rel("))
    items = []
    for a in rel:
        cls, tag = ("ok", "") if a in gt and a in admitted else \
            (("missing", " (missing: in the ground truth, not admitted)") if a in gt else
             ("false", " (false: admitted, not in the ground truth)"))
        items.append(f'<span class="{cls}">{escape(a)}{tag}</span>')
    others = sorted(a for a in admitted if not a.startswith(("rel(", "rel_score(")))
    return (f"<p><b>Relation FACTs</b> ({len(rel)}):<br>{'<br>'.join(items) or '–'}</p>"
            f"<details><summary>All admitted FACTs ({len(admitted)})</summary><pre>"
            f"{escape(chr(10).join(others + sorted(a for a in admitted if a.startswith('rel('))))}</pre></details>")


def _attempts(raw: TrialJson) -> str:
    out = []
    for att in raw.get("attempts", []):
        parse = att.get("parse", {})
        viol = "".join(f"<li><code>{escape(str(v.get('code')))}</code> {escape(str(v.get('message', '')))}"
                       f"{' — ' + escape(str(v['rule'])) if v.get('rule') else ''}</li>"
                       for v in att.get("violations", []))
        out.append(
            f"<details><summary>attempt {att.get('index')} ({escape(str(att.get('kind')))}): "
            f"{'parsed' if parse.get('ok') else 'parse failed'}, {len(att.get('violations', []))} violation(s)"
            f"{', hallucinated' if att.get('hallucinated') else ''}</summary>"
            f"<p>Prompt:</p><pre>{escape(str(att.get('prompt') or '–'))}</pre>"
            f"<p>Raw generation:</p><pre>{escape(str(att.get('raw') or '–'))}</pre>"
            f"{'<p>Parse error: ' + escape(str(parse['error'])) + '</p>' if parse.get('error') else ''}"
            f"<ul>{viol}</ul>"
            f"{'<p>Repair sent: </p><pre>' + escape(str(att['repair'])) + '</pre>' if att.get('repair') else ''}"
            "</details>")
    return "".join(out) or "<p>No generation attempts logged.</p>"


def _trial_section(t: TrialRecord, raw: TrialJson, run_dir: Path | None, second_view: bool = False) -> str:
    scene = raw.get("scene", {}) or {}
    image = ""
    if scene.get("image") and run_dir is not None:  # only an image file inside the run (report/embed.py)
        image = image_html(scene["image"], run_dir, f"trial {t.trial_id}")
    graph = scene.get("predicted") or scene.get("ground_truth")
    rels = "; ".join(f"{r.get('subject')} {r.get('predicate')} {r.get('object')}"
                     for r in (graph.get("relations", []) if graph else [])) or "–"
    plan = raw.get("plan")
    failure = raw.get("failure")
    conf = raw.get("confidence")
    ex = raw.get("execution", {})
    events = ", ".join(f"{e.get('kind')} at {e.get('t_s')} s" for e in ex.get("safety_events", [])) or "none"
    if plan:
        decision = (f"plan: {escape(str(plan.get('task')))} target {escape(str(plan.get('target_id')))}, "
                    f"cooperation {plan.get('cooperation')}")
    elif conf and conf.get("outcome") == "re-observe":
        cand: Mapping[str, object] = conf.get("candidate_plan") or {}
        decision = (f"re-observe (--confidence {escape(str(conf.get('mode')))}): the candidate "
                    f"{escape(str(cand.get('task')))} target {escape(str(cand.get('target_id')))} rests on "
                    f"uncertain FACTs {escape(', '.join(conf.get('uncertain_facts') or []))}")
    else:
        stage, message = (failure.get("stage"), failure.get("message")) if failure else (None, None)
        decision = f"no plan ({escape(str(stage))}: {escape(str(message))})"
    return (f'<details id="trial-{escape(t.trial_id)}"{data_attrs(t)}><summary>{escape(t.trial_id)} — '
            f"{escape(t.task_ref)} — {escape(outcome_of(t))}{' — DA' if t.decision_agrees else ''}</summary>"
            f"{image}<p>Reference: {escape(t.task_ref)} target {escape(str(t.target_ref))}, cooperation "
            f"{t.coop_ref}. {decision}.</p>{second_view_html(raw, run_dir, second_view)}"
            f"<p><b>Scene graph relations</b>: {escape(rels)}</p>{_atoms(raw)}"
            f"<p><b>Attempts</b></p>{_attempts(raw)}"
            f"<p><b>Outcome</b>: {escape(outcome_of(t))}; executed {t.executed}, success {t.success}, "
            f"time {t.exec_time_s} s, safety events: {escape(events)}. Flags: PSR {t.psr}, FnE {t.fne}, "
            f"CAS {t.cas}, HR {t.hallucination}.</p>{pushes_html(ex, run_dir)}</details>")


def plots_html(images: Mapping[str, bytes]) -> str:
    """Every plot as an embedded figure with its caption."""
    return "".join(f"<figure>{img_tag(png, name)}<figcaption class='note'>{escape(caption(name))}"
                   "</figcaption></figure>" for name, png in images.items())


def trials_html(trials: Sequence[TrialRecord], raw: Sequence[TrialJson] | None = None,
                run_dir: Path | None = None, heading: str = "Trials", anchor: str = "trials") -> str:
    """The per-trial part: a section per campaign record, or one row of flags per table row."""
    if raw is not None:
        box, second = f"{anchor}-list", second_view_on(run_dir)  # --second-view: say where none was taken
        return (f'<h2 id="{escape(anchor)}">{escape(heading)}</h2><div id="{escape(box)}">{filter_bar(trials)}'
                + "".join(_trial_section(t, r, run_dir, second) for t, r in zip(trials, raw, strict=True))
                + f"</div>{script(box)}")
    return _flag_table(trials)


def page(title: str, body: str) -> str:
    """A complete self-contained page around ``body``."""
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            f"<title>agrilogic report: {escape(title)}</title><style>{STYLE}</style></head><body>"
            f"<h1>Evaluation report: {escape(title)}</h1>{body}</body></html>\n")


def intro(n: int, not_measured: str | None) -> str:
    """The line under the title (and the not-measured warning of a decision-only run)."""
    text = f"<p class='note'>{n} trials. Every rate is shown with its counts; definitions in docs/evaluation.md.</p>"
    if not_measured:
        text += (f"<p class='note'><b>Execution not measured ({escape(not_measured)})</b>: the trials stopped after "
                 "the motion screening; execution metrics are shown as not measured.</p>")
    return text


def to_html(report: Report, tables: Sequence[Table], images: Mapping[str, bytes], trials: Sequence[TrialRecord],
            raw: Sequence[TrialJson] | None = None, run_dir: Path | None = None) -> str:
    """The complete page (no external files: styles inline, images as data URIs)."""
    return page(report.source, intro(report.n, report.not_measured) + plots_html(images)
                + "".join(table_html(t) for t in tables) + trials_html(trials, raw, run_dir))
