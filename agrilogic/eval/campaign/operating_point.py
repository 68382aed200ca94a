"""A scene-graph model's operating point: the admission gate's tau_det, chosen on validation trials.

The paper's Table 1 gives tau_det = 0.05 for its own detector; another model's scores are
calibrated its own way. :func:`run_operating_point` runs, on the same trials, one
``--perception gt`` campaign and one ``--perception sgg[:MODEL] --tau-det S`` campaign per S
(each resumable, in ``out/gt`` and ``out/tau<S>``). For each S and planner it counts the trials
whose decision (task, target, cooperation) planned on the model's graph equals the one planned
on the ground truth (:func:`decision_agreement`; the target is mapped to the ground-truth object
it shows), and it picks the S with the highest mean agreement over the planners (ties: the
lower S). :func:`write_operating_point` records the choice as ``operating_point`` in the model's
``config.json``, which ``sgg predict`` and ``campaign --perception sgg`` then use when no
``--tau-det`` is given (``perception.shipped.operating_tau_det``).

Run it on a campaign seed other than the test trials': a threshold chosen on the trials it is
measured on is chosen on the test set.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TextIO

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.campaign.definition import Campaign
from agrilogic.eval.campaign.executors import Executor
from agrilogic.eval.campaign.runner import run_campaign
from agrilogic.eval.metrics.rate import Rate
from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.records.log_writer import LOG_NAME, write_json
from agrilogic.eval.records.record import TrialRecord
from agrilogic.eval.trial.spec import default_tau_det, parse_perception, resolve_checkpoint
from perception.digest import DIGEST, read_digest, verify_files, write_digest
from perception.shipped import CONFIG, SHIPPED_DIR


def decision_agreement(model: Sequence[TrialRecord], truth: Sequence[TrialRecord]) -> dict[str, Rate]:
    """Per planner label: the trials (paired by trial id) whose decision on the model's graph
    equals the decision on the ground truth's. A trial without a plan on either side disagrees."""
    by_id = {r.trial_id: r for r in truth}
    counts: dict[str, list[int]] = {}
    for r in model:
        other = by_id.get(r.trial_id)
        if other is None:
            continue
        c = counts.setdefault(r.planner or "?", [0, 0])
        c[1] += 1
        c[0] += int(r.task_pred is not None
                    and (r.task_pred, r.target_pred, r.coop_pred)
                    == (other.task_pred, other.target_pred, other.coop_pred))
    return {label: Rate(ok, n) for label, (ok, n) in sorted(counts.items())}


def _tau_dir(tau: float) -> str:
    return f"tau{tau:g}"


def run_operating_point(campaign: Campaign, taus: Sequence[float], out: str | Path,
                        executor_factory: Callable[[], Executor] | None = None,
                        progress: bool = True, stream: TextIO | None = None) -> dict[str, Any]:
    """The campaigns, the agreement table and the choice; writes ``operating_point.json`` and
    ``operating_point.md`` into ``out``.

    Raises:
        InputError: the perception is not ``sgg[:MODEL]``, or a threshold is outside [0, 1].
    """
    kind, model, _ = parse_perception(campaign.trial.perception)
    if kind != "sgg":
        raise InputError("--perception", f"the operating point is a scene-graph model's: give sgg or sgg:MODEL, "
                                         f"got {campaign.trial.perception!r}")
    if not taus:
        raise InputError("--taus", "give at least one tau_det")
    for t in taus:
        if not 0.0 <= t <= 1.0:
            raise InputError("--taus", f"tau_det must be in [0, 1], got {t:g}")
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    # the model's campaigns first: their first trial loads torch before the first EGL render of this
    # process (the other order crashes torchvision, agrilogic/eval/trial/run.py)
    runs = [(_tau_dir(t), dataclasses.replace(campaign.trial, tau_det=t)) for t in taus]
    runs += [("gt", dataclasses.replace(campaign.trial, perception="gt", tau_det=default_tau_det("gt")))]
    for name, trial in runs:
        executor = executor_factory() if executor_factory else None
        run_campaign(dataclasses.replace(campaign, trial=trial), root / name, executor, progress=progress,
                     stream=stream)
    truth = load_campaign(root / "gt" / LOG_NAME).records
    means: dict[float, float] = {}
    rows: list[dict[str, Any]] = []
    for t in taus:
        agreement = decision_agreement(load_campaign(root / _tau_dir(t) / LOG_NAME).records, truth)
        means[t] = sum(r.rate for r in agreement.values()) / len(agreement) if agreement else 0.0
        rows.append({"tau_det": t, "mean": means[t], "agreement": {k: v.to_json() for k, v in agreement.items()}})
    best = max(taus, key=lambda t: (means[t], -t))
    result = {"model": str(resolve_checkpoint(str(model))), "perception": campaign.trial.perception,
              "seed": campaign.seed, "trials": campaign.trials,
              "planners": [p.label for p in campaign.planners], "rows": rows, "tau_det": best}
    write_json(root / "operating_point.json", result)
    write_atomic(root / "operating_point.md", operating_point_markdown(result))
    return result


