"""Cooperation as access, measured: the single-shot and closed-loop protocols per cooperative trial,
each push's effect by direction, the no-push counterfactual, and the two readings of the label.

Everything is read from raw trial records (the fields of ``record["execution"]``: ``pushes``,
``loop``, ``no_push``; ``record["reference"]``: ``cooperation``, ``cooperation_rule``,
``cooperation_occlusion``). A field a record lacks is "not measured" and counts nowhere; an old
record's protocol is ``single`` and its cooperation label is the ``occlusion`` reading.

* A *cooperative trial* is one whose reference is cooperative (the label in force in its log).
* Its *pushes* are the executed pushes (``execution.pushes``); its *re-observations* are
  ``execution.loop.observations``; its *extra time* is ``execution.loop.extra_time_s`` [s].
* Per push: ``contact_occluder`` (the tool touched the occluder), ``occluder_displacement_m``,
  Δ visible fraction = ``visible_fraction_after - visible_fraction_before``.
* The counterfactual (``execution.no_push``, agrilogic/eval/trial/counterfactual.py): the push
  was *needed* when the approach alone failed; it *made things worse* when the approach alone
  succeeded and the trial did not.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from agrilogic.eval.records.trial_json import LoopJson, PushJson, TrialJson

#: The label's readings (agrilogic/sim/labels.py): a record without ``cooperation_rule`` is ``occlusion``.
ACCESS_LABEL, OCCLUSION_LABEL = "access", "occlusion"


def protocol(raw: TrialJson) -> str:
    """``single`` or ``closed``: the record's loop protocol (``single`` when not recorded)."""
    ex = raw.get("execution") or {}
    loop = ex.get("loop") or {}
    cfg = raw.get("config") or {}
    return str(loop.get("protocol") or cfg.get("loop") or "single")


def label_rule(raw: TrialJson) -> str:
    """The cooperation label the record's reference was drawn with."""
    return str((raw.get("reference") or {}).get("cooperation_rule") or OCCLUSION_LABEL)


@dataclass(frozen=True)
class Spread:
    """Median and quartiles of a sample (``n`` = 0: nothing measured, the values are nan)."""

    n: int
    median: float
    q1: float
    q3: float

    @classmethod
    def of(cls, values: Iterable[float]) -> Spread:
        xs = np.asarray([float(v) for v in values], dtype=np.float64)
        if xs.size == 0:
            return cls(0, float("nan"), float("nan"), float("nan"))
        q1, med, q3 = np.percentile(xs, [25, 50, 75])
        return cls(int(xs.size), float(med), float(q1), float(q3))

    def text(self, digits: int = 2) -> str:
        if self.n == 0:
            return "–"
        return f"{self.median:.{digits}f} [{self.q1:.{digits}f}, {self.q3:.{digits}f}]"


@dataclass(frozen=True)
class ProtocolRow:
    """One protocol's cooperative trials (counts; times in simulated seconds)."""

    protocol: str
    trials: int  # every trial of the protocol
    cooperative: int  # of them, with a cooperative reference
    cooperative_success: int  # reached the target with access (the record's success)
    pushes: int  # executed pushes over the cooperative trials
    observations: int  # re-observations over the cooperative trials
    with_loop: int  # cooperative trials that record execution.loop (observations, extra time)
    extra_time_s: float  # mean extra time per cooperative trial with a loop record [s]
    exec_time_s: float  # mean execution time per executed cooperative trial [s]
    safety_risk: int  # trials (all, not only cooperative) with a safety event
    success: int  # trials (all) that succeeded


@dataclass(frozen=True)
class PushRow:
    """Every executed push of one protocol in one direction (``*`` = all directions)."""

    protocol: str
    direction: str
    pushes: int
    contact: int  # of them, the tool touched the occluder
    contact_measured: int  # of them, with a contact_occluder field
    displacement_m: Spread
    delta_visible: Spread


@dataclass(frozen=True)
class Counterfactual:
    """The no-push counterfactual over one protocol's trials that record it."""

    protocol: str
    recorded: int  # trials with execution.no_push
    alone_success: int  # the approach alone succeeded
    needed: int  # the approach alone failed: the push was needed
    worse: int  # the approach alone succeeded and the trial did not: the push made it worse


@dataclass(frozen=True)
class AimRow:
    """The looks around an approach (``execution.loop.aims``, ``--aim access``) over one protocol's
    trials, cooperative or not."""

    protocol: str
    trials: int  # trials with at least one look around an approach
    cooperative: int  # of them, with a cooperative reference
    looks: int  # looks over those trials (before and after an approach)
    kept: int  # looks whose re-screened approach ran (an orientation and arm kept)
    success: int  # of the trials, those that succeeded
    cooperative_success: int  # of the cooperative ones, those that succeeded


@dataclass(frozen=True)
class LabelCount:
    """The cooperative references of one label reading and how many of them the approach alone
    would have reached with access (known only for records that carry both readings)."""

    rule: str
    trials: int
    cooperative: int  # references cooperative under the reading in force
    occlusion_cooperative: int  # references a leaf occludes (the occlusion reading); -1: not recorded
    approach_alone_clear: int  # occluded by a leaf, yet the approach alone had access; -1: not recorded


def _cooperative(raw: TrialJson) -> bool:
    return bool((raw.get("reference") or {}).get("cooperation"))


