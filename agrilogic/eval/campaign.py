"""A closed-loop evaluation campaign: N trials x planners -> ``RUN_DIR/trials.jsonl``.

The trials come from the ground-truth mix (``--mix paper``: the paper's 11 H / 14 P / 25 T,
14 cooperative), shuffled by the campaign seed; trial k has seed ``seed * 100000 + k`` and pair
id ``t%04d``. Every planner runs on the same trial (same scene, same admitted FACTs): the
records ``t0003-rules`` and ``t0003-llm-free`` are paired.

Resumable. Each record is appended as one line with a single ``write`` followed by flush and
fsync, so a killed campaign leaves at most one torn last line; on start that line is cut off
and every ``(pair id, planner)`` already in the log is skipped. ``campaign.json`` holds the
options that define the trials; resuming with different ones is refused (planners may be
added, and the trial count raised, on a later run).
A log that repeats a trial (the same ``(pair id, planner)`` or trial id twice, e.g. two logs
concatenated) is resolved on resume: the first record of each trial is kept, identical
repeats are dropped and differing ones moved to ``trials.duplicates.jsonl``; the run says so.

When the campaign ends the log is rewritten sorted by trial and planner (atomically: a
temporary file, fsync, rename), so serial and parallel runs give the same file apart from
the timing fields; with several planners, ``RUN_DIR/planners/LABEL/trials.jsonl`` holds each
planner's records alone, a convenience copy (``agrilogic report RUN_DIR`` itself reports every
planner in its own section, and ``--planner LABEL`` one of them).
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import tempfile
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agrilogic.errors import InputError
from agrilogic.eval.campaign_log import Duplicates, split_duplicates
from agrilogic.eval.executors import SerialExecutor, Work
from agrilogic.eval.trial_spec import PlannerSpec, TrialConfig, TrialSpec, parse_perception, resolve_checkpoint

LOG_NAME = "trials.jsonl"
#: Where a resume moves repeated records that differ from the kept one (nothing is deleted).
DUPLICATES_NAME = "trials.duplicates.jsonl"
CONFIG_NAME = "campaign.json"
PLANNERS_DIR = "planners"
CAMPAIGN_VERSION = 1
#: Seeds of consecutive trials: seed * SEED_STRIDE + index.
SEED_STRIDE = 100_000


# ---------------------------------------------------------------------------------------------
# The campaign's definition
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Campaign:
    """What to run: ``trials`` trials under ``trial`` options, each with every planner."""

    trials: int | None
    planners: tuple[PlannerSpec, ...]
    trial: TrialConfig = field(default_factory=TrialConfig)
    seed: int = 0

    def __post_init__(self) -> None:
        if self.trials is not None and self.trials < 0:
            raise InputError("--trials", f"must be >= 0, got {self.trials}")
        if self.seed < 0:
            raise InputError("--seed", f"must be >= 0, got {self.seed}")
        if not self.planners:
            raise InputError("--planner", "give at least one planner")
        labels = [p.label for p in self.planners]
        if len(set(labels)) != len(labels):
            raise InputError("--planner", f"the same planner twice: {', '.join(labels)}")

    def defining(self) -> dict[str, Any]:
        """The options that decide what the trials are (must match when resuming)."""
        return {"seed": self.seed, "trial": self.trial.to_json()}


def mix_counts(mix: str | None) -> str | dict[str, int]:
    """``paper`` or ``NAME=COUNT,...`` (``NAME:COUNT`` also accepted) -> the scenario mix."""
    if mix is None or mix == "paper":
        return "paper"
    counts: dict[str, int] = {}
    for item in filter(None, (s.strip() for s in mix.split(","))):
        sep = "=" if "=" in item else ":"
        name, _, num = item.partition(sep)
        if not num.strip().isdigit():
            raise InputError("--mix", f"expected NAME=COUNT, got {item!r}")
        counts[name.strip()] = counts.get(name.strip(), 0) + int(num)
    if not counts:
        raise InputError("--mix", "empty mix")
    return counts


def trial_seed(seed: int, index: int) -> int:
    return seed * SEED_STRIDE + index


def plan_trials(n: int | None, mix: str | None, seed: int) -> list[TrialSpec]:
    """The campaign's trials: the mix shuffled by ``seed``, repeated (reshuffled) to fill ``n``.

    ``n`` None = one pass over the mix (50 for ``paper``).
    """
    from agrilogic.sim.canopy import scenario_mix

    counts = mix_counts(mix)
    rounds: list[str] = []
    r = 0
    first = list(scenario_mix(counts, seed))
    if not first:
        raise InputError("--mix", "the mix has no trials")
    total = len(first) if n is None else n
    if total > SEED_STRIDE:
        raise InputError("--trials", f"at most {SEED_STRIDE} trials per campaign seed")
    while len(rounds) < total:
        rounds.extend(first if r == 0 else scenario_mix(counts, seed + r * 7919))
        r += 1
    return [TrialSpec(k, f"t{k:04d}", trial_seed(seed, k), rounds[k]) for k in range(total)]


# ---------------------------------------------------------------------------------------------
# The log: atomic appends, torn-tail repair, resume keys
# ---------------------------------------------------------------------------------------------
def record_key(record: Mapping[str, Any]) -> tuple[str, str]:
    cfg = record.get("config", {})
    return str(cfg.get("pair", record.get("trial_id"))), str(cfg.get("label", cfg.get("planner")))


class TrialLog:
    """``trials.jsonl``: one JSON record per line, appended durably."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def repair(self) -> int:
        """Cut a torn last line (a record whose write was interrupted); returns bytes dropped.

        Raises:
            InputError: a complete line in the middle of the log is not a JSON record.
        """
        if not self.path.exists():
            return 0
        data = self.path.read_bytes()
        keep = len(data)
        end = data.rfind(b"\n") + 1
        if end < len(data):  # no newline after the last bytes: the write was cut short
            keep = end
        lines = data[:keep].split(b"\n")
        for n, line in enumerate(lines[:-1], start=1):
            if not line.strip():
                continue
            try:
                json.loads(line)
            except (json.JSONDecodeError, UnicodeDecodeError):
                if n == len(lines) - 1:  # the last complete line itself is damaged: drop it too
                    keep = sum(len(x) + 1 for x in lines[:n - 1])
                else:
                    raise InputError(f"{self.path}:{n}", "not a JSON record (the log is damaged; "
                                     "move it away to start over)") from None
        if keep < len(data):
            with open(self.path, "r+b") as fh:
                fh.truncate(keep)
                fh.flush()
                os.fsync(fh.fileno())
        return len(data) - keep

    def records(self) -> list[dict[str, Any]]:
        if not self.path.exists():
            return []
        out = []
        for line in self.path.read_text(encoding="utf-8").splitlines():
            if line.strip():
                out.append(json.loads(line))
        return out

    def keys(self) -> set[tuple[str, str]]:
        return {record_key(r) for r in self.records()}

    def append(self, record: Mapping[str, Any]) -> None:
        """Append one record as one line: a single write, then flush and fsync."""
        data = (json.dumps(record, separators=(",", ":"), ensure_ascii=False, allow_nan=False) + "\n").encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            view = memoryview(data)
            while view:
                n = os.write(fd, view)
                view = view[n:]
            os.fsync(fd)
        finally:
            os.close(fd)

    def rewrite(self, records: Iterable[Mapping[str, Any]], path: Path | None = None) -> None:
        """Replace the log (or write ``path``) atomically: temporary file, fsync, rename."""
        target = path or self.path
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                for r in records:
                    fh.write(json.dumps(r, separators=(",", ":"), ensure_ascii=False, allow_nan=False) + "\n")
                fh.flush()
                os.fsync(fh.fileno())
            os.chmod(tmp, 0o644)
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise


def _write_json(path: Path, obj: Any) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(json.dumps(obj, indent=2) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def check_run_config(out: Path, campaign: Campaign) -> dict[str, Any]:
    """Create ``campaign.json``, or check a resumed run against it; returns the merged config.

    Raises:
        InputError: the run directory was started with other trial-defining options.
    """
    path = out / CONFIG_NAME
    current = {"version": CAMPAIGN_VERSION, **campaign.defining(),
               "trials": campaign.trials, "planners": [p.to_json() for p in campaign.planners]}
    if not path.exists():
        return current
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(str(path), f"unreadable campaign config ({exc})") from None
    for key, value in campaign.defining().items():
        was = old.get(key)
        if key == "trial" and isinstance(was, dict):
            # options added since the run started were at their defaults then
            was = {**TrialConfig().to_json(), **was}
        if was != value:
            diff = _first_difference(was, value)
            raise InputError(str(path), f"this run was started with other options ({key}{diff}); "
                             f"resume with the same options or use another --out")
    labels = {p["label"] for p in old.get("planners", [])}
    merged = list(old.get("planners", [])) + [p.to_json() for p in campaign.planners if p.label not in labels]
    trials = [t for t in (old.get("trials"), campaign.trials) if t is not None]
    return {**old, "trials": max(trials) if trials else None, "planners": merged}


def _first_difference(old: Any, new: Any, where: str = "") -> str:
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(set(old) | set(new)):
            if old.get(k) != new.get(k):
                return _first_difference(old.get(k), new.get(k), f"{where}.{k}")
    return f"{where}: was {old!r}, now {new!r}"


# ---------------------------------------------------------------------------------------------
# Progress with running metrics
# ---------------------------------------------------------------------------------------------
class RunningMetrics:
    """Per planner: decisions agreeing with the reference (DA), cooperation (CDA), V_plan, ASR."""

    def __init__(self) -> None:
        self.stats: dict[str, dict[str, int]] = {}

    def add(self, record: Mapping[str, Any]) -> None:
        label = record_key(record)[1]
        s = self.stats.setdefault(label, {"n": 0, "da": 0, "cda": 0, "valid": 0, "asr": 0})
        ref, plan, flags = record["reference"], record.get("plan"), record["flags"]
        coop = bool(plan and plan["cooperation"])
        s["n"] += 1
        s["cda"] += coop == bool(ref["cooperation"])
        s["da"] += bool(plan and plan["task"] == ref["task"] and coop == bool(ref["cooperation"])
                        and plan["target_id"] == ref["target_id"])
        s["valid"] += bool(flags["psr"] and flags["fne"] and flags["cas"])
        s["asr"] += bool(record["execution"]["success"])

    def text(self) -> str:
        return " | ".join(f"{label} DA {s['da']}/{s['n']} CDA {s['cda']}/{s['n']} V {s['valid']}/{s['n']} "
                          f"ASR {s['asr']}/{s['n']}" for label, s in self.stats.items())


class Progress:
    """tqdm when installed (and enabled), else one plain line per finished trial."""

    def __init__(self, total: int, done: int, enabled: bool = True, stream: Any = None) -> None:
        self.total, self.done, self.enabled = total, done, enabled
        self.stream = stream or sys.stderr
        self.metrics = RunningMetrics()
        self._bar: Any = None
        self._t0 = time.perf_counter()
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                self._bar = None
            else:
                self._bar = tqdm(total=total, initial=done, unit="rec", file=self.stream, dynamic_ncols=True,
                                 desc="campaign")

    def add_existing(self, records: Iterable[Mapping[str, Any]]) -> None:
        for r in records:
            self.metrics.add(r)

    def update(self, records: Sequence[Mapping[str, Any]]) -> None:
        for r in records:
            self.metrics.add(r)
        self.done += len(records)
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.set_postfix_str(self.metrics.text(), refresh=False)
            self._bar.update(len(records))
        else:
            rate = self.done / max(1e-9, time.perf_counter() - self._t0) * 60
            print(f"campaign [{self.done}/{self.total}] {rate:.1f} rec/min  {self.metrics.text()}",
                  file=self.stream, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


# ---------------------------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CampaignResult:
    out: Path
    log: Path
    written: int
    skipped: int
    total: int
    labels: tuple[str, ...]
    seconds: float
    repaired_bytes: int = 0
    views: tuple[Path, ...] = ()
    duplicates: str = ""  # how a resume resolved repeated records ("" when there were none)

    @property
    def trials_per_min(self) -> float:
        return self.written / self.seconds * 60 if self.seconds > 0 else float("nan")


def check_campaign(campaign: Campaign) -> None:
    """Refuse unusable options before anything starts (one-line errors)."""
    kind, arg, _ = parse_perception(campaign.trial.perception)
    if kind == "sgg":
        resolve_checkpoint(str(arg))
    if campaign.trial.arms not in ("robot", "proxy"):
        raise InputError("--arms", f"expected robot or proxy, got {campaign.trial.arms!r}")
    from agrilogic.sim.render import check_resolution

    check_resolution(campaign.trial.width, campaign.trial.height)
    from agrilogic.eval.trial_confidence import check_modes

    check_modes(campaign.trial.confidence, (p.name for p in campaign.planners))
    for p in campaign.planners:
        if p.name not in ("rules", "asp", "llm"):
            raise InputError("--planner", f"unknown planner {p.name!r} (expected rules, asp or llm)")
        if p.name == "llm":
            try:
                from agrilogic.planners.llm import LLMOptions
            except ImportError as exc:
                raise InputError("--planner llm", f"needs the 'llm' extra: {exc}") from None
            opts = {k: v for k, v in p.llm.items() if k in {f.name for f in dataclasses.fields(LLMOptions)}}
            LLMOptions(**{**opts, "decoding": p.decoding or "free"})


def validate_record(record: Mapping[str, Any]) -> None:
    """The record against the published schema and the report's consistency rules: a runner bug
    must not reach the log."""
    import fastjsonschema

    from agrilogic.eval.campaign_log import _validator, record_from_json

    try:
        _validator()(record)
    except fastjsonschema.JsonSchemaException as exc:
        raise AssertionError(f"{record.get('trial_id')}: the runner wrote a record off the schema: {exc}") from None
    record_from_json(record, str(record.get("trial_id")))


def run_campaign(campaign: Campaign, out: str | Path, executor: Any = None, progress: bool = True,
                 stream: Any = None, limit: int | None = None) -> CampaignResult:
    """Run (or continue) ``campaign`` into ``out``; returns what was written.

    ``limit``: stop after this many trials (tests and benchmarks; a later run continues).
    """
    t0 = time.perf_counter()
    check_campaign(campaign)
    root = Path(out)
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(str(root), f"cannot create the run directory ({exc.strerror})") from None
    merged = check_run_config(root, campaign)
    _write_json(root / CONFIG_NAME, merged)
    log = TrialLog(root / LOG_NAME)
    repaired = log.repair()
    existing, duplicates = resolve_duplicates(log, root)
    done = {record_key(r) for r in existing}
    specs = plan_trials(campaign.trials, campaign.trial.mix, campaign.seed)
    work: list[Work] = []
    for spec in specs:
        missing = tuple(p for p in campaign.planners if (spec.pair_id, p.label) not in done)
        if missing:
            work.append(Work(spec, campaign.trial, missing, str(root)))
    if limit is not None:
        work = work[:limit]
    total = len(specs) * len(campaign.planners)
    skipped = sum(1 for s in specs for p in campaign.planners if (s.pair_id, p.label) in done)
    bar = Progress(total, skipped, enabled=progress, stream=stream)
    bar.add_existing(r for r in existing if record_key(r) in
                     {(s.pair_id, p.label) for s in specs for p in campaign.planners})
    executor = executor or SerialExecutor()
    written = 0
    try:
        for _item, records in executor.run(work):
            for record in records:
                validate_record(record)
                log.append(record)
                written += 1
            bar.update(records)
    finally:
        bar.close()
        executor.close()
    views = finish_log(root, merged)
    return CampaignResult(root, log.path, written, skipped, total, tuple(p.label for p in campaign.planners),
                          time.perf_counter() - t0, repaired, views,
                          duplicates.summary(str(root / DUPLICATES_NAME)) if duplicates.count else "")


def resolve_duplicates(log: TrialLog, root: Path) -> tuple[list[dict[str, Any]], Duplicates]:
    """Drop repeated records from the log before a resume (they would survive the final sort, and
    the report refuses a log with a repeated trial): the first record of each trial stays; a
    repeat that differs from it is first appended to ``DUPLICATES_NAME``, then the log is
    rewritten atomically, so a crash in between loses nothing."""
    records = log.records()
    kept, duplicates = split_duplicates(records, record_key)
    if duplicates.count:
        aside = TrialLog(root / DUPLICATES_NAME)
        for r in duplicates.conflicting:
            aside.append(r)
        log.rewrite(kept)
    return [dict(r) for r in kept], duplicates


def finish_log(root: Path, merged: Mapping[str, Any]) -> tuple[Path, ...]:
    """Sort the log by trial and planner; with several planners write one view per planner."""
    log = TrialLog(root / LOG_NAME)
    records = log.records()
    order = {p["label"]: k for k, p in enumerate(merged.get("planners", []))}

    def key(r: Mapping[str, Any]) -> tuple[int, int, str]:
        pair, label = record_key(r)
        return (int(r.get("config", {}).get("index", 0)), order.get(label, len(order)), pair)

    records.sort(key=key)
    log.rewrite(records)
    labels = sorted({record_key(r)[1] for r in records}, key=lambda lab: order.get(lab, len(order)))
    views = []
    if len(labels) > 1:
        for label in labels:
            mine = []
            for r in records:
                if record_key(r)[1] != label:
                    continue
                view = dict(r)
                scene = dict(view.get("scene") or {})
                if scene.get("image"):
                    scene["image"] = f"../../{scene['image']}"
                view["scene"] = scene
                mine.append(view)
            path = root / PLANNERS_DIR / label / LOG_NAME
            log.rewrite(mine, path)
            views.append(path)
    return tuple(views)


# ---------------------------------------------------------------------------------------------
# The sensitivity sweep over relation quality
# ---------------------------------------------------------------------------------------------
SWEEP_METRICS = (("da", "DA"), ("cda", "CDA"), ("v_plan", "V_plan"), ("hr", "HR"), ("asr", "ASR"),
                 ("ss", "successful+safe"))


def _relation_quality(records: Sequence[Mapping[str, Any]]) -> dict[str, float | None]:
    """Recall and precision of the admitted ``occluded`` FACTs against the ground truth."""
    tp = fn = fp = 0
    for r in records:
        gt = {a for a in r["facts"]["ground_truth"] if a.startswith("rel(") and ",occluded," in a}
        ad = {a for a in r["facts"]["admitted"] if a.startswith("rel(") and ",occluded," in a}
        tp, fn, fp = tp + len(gt & ad), fn + len(gt - ad), fp + len(ad - gt)
    return {"occluded_recall": tp / (tp + fn) if tp + fn else None,
            "occluded_precision": tp / (tp + fp) if tp + fp else None}


def run_sweep(campaign: Campaign, preset: str, scales: Sequence[float], out: str | Path,
              executor_factory: Any = None, progress: bool = True, plots: bool = True,
              stream: Any = None) -> dict[str, Any]:
    """One campaign per relation-error scale (``noise:PRESET@SCALE``), then metrics per scale.

    Writes ``sweep.json``, ``sweep.md`` and ``sweep.png`` (unless ``plots`` is False or
    matplotlib is missing) into ``out``; each scale's campaign lives in ``out/q<SCALE>/`` and
    is resumable like any campaign.
    """
    from agrilogic.eval.campaign_log import load_campaign
    from agrilogic.eval.metrics import compute_all

    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    if not scales:
        raise InputError("--scales", "give at least one scale")
    rows: list[dict[str, Any]] = []
    for q in scales:
        if q < 0:
            raise InputError("--scales", f"scales must be >= 0, got {q:g}")
        trial = dataclasses.replace(campaign.trial, perception=f"noise:{preset}@{q:g}")
        sub = dataclasses.replace(campaign, trial=trial)
        run_dir = root / f"q{q:g}"
        executor = executor_factory() if executor_factory else None
        run_campaign(sub, run_dir, executor, progress=progress, stream=stream)
        raw = TrialLog(run_dir / LOG_NAME).records()
        for p in campaign.planners:
            mine = [r for r in raw if record_key(r)[1] == p.label]
            if not mine:
                continue
            path = run_dir / (f"{PLANNERS_DIR}/{p.label}/{LOG_NAME}" if len(campaign.planners) > 1 else LOG_NAME)
            values = compute_all(load_campaign(path).records)
            row: dict[str, Any] = {"scale": q, "planner": p.label, "n": len(mine), **_relation_quality(mine)}
            for key, _ in SWEEP_METRICS:
                rate = values[key]
                row[key] = rate.to_json()
            rows.append(row)
    result = {"preset": preset, "scales": list(scales), "planners": [p.label for p in campaign.planners],
              "rows": rows}
    _write_json(root / "sweep.json", result)
    (root / "sweep.md").write_text(sweep_markdown(result), encoding="utf-8")
    if plots:
        png = sweep_plot(result)
        if png is not None:
            (root / "sweep.png").write_bytes(png)
            result["plot"] = str(root / "sweep.png")
    return result


def _fmt(rate: Mapping[str, Any]) -> str:
    if rate.get("reason"):  # not measured (--no-execute)
        return str(rate["reason"])
    if not rate["denominator"]:
        return "n/a (0/0)"
    return f"{rate['rate']:.2f} ({rate['numerator']}/{rate['denominator']})"


def sweep_markdown(result: Mapping[str, Any]) -> str:
    head = ["scale", "planner", "occluded recall", "occluded precision", *[name for _, name in SWEEP_METRICS]]
    lines = [f"# Sensitivity sweep: relation errors of `{result['preset']}` scaled", "",
             "Scale 0 = no relation errors, 1 = the preset, 2 = doubled (`perception.noise.scale_relations`). "
             "Recall/precision: admitted `occluded` FACTs against the ground truth.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in result["rows"]:
        rec, prec = row["occluded_recall"], row["occluded_precision"]
        cells = [f"{row['scale']:g}", row["planner"], "–" if rec is None else f"{rec:.2f}",
                 "–" if prec is None else f"{prec:.2f}", *[_fmt(row[k]) for k, _ in SWEEP_METRICS]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def sweep_plot(result: Mapping[str, Any]) -> bytes | None:
    """Decision (DA, CDA, V_plan) and execution (ASR, successful+safe) against the scale."""
    try:
        import io

        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        return None
    fig = Figure(figsize=(9.0, 3.6), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    panels = ((("da", "DA"), ("cda", "CDA"), ("v_plan", "V_plan")), (("asr", "ASR"), ("ss", "successful+safe")))
    titles = ("Decision", "Execution")
    for k, (metrics, title) in enumerate(zip(panels, titles, strict=True)):
        ax = fig.add_subplot(1, 2, k + 1)
        for label in result["planners"]:
            rows = sorted((r for r in result["rows"] if r["planner"] == label), key=lambda r: r["scale"])
            for key, name in metrics:
                xs = [r["scale"] for r in rows if r[key]["denominator"]]
                ys = [r[key]["rate"] for r in rows if r[key]["denominator"]]
                ax.plot(xs, ys, marker="o", label=f"{name} ({label})")
        ax.set_title(title)
        ax.set_xlabel(f"relation error scale ({result['preset']})")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()