def operating_point_markdown(result: dict[str, Any]) -> str:
    labels = result["planners"]
    lines = [f"# Operating point of `{result['perception']}` (campaign seed {result['seed']})", "",
             "Decision agreement: trials whose task, target and cooperation planned on the model's graph equal "
             "those planned on the ground truth's.", "",
             "| tau_det | " + " | ".join(labels) + " | mean |", "|---:|" + "---:|" * (len(labels) + 1)]
    for row in result["rows"]:
        cells = []
        for label in labels:
            a = row["agreement"].get(label)
            cells.append("–" if a is None else str(Rate(a["numerator"], a["denominator"])))
        lines.append(f"| {row['tau_det']:g} | " + " | ".join(cells) + f" | {row['mean']:.2f} |")
    lines += ["", f"Chosen: tau_det = {result['tau_det']:g} (the highest mean; ties: the lower tau_det)."]
    return "\n".join(lines) + "\n"


def write_operating_point(result: dict[str, Any]) -> Path:
    """Record the chosen tau_det (and how it was chosen) in the model's ``config.json``.

    Raises:
        InputError: the model has no readable ``config.json``, or it is a model shipped inside an installed
            package (installed files are never written; copy its folder and pass the copy). In a source
            checkout (a ``.git`` beside ``perception/``) the shipped model's config is the checkout's to edit
            (then update its digest, ``perception.shipped.SHIPPED_SHA256``). A folder with a ``digest.json``
            must match it before the edit, and is re-sealed after it.
    """
    model = Path(result["model"])
    config = (model if model.is_dir() else model.parent) / CONFIG
    checkout = (SHIPPED_DIR.parents[1] / ".git").exists()
    if not checkout and config.resolve().is_relative_to(SHIPPED_DIR.resolve()):
        raise InputError("--write", f"{config.parent.name} ships inside the package, whose files are never written; "
                                    f"copy {config.parent} to a folder of yours and pass that folder as the model")
    sealed = (config.parent / DIGEST).is_file()
    if sealed:  # a damaged folder is not re-sealed: its files must match their digest before the edit
        verify_files(config.parent, read_digest(config.parent))
    try:
        meta = json.loads(config.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(str(config), f"cannot read the model's config ({exc})") from None
    taus = ", ".join(f"{row['tau_det']:g}" for row in result["rows"])
    meta["operating_point"] = {
        "tau_det": result["tau_det"],
        "chosen_on": f"campaign seed {result['seed']}, {result['trials']} trials (validation trials, not the "
                     f"test trials): the highest mean decision agreement with the ground truth's decisions over "
                     f"{', '.join(result['planners'])}, among tau_det {taus}",
        "agreement": {f"{row['tau_det']:g}": {k: round(v["rate"], 3) for k, v in row["agreement"].items()
                                                if v["rate"] is not None} for row in result["rows"]},
    }
    write_atomic(config, json.dumps(meta, indent=1) + "\n")
    if sealed:  # the configuration changed on purpose: its digest with it (perception/digest.py)
        write_digest(config.parent)
    return config