def _pushes(raw: TrialJson) -> list[PushJson]:
    return list((raw.get("execution") or {}).get("pushes") or [])


def protocol_rows(raws: Sequence[TrialJson]) -> tuple[ProtocolRow, ...]:
    """One row per protocol present, ``single`` first."""
    out = []
    for name in sorted({protocol(r) for r in raws}, key=lambda p: (p != "single", p)):
        mine = [r for r in raws if protocol(r) == name]
        coop = [r for r in mine if _cooperative(r)]
        loops: list[LoopJson] = [lp for lp in ((r.get("execution") or {}).get("loop") for r in coop) if lp]
        times = [float(t) for r in coop
                 if (r.get("execution") or {}).get("executed") and (t := r["execution"].get("exec_time_s")) is not None]
        out.append(ProtocolRow(
            name, len(mine), len(coop), sum(1 for r in coop if (r.get("execution") or {}).get("success")),
            sum(len(_pushes(r)) for r in coop), sum(int(lp.get("observations") or 0) for lp in loops),
            len(loops), float(np.mean([float(lp.get("extra_time_s") or 0.0) for lp in loops])) if loops
            else float("nan"), float(np.mean(times)) if times else float("nan"),
            sum(bool((r.get("execution") or {}).get("safety_events")) for r in mine),
            sum(bool((r.get("execution") or {}).get("success")) for r in mine)))
    return tuple(out)


def _delta(p: PushJson) -> float | None:
    before, after = p.get("visible_fraction_before"), p.get("visible_fraction_after")
    return None if before is None or after is None else float(after) - float(before)


def push_rows(raws: Sequence[TrialJson]) -> tuple[PushRow, ...]:
    """Per protocol: all pushes (direction ``*``), then one row per direction, alphabetical."""
    out = []
    for name in sorted({protocol(r) for r in raws}, key=lambda p: (p != "single", p)):
        pushes = [p for r in raws if protocol(r) == name for p in _pushes(r)]
        if not pushes:
            continue
        dirs = sorted({str(p.get("direction") or "?") for p in pushes})
        for d in ("*", *dirs):
            mine = [p for p in pushes if d == "*" or str(p.get("direction") or "?") == d]
            measured = [p for p in mine if p.get("contact_occluder") is not None]
            out.append(PushRow(
                name, d, len(mine), sum(bool(p["contact_occluder"]) for p in measured), len(measured),
                Spread.of(float(m) for p in mine if (m := p.get("occluder_displacement_m")) is not None),
                Spread.of(x for x in (_delta(p) for p in mine) if x is not None)))
    return tuple(out)


def counterfactuals(raws: Sequence[TrialJson]) -> tuple[Counterfactual, ...]:
    """Per protocol with at least one recorded counterfactual."""
    out = []
    for name in sorted({protocol(r) for r in raws}, key=lambda p: (p != "single", p)):
        rec = [r for r in raws if protocol(r) == name and (r.get("execution") or {}).get("no_push")]
        if not rec:
            continue
        alone = [bool(r["execution"]["no_push"].get("success")) for r in rec]
        ok = [bool(r["execution"].get("success")) for r in rec]
        out.append(Counterfactual(name, len(rec), sum(alone), sum(not a for a in alone),
                                  sum(a and not s for a, s in zip(alone, ok, strict=True))))
    return tuple(out)


def aim_rows(raws: Sequence[TrialJson]) -> tuple[AimRow, ...]:
    """Per protocol with at least one recorded aim (agrilogic/sim/aim.py)."""
    out = []
    for name in sorted({protocol(r) for r in raws}, key=lambda p: (p != "single", p)):
        aimed = [r for r in raws if protocol(r) == name
                 and ((r.get("execution") or {}).get("loop") or {}).get("aims")]
        if not aimed:
            continue
        looks = [a for r in aimed for a in ((r.get("execution") or {}).get("loop") or {}).get("aims") or []
                 if isinstance(a, dict)]  # a run log is untrusted: an entry that is no object counts nowhere
        coop = [r for r in aimed if _cooperative(r)]
        out.append(AimRow(name, len(aimed), len(coop), len(looks), sum(bool(a.get("chosen")) for a in looks),
                          sum(bool(r["execution"].get("success")) for r in aimed),
                          sum(bool(r["execution"].get("success")) for r in coop)))
    return tuple(out)


def label_counts(raws: Sequence[TrialJson]) -> tuple[LabelCount, ...]:
    """Per label reading in the log (``occlusion`` for old records): cooperative references, and
    where the record carries the occlusion reading too, those whose approach alone was clear."""
    out = []
    for rule in sorted({label_rule(r) for r in raws}):
        mine = [r["reference"] for r in raws if label_rule(r) == rule]
        both = [ref for ref in mine if "cooperation_occlusion" in ref]
        occ = sum(bool(ref["cooperation_occlusion"]) for ref in both) if both else -1
        clear = (sum(bool(ref["cooperation_occlusion"]) and not bool(ref["cooperation"]) for ref in both)
                 if both else -1)
        if rule == OCCLUSION_LABEL and not both:
            occ = sum(bool(ref["cooperation"]) for ref in mine)  # the old label is the occlusion reading
        out.append(LabelCount(rule, len(mine), sum(bool(ref["cooperation"]) for ref in mine), occ, clear))
    return tuple(out)
