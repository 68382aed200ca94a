"""The self-contained HTML page: tables, embedded images, and one section per campaign trial."""

from __future__ import annotations

import base64
import re
from pathlib import Path

from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.html import table_html, to_html
from agrilogic.eval.report.tables import Table, build_report, build_tables

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
RUN = FIXTURES / "run"


def _page_for_run() -> str:
    log = load_campaign(RUN / "trials.jsonl")
    report = build_report(log.records, "run")
    return to_html(report, build_tables(report), {"fig.png": b"\x89PNG fake"}, log.records, log.raw, RUN)


def test_the_page_references_nothing_outside_itself() -> None:
    page = _page_for_run()
    assert page.startswith("<!DOCTYPE html>")
    for src in re.findall(r'src="([^"]+)"', page):
        assert src.startswith("data:image/png;base64,"), src
    assert "<link" not in page and "<script src" not in page  # the filters' script is inline
    assert re.findall(r"<script[^>]*>", page) == ["<script>"]


def test_campaign_trials_get_image_facts_attempts_and_outcome() -> None:
    page = _page_for_run()
    image = base64.b64encode((RUN / "images" / "t1.png").read_bytes()).decode("ascii")
    assert image in page  # t1's image is there; t2's file is missing and simply left out
    assert 'id="trial-t1"' in page and 'id="trial-t2"' in page and 'id="trial-t3"' in page
    assert "rel(3,occluded,7) (missing: in the ground truth, not admitted)" in page  # t2's lost relation
    assert "unknown_object" in page and "asp/verify/fact.lp:12" in page  # t2's violation with its rule
    assert "object 9 does not exist; use only ids in the FACTs" in page  # the repair sent
    assert "no plan (repair_budget: no valid plan after 3 repairs)" in page


def test_a_plain_table_gets_one_row_per_trial() -> None:
    trials = load_table(FIXTURES / "good.csv")
    report = build_report(trials, "good.csv")
    page = to_html(report, build_tables(report), {}, trials)
    assert page.count("<tr><td>") >= len(trials)
    assert "<td>invalid_plan</td>" in page


def test_cells_are_escaped_and_matches_coloured() -> None:
    out = table_html(Table("k", "<T>", ("a", "Match"), (("<b>", "no"),), "n & m"))
    assert "&lt;b&gt;" in out and "&lt;T&gt;" in out and "n &amp; m" in out
    assert '<td class="no">no</td>' in out


def test_a_reobserve_trial_shows_the_withheld_plan_and_its_uncertain_facts() -> None:
    import json

    from agrilogic.eval.records.log import record_from_json

    raw = json.loads((RUN / "trials.jsonl").read_text(encoding="utf-8").splitlines()[0])
    candidate, raw["plan"] = raw["plan"], None
    raw["execution"] = {"executed": False, "success": False, "abort_reason": None, "exec_time_s": None,
                        "safety_events": []}
    raw["confidence"] = {"mode": "reobserve", "outcome": "re-observe", "uncertain_facts": ["rel(3,occluded,7)"],
                         "candidate_plan": candidate}
    t = record_from_json(raw)
    report = build_report([t], "run")
    page = to_html(report, build_tables(report), {}, [t], [raw], RUN)
    assert "re-observe (--confidence reobserve): the candidate harvest target 3 rests on uncertain FACTs " \
           "rel(3,occluded,7)" in page
    assert "re_observe" in page  # its outcome category
