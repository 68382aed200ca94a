"""The per-trial viewer's robot's looks and second view: what the robot saw beside what the
simulator measured.

* Under ``--loop closed --perception sgg`` each push record carries ``seen``, the robot's own
  look at the frame rendered after it (agrilogic/eval/trial/look.py): whether the target was
  matched to a detected fruit, the flexible occluders the rules found on it, and so whether the
  view was clear. :func:`looks_html` sets that beside the simulator's access rays of the same
  push, says whether the two agree, and embeds the look's image (``look-LABEL-K.png``).
* With ``campaign --second-view`` a withheld decision's record carries ``second_view``
  (agrilogic/eval/trial/second_view.py): :func:`second_view_html` shows the camera offset, what
  the fusion matched, added and dropped, the first decision and the outcome after fusion, the
  timings and the view's image.

Every image goes through :func:`agrilogic.eval.report.embed.image_html` (a PNG or JPEG inside the
run, at most 8 MiB), by its path relative to the run directory, also for a planner view's log.
A record without these fields (older logs, other loops and perceptions) adds nothing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from html import escape
from pathlib import Path

from agrilogic.eval.records.trial_json import ExecutionJson, TrialJson
from agrilogic.eval.report.embed import image_html, run_root
from agrilogic.eval.report.header import campaign_settings

#: The confidence check's outcome after fusion, in words (agrilogic/eval/trial/withhold.py).
OUTCOME_WORDS = {"plan": "released (it rests on no uncertain FACT)", "re-observe": "still withheld (re-observe)",
                 None: "not checked (no plan would have been executed)"}


def _map(x: object) -> Mapping[str, object]:
    return x if isinstance(x, Mapping) else {}


def _seq(x: object) -> Sequence[object]:
    return x if isinstance(x, list) else []


def _n(x: object, fmt: str = "{:.2f}") -> str:
    return fmt.format(x) if isinstance(x, int | float) and not isinstance(x, bool) else "–"


def _text(x: object) -> str:
    return escape(str(x))


def _figure(name: object, log_dir: Path, alt: str, caption: str, what: str) -> str:
    """``caption``: HTML (its data parts escaped by the caller)."""
    root = run_root(log_dir)  # the record names its images relative to the run, also in a planner view
    return (f"<figure>{image_html(name, root, alt, what, root)}<figcaption class='note'>{caption}"
            "</figcaption></figure>")


def looks_html(execution: ExecutionJson, log_dir: Path | None = None) -> str:
    """The robot's look after each push beside the simulator's measurement; empty when no push
    record carries ``seen``. ``log_dir``: the log's folder (None: no images)."""
    pushes: Sequence[Mapping[str, object]] = execution.get("pushes") or []
    looked = [(p, s) for p in pushes if (s := _map(p.get("seen")))]
    if not looked:
        return ""
    loop: Mapping[str, object] = execution.get("loop") or {}
    rows, figures = [], []
    agreeing = 0
    for p, s in looked:
        sim_clear, robot_clear = bool(p.get("clear_after")), bool(s.get("clear"))
        agreeing += sim_clear == robot_clear
        target = (f"seen (matched within {_n(s.get('target_match_m'), '{:.4f}')} m)" if s.get("target_seen")
                  else "not seen")
        occluders = ", ".join(map(str, _seq(s.get("flexible_occluders")))) or "none"
        rows.append(
            f"<tr><td>{_text(p.get('index'))}</td><td>{'clear' if sim_clear else 'blocked'}: "
            f"{_n(p.get('access_rays_blocked_after'), '{}')} of {_n(p.get('access_rays_total'), '{}')} access rays "
            f"leaf-blocked, visible fraction {_n(p.get('visible_fraction_after'))}</td>"
            f"<td>{'clear' if robot_clear else 'not clear'}</td><td>{escape(target)}</td>"
            f"<td>{escape(occluders)}</td><td>{_n(s.get('objects'), '{}')}</td>"
            f"<td class=\"{'yes' if sim_clear == robot_clear else 'no'}\">"
            f"{'agree' if sim_clear == robot_clear else 'disagree'}</td>"
            f"<td>{_n(s.get('perceive_s'))}</td></tr>")
        if log_dir is not None and s.get("image"):
            figures.append(_figure(s.get("image"), log_dir, f"look after action {p.get('index')}",
                                   f"The robot's look after action {_text(p.get('index'))} ({_text(s.get('image'))}).",
                                   "look image"))
    count = loop.get("looks_agreeing_with_simulator")
    count = count if isinstance(count, int) and not isinstance(count, bool) else agreeing
    first = looked[0][1]  # a push record has ``seen`` only where the robot's look decided (push_loop.py)
    head = (f"<p><b>The robot's looks</b> (perception {_text(first.get('perception', '–'))}, "
            f"{_text(first.get('source', '–'))}): the robot's look decided whether the view was clear; "
            "the simulator's access rays agreed on "
            f"{count} of {len(looked)} look(s).</p>")
    table = ("<table><tr><th>after action</th><th>simulator (access rays)</th><th>robot's look</th><th>target</th>"
             "<th>flexible occluders seen</th><th>objects detected</th><th>robot vs simulator</th>"
             f"<th>perception [s]</th></tr>{''.join(rows)}</table>")
    return head + table + "".join(figures)


