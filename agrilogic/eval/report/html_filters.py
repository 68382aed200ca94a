"""The per-trial viewer's filters: outcome, reference task, decision agreement and free text.

:func:`filter_bar` returns the controls and one inline script (no external files) that shows
only the ``.trial`` elements of its container matching every filter, and says how many are
shown. Each trial element carries ``data-outcome``, ``data-task`` and ``data-da``
(:func:`data_attrs`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from html import escape

from agrilogic.eval.metrics.breakdown import OUTCOMES, TASK_NAMES, outcome_of, tasks_present
from agrilogic.eval.records.record import TrialRecord

SCRIPT = """(function(){var root=document.getElementById(%s);if(!root)return;
var f=function(n){return root.querySelector('[data-filter="'+n+'"]');};
var items=root.querySelectorAll('.trial'),count=root.querySelector('.filter-count');
function apply(){var o=f('outcome').value,t=f('task').value,d=f('da').value,q=f('text').value.trim().toLowerCase(),n=0;
for(var i=0;i<items.length;i++){var e=items[i];var ok=(!o||e.dataset.outcome===o)&&(!t||e.dataset.task===t)&&
(!d||e.dataset.da===d)&&(!q||e.textContent.toLowerCase().indexOf(q)>=0);e.hidden=!ok;if(ok)n++;}
count.textContent=n+' of '+items.length+' trials shown';}
['outcome','task','da','text'].forEach(function(n){f(n).addEventListener('input',apply);f(n).addEventListener('change',apply);});
apply();})();"""


def data_attrs(t: TrialRecord) -> str:
    """The attributes the filters read, for one trial's element."""
    return (f' class="trial" data-outcome="{escape(outcome_of(t))}" data-task="{escape(t.task_ref)}" '
            f'data-da="{"yes" if t.decision_agrees else "no"}"')


def _select(name: str, label: str, options: Sequence[tuple[str, str]]) -> str:
    opts = "".join(f'<option value="{escape(v)}">{escape(text)}</option>' for v, text in options)
    return f'<label>{escape(label)} <select data-filter="{name}"><option value="">all</option>{opts}</select></label> '


def filter_bar(trials: Sequence[TrialRecord]) -> str:
    """The filter controls for ``trials`` (only the outcomes and tasks that occur are offered)."""
    present = {outcome_of(t) for t in trials}
    outcomes = [(k, text) for k, text in OUTCOMES if k in present]
    tasks = [(k, TASK_NAMES.get(k, k)) for k in tasks_present(trials)]
    return ('<p class="filters">' + _select("outcome", "Outcome", outcomes) + _select("task", "Task", tasks)
            + _select("da", "Decision", [("yes", "agrees (DA)"), ("no", "disagrees")])
            + '<label>Search <input type="search" data-filter="text" placeholder="trial id, FACT, violation">'
            '</label> <span class="filter-count"></span></p>')


def script(container_id: str) -> str:
    """The inline script that runs the filters of the container with this id."""
    return f"<script>{SCRIPT % json.dumps(container_id)}</script>"
