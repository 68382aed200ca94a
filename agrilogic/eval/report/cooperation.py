"""The cooperation tables of report.md and RESULTS.md: single shot beside the closed loop.

Rendered from :mod:`agrilogic.eval.metrics.cooperation` (raw records); empty when the records
hold no cooperative reference. The paper's cooperative mean execution time is 9.8 s (Table 11).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import cast

from agrilogic.eval.metrics.cooperation import (
    ACCESS_LABEL,
    aim_rows,
    counterfactuals,
    label_counts,
    protocol_rows,
    push_rows,
)
from agrilogic.eval.records.trial_json import TrialJson

PAPER_COOP_TIME_S = 9.8  # the paper's mean execution time of a cooperative trial [s] (Table 11)


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(r) + " |" for r in rows), ""]


def _per(n: int, d: int) -> str:
    return "–" if d == 0 else f"{n / d:.2f}"


def _s(x: float) -> str:
    return "–" if math.isnan(x) else f"{x:.1f}"


def _frac(n: int, d: int) -> str:
    return f"{n}/{d}" if d else "–"


Groups = Sequence[tuple[str, Sequence[TrialJson]]]  # (row name, its raw records); "" = one run
RowsOf = Callable[[Sequence[TrialJson]], list[list[str]]]  # one table row per protocol (or direction, label)


def _named(groups: Groups, header: Sequence[str], rows_of: RowsOf) -> list[str]:
    named = any(name for name, _ in groups)
    rows = [[name, *r] if named else list(r) for name, raws in groups for r in rows_of(raws)]
    if not rows:
        return []
    return _table((("row",) if named else ()) + tuple(header), rows)


def _one(raws: Sequence[TrialJson] | Groups) -> Groups:
    if raws and isinstance(raws[0], tuple):
        return cast(Groups, raws)
    return (("", cast(Sequence[TrialJson], raws)),)


def protocol_table(raws: Sequence[TrialJson] | Groups) -> list[str]:
    """Per protocol: cooperative success, pushes and re-observations per cooperative trial, extra
    and total execution time, trials with a safety risk."""
    def rows(rs: Sequence[TrialJson]) -> list[list[str]]:
        return [[p.protocol, _frac(p.cooperative_success, p.cooperative), _per(p.pushes, p.cooperative),
                 _per(p.observations, p.with_loop) if p.with_loop else "not recorded",
                 _s(p.extra_time_s) if p.with_loop else "not recorded", _s(p.exec_time_s),
                 _frac(p.success, p.trials), _frac(p.safety_risk, p.trials)] for p in protocol_rows(rs)]

    return _named(_one(raws), ("protocol", "cooperative: success", "pushes / coop. trial",
                               "re-observations / coop. trial", "extra time / coop. trial [s]",
                               f"execution time / coop. trial [s] (paper {PAPER_COOP_TIME_S})",
                               "all trials: success", "all trials: safety risk"), rows)


def push_table(raws: Sequence[TrialJson] | Groups) -> list[str]:
    """Per protocol and push direction: contact with the occluder, its displacement and the
    target's Δ visible fraction (median [first quartile, third quartile])."""
    def rows(rs: Sequence[TrialJson]) -> list[list[str]]:
        return [[p.protocol, p.direction, str(p.pushes),
                 _frac(p.contact, p.contact_measured) if p.contact_measured else "not recorded",
                 p.displacement_m.text(3), p.delta_visible.text(2)] for p in push_rows(rs)]

    return _named(_one(raws), ("protocol", "direction", "pushes", "touched the occluder",
                               "occluder displacement [m]", "Δ visible fraction"), rows)


def counterfactual_table(raws: Sequence[TrialJson] | Groups) -> list[str]:
    """Per protocol: how often the approach alone would have succeeded, the push was needed, and
    the push made things worse."""
    def rows(rs: Sequence[TrialJson]) -> list[list[str]]:
        return [[c.protocol, str(c.recorded), _frac(c.alone_success, c.recorded), _frac(c.needed, c.recorded),
                 _frac(c.worse, c.recorded)] for c in counterfactuals(rs)]

    return _named(_one(raws), ("protocol", "trials with a push", "approach alone succeeds", "push needed",
                               "push made it worse"), rows)


def aim_table(raws: Sequence[TrialJson] | Groups) -> list[str]:
    """Per protocol with ``--aim access`` looks: the trials that looked around an approach (cooperative
    or not), the looks, those whose re-aimed approach ran, and how many of those trials succeeded."""
    def rows(rs: Sequence[TrialJson]) -> list[list[str]]:
        return [[a.protocol, str(a.trials), str(a.cooperative), str(a.looks), _frac(a.kept, a.looks),
                 _frac(a.success, a.trials), _frac(a.cooperative_success, a.cooperative)] for a in aim_rows(rs)]

    return _named(_one(raws), ("protocol", "trials that aimed an approach", "of them cooperative",
                               "looks around an approach", "re-aimed approach ran", "those trials: success",
                               "cooperative ones: success"), rows)


def label_table(raws: Sequence[TrialJson] | Groups) -> list[str]:
    """Per cooperation label in the log: cooperative references, those a leaf occludes, and of
    those the ones whose approach alone had access."""
    def known(n: int) -> str:
        return "not recorded" if n < 0 else str(n)

    def rows(rs: Sequence[TrialJson]) -> list[list[str]]:
        return [[lc.rule, str(lc.trials), str(lc.cooperative), known(lc.occlusion_cooperative),
                 known(lc.approach_alone_clear)] for lc in label_counts(rs)]

    return _named(_one(raws), ("cooperation label", "trials", "cooperative references", "occluded by a leaf",
                               "occluded, approach alone clear"), rows)


def cooperation_section(raws: Sequence[TrialJson] | Groups, heading: str = "##") -> list[str]:
    """The whole section (empty when no record has a cooperative reference or a push); ``raws``:
    one run's records, or (row name, records) groups, one table line per row and protocol."""
    groups = _one(raws)
    every = [r for _, rs in groups for r in rs]
    if not any(bool((r.get("reference") or {}).get("cooperation"))
               or (r.get("execution") or {}).get("pushes") for r in every):
        return []
    rules = {str((r.get("reference") or {}).get("cooperation_rule") or "occlusion") for r in every}
    note = ("The label: a trial is cooperative when a leaf occludes its target and the approach alone has no "
            "access (rays from the approach pose, on the canopy as drawn)." if rules == {ACCESS_LABEL} else
            "The label of these records is (also) the older one: a leaf occluding the target is cooperative.")
    return [f"{heading} Cooperation: single shot and closed loop", "", note,
            "Times are simulated seconds; spreads are median [first quartile, third quartile].", "",
            *protocol_table(groups), *push_table(groups), *aim_table(groups), *counterfactual_table(groups),
            *label_table(groups)]