def second_view_on(log_dir: Path | None) -> bool:
    """Whether the run's ``campaign.json`` says ``--second-view`` (False without one)."""
    config = campaign_settings(None if log_dir is None else run_root(log_dir))
    return _map((config or {}).get("trial")).get("second_view") is True


def _plan_words(plan: object) -> str:
    p = _map(plan)
    if not p:
        return "no plan"
    return f"{_text(p.get('task'))} target {_text(p.get('target_id'))}, cooperation {_text(p.get('cooperation'))}"


def _decision(p: object) -> tuple[object, ...]:
    m = _map(p)
    return (m.get("task"), m.get("target_id"), m.get("cooperation")) if m else ()


def _fusion(fusion: Mapping[str, object]) -> tuple[str, str]:
    """What the fusion did (counts, the added and dropped ids) and the matches, folded away."""
    matched = [_map(m) for m in _seq(fusion.get("matched"))]
    added = [_map(a) for a in _seq(fusion.get("added"))]
    dropped = ", ".join(map(str, _seq(fusion.get("dropped"))))
    pairs = ", ".join(f"{_text(m.get('second'))} → {_text(m.get('first'))} ({_n(m.get('distance_m'), '{:.3f}')} m)"
                      for m in matched)
    new = ", ".join(f"{_text(a.get('second'))} → new id {_text(a.get('fused'))}" for a in added)
    text = (f"{len(matched)} object(s) matched to the first view's, {len(added)} added"
            f"{' (' + new + ')' if new else ''}, {len(_seq(fusion.get('dropped')))} left out (outside the "
            f"first image, or of a class not added){' (' + escape(dropped) + ')' if dropped else ''}")
    folded = (f"<details><summary>Matched objects (second view → first view)</summary><p>{pairs}</p></details>"
              if pairs else "")
    return text, folded


def _fused_scores(record: Mapping[str, object], facts: Sequence[object]) -> str:
    """The score each uncertain ``rel(S,P,O)`` has in the fused scene (``scene.predicted``)."""
    relations = [_map(r) for r in _seq(_map(_map(record.get("scene")).get("predicted")).get("relations"))]
    score = {f"rel({r.get('subject')},{r.get('predicate')},{r.get('object')})": r.get("score") for r in relations}
    return ", ".join(f"{escape(str(f))} {_n(score.get(str(f)), '{:.3f}')}" for f in facts)


def second_view_html(raw: TrialJson, log_dir: Path | None = None, enabled: bool = False) -> str:
    """The record's second view, or, when the campaign ran with ``--second-view`` (``enabled``) and
    this record has none, that it was not taken; empty otherwise (older logs, the option off)."""
    record: Mapping[str, object] = raw
    sv = _map(record.get("second_view"))
    if not sv:
        return ("<p><b>Second view</b>: not taken (this planner's first decision was not withheld).</p>"
                if enabled else "")
    offset = ", ".join(_n(x, "{:+.3f}") for x in _seq(sv.get("offset_m")))
    first = _map(sv.get("first"))
    uncertain = ", ".join(map(str, _seq(first.get("uncertain_facts")))) or "–"
    scores = _fused_scores(record, _seq(first.get("uncertain_facts")))
    outcome = sv.get("outcome")
    conf = _map(record.get("confidence"))
    now = record.get("plan") or (conf.get("candidate_plan") if outcome == "re-observe" else None)
    before = first.get("candidate_plan")
    changed = "the same decision" if _decision(now) == _decision(before) else "a changed decision"
    image = ""
    if log_dir is not None and sv.get("image"):
        image = _figure(sv.get("image"), log_dir, "second view", f"The second view ({_text(sv.get('image'))}).",
                        "second view image")
    words = OUTCOME_WORDS.get(outcome if isinstance(outcome, str) else None, _text(outcome))
    fused, folded = _fusion(_map(sv.get("fusion")))
    if first:
        decided = (f"First view: {_text(first.get('outcome', '–'))}, the candidate {_plan_words(before)} rested on "
                   f"uncertain FACTs {escape(uncertain)}. After fusion: {words}; {_plan_words(now)} ({changed})"
                   f"{'; scores in the fused scene: ' + scores if scores else ''}")
    else:  # --second-view always: taken before any decision, the plan made once on the fused scene
        decided = f"Taken before deciding (--second-view always); on the fused scene: {_plan_words(now)}"
    return (f"<p><b>Second view</b>: taken, the camera moved ({offset}) m along its x, y, z axes; "
            f"{_text(sv.get('source', '–'))} saw {_n(sv.get('objects'), '{}')} object(s); the fused scene has "
            f"{_n(sv.get('objects_fused'), '{}')} objects and {_n(sv.get('relations_fused'), '{}')} relations. "
            f"Fusion: {fused}.</p>{folded}"
            f"<p>{decided}. Time: render {_n(sv.get('render_s'))} s, "
            f"perception {_n(sv.get('perceive_s'))} s, {_n(sv.get('seconds'))} s in all.</p>{image}")
