"""What a resumed run must agree with: ``campaign.json``, the planners' options, the rules' content,
and the records already in the log.

A campaign continues a run directory only when nothing that decides a trial's record changed:

* the trial-defining options (seed, perception, mix, size, arms, gates, rules paths, ...);
* each planner already in the run keeps its options (for the llm planner every
  :class:`~agrilogic.planners.llm.LLMOptions` field: ``--max-repairs``, ``--temperature``,
  ``--llm-url``, ``--model`` ...; only ``--llm-threads``, a resource, may change);
* the rules' **content**: ``campaign.json`` keeps a SHA-256 of every ``.lp`` file, the packaged
  ``asp/`` and each ``--rules`` path, and an edited file is refused even under the same path;
* every record in the log is a trial of this run: its index within the trial count, its pair
  id, seed and scenario those of :func:`~agrilogic.eval.campaign.definition.plan_trials`, its
  planner label one of the run's planners (a record pasted from another run is refused, not
  counted by the report).

Each refusal is one :class:`~agrilogic.errors.InputError` line. Planners may be added, and
``--trials`` raised, on a later run. ``campaign.json`` is read with the bounds of every JSON
input (:mod:`agrilogic.jsonio`) and checked for the shape the campaign writes.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from agrilogic import jsonio
from agrilogic.errors import InputError
from agrilogic.eval.campaign.definition import CAMPAIGN_VERSION, CONFIG_NAME, Campaign, plan_trials
from agrilogic.eval.records.labels import shown
from agrilogic.eval.records.log_writer import LOG_NAME
from agrilogic.eval.records.trial_json import TrialJson
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig
from agrilogic.planners.base import PLANNER_NAMES
from agrilogic.solver.ruleset import packaged_dir

#: llm options that may change between runs of one directory (a resource, not a definition).
FREE_LLM_OPTIONS = frozenset({"n_threads"})
#: The key of the rules digests in ``campaign.json``.
RULES_KEY = "rules_sha256"


def rules_digest(paths: Sequence[str]) -> dict[str, str]:
    """SHA-256 of the rules a run loads: ``asp/`` (the packaged files) and each ``--rules`` path,
    over every ``.lp`` file's relative name and bytes.

    Raises:
        InputError: a ``--rules`` path that does not exist or cannot be read.
    """
    out = {"asp/": _digest(packaged_dir())}
    for item in paths:
        out[str(item)] = _digest(Path(item))
    return out


def _digest(p: Path) -> str:
    h = hashlib.sha256()
    try:
        files = sorted(p.rglob("*.lp")) if p.is_dir() else [p]
        for f in files:
            h.update(f"{f.relative_to(p).as_posix() if p.is_dir() else f.name}\0".encode())
            h.update(hashlib.sha256(f.read_bytes()).digest())
    except OSError as exc:
        raise InputError(f"--rules {p}", f"cannot read the rules ({exc.strerror or exc})") from None
    return h.hexdigest()


def read_config(path: Path) -> dict[str, Any]:
    """``campaign.json`` read strictly: bounded JSON, an object with the keys and kinds the
    campaign writes (planner labels among those a campaign can write).

    Raises:
        InputError: ``campaign.json: problem``, one line.
    """
    old = jsonio.read(path, "campaign config")
    if not isinstance(old, dict):
        raise InputError(str(path), f"not a campaign config (a JSON {type(old).__name__}, not an object)")

    def bad(key: str, expected: str) -> InputError:
        return InputError(str(path), f"not a campaign config ({key} must be {expected}; got "
                          f"{shown(repr(old.get(key)))[:80]}); move it away to start over")

    if old.get("version") != CAMPAIGN_VERSION:
        raise bad("version", str(CAMPAIGN_VERSION))
    if not isinstance(old.get("seed"), int) or isinstance(old.get("seed"), bool):
        raise bad("seed", "an integer")
    if not isinstance(old.get("trial"), dict):
        raise bad("trial", "an object")
    trials = old.get("trials")
    if trials is not None and (not isinstance(trials, int) or isinstance(trials, bool) or trials < 0):
        raise bad("trials", "null or an integer >= 0")
    planners = old.get("planners")
    if not isinstance(planners, list) or not all(isinstance(p, dict) for p in planners):
        raise bad("planners", "a list of objects")
    for p in planners:
        name, decoding = p.get("planner"), p.get("decoding")
        if name not in PLANNER_NAMES or not (decoding is None or isinstance(decoding, str)) \
                or p.get("label") != PlannerSpec(str(name), decoding).label:
            raise bad("planners", "planners a campaign writes (planner rules|asp|llm, label rules|asp|llm-MODE)")
    if RULES_KEY in old and not (isinstance(old[RULES_KEY], dict)
                                 and all(isinstance(v, str) for v in old[RULES_KEY].values())):
        raise bad(RULES_KEY, "an object of digests")
    return old


def check_run_config(out: Path, campaign: Campaign) -> dict[str, Any]:
    """Create ``campaign.json``'s content, or check a resumed run against it; returns the merged config.

    Raises:
        InputError: the run directory was started with other trial-defining options, other
            options of a planner it already has, or other rules content; or its
            ``campaign.json`` is not one a campaign wrote.
    """
    path = out / CONFIG_NAME
    digests = rules_digest(campaign.trial.rules)
    current = {"version": CAMPAIGN_VERSION, **campaign.defining(), RULES_KEY: digests,
               "trials": campaign.trials, "planners": [p.to_json() for p in campaign.planners]}
    if not path.exists() and not path.is_symlink():
        return current
    old = read_config(path)
    for key, value in campaign.defining().items():
        was = old.get(key)
        if key == "trial" and isinstance(was, dict):
            # options added since the run started were at their defaults then
            was = {**TrialConfig().to_json(), **was}
        if was != value:
            refuse(path, f"{key}{first_difference(was, value)}")
    for name, digest in old.get(RULES_KEY, {}).items():  # runs started before the digest have none
        if name in digests and digests[name] != digest:
            refuse(path, f"the content of the rules {name} changed: sha256 was {digest[:12]}..., "
                   f"now {digests[name][:12]}...")
    known = {p["label"]: p for p in old["planners"]}
    for p in campaign.planners:
        if p.label in known:
            diff = planner_difference(known[p.label], p.to_json())
            if diff:
                refuse(path, f"planner {p.label}{diff}")
    merged = list(old["planners"]) + [p.to_json() for p in campaign.planners if p.label not in known]
    trials = [t for t in (old.get("trials"), campaign.trials) if t is not None]
    return {**old, RULES_KEY: digests, "trials": max(trials) if trials else None, "planners": merged}


def refuse(path: Path, what: str) -> None:
    raise InputError(str(path), f"this run was started with other options ({what}); "
                     "resume with the same options or use another --out")


def planner_difference(old: Mapping[str, object], new: Mapping[str, object]) -> str:
    """Where a planner's options differ (``.llm.max_repairs: was 3, now 1``), ignoring
    :data:`FREE_LLM_OPTIONS`; "" when they agree."""
    def defining(p: Mapping[str, object]) -> dict[str, object]:
        llm = p.get("llm")
        llm = {k: v for k, v in llm.items() if k not in FREE_LLM_OPTIONS} if isinstance(llm, dict) else llm
        return {"planner": p.get("planner"), "decoding": p.get("decoding"), "llm": llm}

    a, b = defining(old), defining(new)
    return "" if a == b else first_difference(a, b)


def first_difference(old: object, new: object, where: str = "") -> str:
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(set(old) | set(new), key=str):
            if old.get(k) != new.get(k):
                return first_difference(old.get(k), new.get(k), f"{where}.{k}")
    return f"{where}: was {shown(repr(old))[:120]}, now {shown(repr(new))[:120]}"


def check_records(records: Iterable[TrialJson], campaign: Campaign, merged: Mapping[str, Any],
                  root: Path) -> None:
    """Refuse a record that is not a trial of this run (another seed, an index beyond the trial
    count, a pair id or scenario that is not the trial's, a planner the run does not have).

    Raises:
        InputError: ``RUN/trials.jsonl: record ID is not a trial of this run (why)``.
    """
    specs = {s.index: s for s in plan_trials(merged.get("trials"), campaign.trial.mix, campaign.seed)}
    labels = {p["label"] for p in merged["planners"]}
    for r in records:
        cfg = r.get("config") or {}
        index, label = cfg.get("index"), cfg.get("label", cfg.get("planner"))
        spec = specs.get(index) if isinstance(index, int) and not isinstance(index, bool) else None
        if spec is None:
            why = f"index {shown(repr(index))[:40]} is not one of the run's {len(specs)} trials"
        elif label not in labels:
            why = f"planner {shown(repr(label))[:40]} is not one of the run's ({', '.join(sorted(labels))})"
        elif cfg.get("pair") != spec.pair_id or r.get("seed") != spec.seed:
            why = (f"trial {index} is pair {spec.pair_id} with seed {spec.seed}, the record says "
                   f"{shown(repr(cfg.get('pair')))[:40]} with seed {shown(repr(r.get('seed')))[:40]}")
        elif cfg.get("scenario", spec.scenario) != spec.scenario:
            why = f"trial {index} is scenario {spec.scenario}, the record says {shown(repr(cfg.get('scenario')))[:40]}"
        else:
            continue
        raise InputError(str(root / LOG_NAME), f"record {shown(r.get('trial_id'))[:80]} is not a trial of this "
                         f"run ({why}); move it away (or the log) to resume")
