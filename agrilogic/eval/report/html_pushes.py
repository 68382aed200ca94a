"""The per-trial viewer's push part: every executed push as measured in MuJoCo, the closed
loop's looks and revisions (the record fields of agrilogic/sim/push_loop.py) and, under a
perception model, what the robot's own look saw (agrilogic/eval/report/html_looks.py)."""

from __future__ import annotations

from html import escape
from pathlib import Path

from agrilogic.eval.records.execution_json import LoopJson
from agrilogic.eval.records.trial_json import ExecutionJson
from agrilogic.eval.report.html_looks import looks_html


def _n(x: float | None, fmt: str = "{:.2f}") -> str:
    return "–" if x is None else fmt.format(x)


def pushes_html(execution: ExecutionJson, log_dir: Path | None = None) -> str:
    """One row per push and one line per revision, then the robot's looks where they were recorded
    (:mod:`agrilogic.eval.report.html_looks`; their images from ``log_dir``, the log's folder);
    empty for a record without pushes (old logs)."""
    pushes = execution.get("pushes") or []
    loop = execution.get("loop") or {}
    if not pushes and not loop.get("revisions"):
        return aims_html(loop)
    rows = "".join(
        f"<tr><td>{p.get('index')}</td><td>{escape(str(p.get('object_id')))}</td>"
        f"<td>{escape(str(p.get('direction')))} ({escape(str(p.get('orientation')))})</td>"
        f"<td>{'yes' if p.get('contact_occluder') else 'no'}</td>"
        f"<td>{_n(p.get('occluder_displacement_m'), '{:.3f}')}</td>"
        f"<td>{_n(p.get('visible_fraction_before'))} → {_n(p.get('visible_fraction_after'))}</td>"
        f"<td>{_n(p.get('access_rays_blocked_before'), '{}')} → {_n(p.get('access_rays_blocked_after'), '{}')}"
        f" of {p.get('access_rays_total')}</td><td>{'clear' if p.get('clear_after') else 'blocked'}</td></tr>"
        for p in pushes)
    table = ("<table><tr><th>action</th><th>occluder</th><th>direction</th><th>touched</th>"
             "<th>moved [m]</th><th>visible fraction</th><th>leaf-blocked access rays</th><th>look</th></tr>"
             f"{rows}</table>")
    revs = "".join(
        f"<li>after push {r.get('after_push')}: {escape(str(r.get('verdict')))}"
        f"{' (' + escape(', '.join(r.get('violations') or [])) + ')' if r.get('violations') else ''}"
        f"{': ' + escape(str(r.get('reason'))) if r.get('reason') else ''}</li>"
        for r in loop.get("revisions") or [])
    head = (f"<p><b>Pushes</b> (protocol {escape(str(loop.get('protocol', 'single')))}, "
            f"{loop.get('observations', len(pushes))} look(s), end {escape(str(loop.get('end', '–')))}, "
            f"extra time {_n(loop.get('extra_time_s'))} s)</p>")
    return (head + table + (f"<ul>{revs}</ul>" if revs else "") + aims_html(loop) + looks_html(execution, log_dir)
            + no_push_html(execution))


def aims_html(loop: LoopJson) -> str:
    """The looks after an approach under ``--aim access`` (agrilogic/sim/aim.py): the
    orientation it had, its blocked access rays, and the orientation and arm kept, or why none."""
    items = []
    aims = loop.get("aims")
    for a in aims if isinstance(aims, list) else []:
        if not isinstance(a, dict):  # a run log is untrusted: an entry that is no object shows nothing
            continue
        kept = (f"approached with {escape(str(a.get('chosen')))} ({escape(str(a.get('side')))} arm)"
                if a.get("chosen") else f"kept as it was: {escape(str(a.get('reason')))}")
        rays = a.get("blocked")
        best = min((b[1] for b in (rays if isinstance(rays, list) else [])
                    if isinstance(b, list) and len(b) > 1 and isinstance(b[1], int)), default=None)
        items.append(f"<li>{escape(str(a.get('at')))}: {escape(str(a.get('before')))} with "
                     f"{escape(str(a.get('blocked_before')))} leaf-blocked access ray(s), the best orientation "
                     f"{_n(best, '{}')}; {kept}</li>")
    return f"<p><b>Aimed approach</b></p><ul>{''.join(items)}</ul>" if items else ""


def no_push_html(execution: ExecutionJson) -> str:
    """The no-push counterfactual (agrilogic/eval/trial/counterfactual.py): what the approach alone
    did in a copy of the scene; empty where it was not recorded."""
    alone = execution.get("no_push")
    if not alone:
        return ""
    acc = alone.get("access") or {}
    rays = f", {acc.get('leaf_blocked')} of {acc.get('rays')} access rays leaf-blocked" if acc else ""
    why = f" ({escape('; '.join(alone.get('reasons') or []))})" if alone.get("reasons") else ""
    return (f"<p><b>Approach alone</b> (no push, in a copy of the scene): "
            f"{escape(str(alone.get('outcome')))}{rays}{why}</p>")
