"""The top of report.md: the settings that produced the trials, then a five-line summary with 95 %
Wilson intervals beside the rates (:mod:`agrilogic.eval.metrics.wilson`).

The settings are the run's own ``campaign.json`` (the options that define its trials, as the
campaign wrote them); a plain per-trial table has none, and the header says so.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from agrilogic import jsonio
from agrilogic.errors import InputError
from agrilogic.eval.campaign.definition import CONFIG_NAME
from agrilogic.eval.metrics.wilson import with_interval
from agrilogic.eval.records.labels import shown
from agrilogic.eval.report.tables import Report

#: The summary's five lines: (label, ((name, metric key), ...)).
SUMMARY_LINES: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = (
    ("validity", (("V_plan", "v_plan"), ("V_strict", "v_strict"), ("PSR", "psr"))),
    ("decisions", (("DA", "da"), ("CDA", "cda"), ("TSA", "tsa"))),
    ("execution", (("ASR", "asr"), ("successful and safe", "ss"))),
    ("grounding", (("HR", "hr"), ("UEPR", "uepr"))),
)


def _flat(value: jsonio.JsonValue, prefix: str = "") -> list[tuple[str, str]]:
    if isinstance(value, Mapping):
        out: list[tuple[str, str]] = []
        for k, v in value.items():
            out += _flat(v, f"{prefix}{k}.")
        return out
    items = [v for v in value if isinstance(v, Mapping)] if isinstance(value, list) else []
    if isinstance(value, list) and value and len(items) == len(value):
        return [(prefix.rstrip("."), "; ".join(", ".join(f"{k} {v}" for k, v in item.items() if v is not None)
                                              for item in items))]
    shown = "n/a (not set)" if value is None else ", ".join(map(str, value)) if isinstance(value, list) else value
    return [(prefix.rstrip("."), str(shown) if str(shown) != "" else "(none)")]


def campaign_settings(run_dir: Path | None) -> jsonio.JsonObject | None:
    """The run's ``campaign.json``, or None (no run folder, no file, or not a JSON object)."""
    if run_dir is None or not (run_dir / CONFIG_NAME).is_file():
        return None
    try:
        data = jsonio.read(run_dir / CONFIG_NAME, CONFIG_NAME)  # bounded like every JSON input
    except InputError:
        return None
    return data if isinstance(data, dict) else None


def settings_markdown(run_dir: Path | None, source: str) -> list[str]:
    """The "Settings" section: every option of the run's ``campaign.json``, or why there are none."""
    config = campaign_settings(run_dir)
    if config is None:
        return ["## Settings", "", f"The trials come from `{source}`, a per-trial table or log without a "
                "`campaign.json`: the settings that produced them are not recorded here.", ""]
    rows = [shown(f"- `{key}`: {value}") for key, value in _flat(config)]  # data: escaped, never raw
    return ["## Settings", "", f"The options of this run (`{CONFIG_NAME}` of the run folder), which decide its "
            "trials:", "", *rows, ""]


def summary_lines(report: Report) -> list[str]:
    """Five lines: validity, decisions, execution, grounding, cooperation flips; 95 % Wilson intervals."""
    v = report.values
    lines = []
    for label, metrics in SUMMARY_LINES:
        parts = [f"{name} {with_interval(v[key])}" for name, key in metrics if key in v]
        lines.append(f"- {label}: " + ", ".join(parts))
    a = report.attribution
    lines.append(f"- cooperation flips: {len(a.flips)} of {report.n} trials, perception-attributable "
                 f"{with_interval(a.perception)}")
    return lines


def summary_markdown(report: Report) -> list[str]:
    """The "Summary" section (95 % Wilson score intervals beside the rates)."""
    return ["## Summary", "", f"{report.n} trials; 95% Wilson score intervals beside the rates.", "",
            *summary_lines(report), ""]
