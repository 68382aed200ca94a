"""What a resumed run must agree with (agrilogic/eval/campaign/resume.py): campaign.json read
strictly, the planners' options, the rules' content, and only the run's own trials in its log;
and a log's planner label never becomes a path outside the run."""

from __future__ import annotations

import copy
import json
import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from agrilogic.errors import InputError  # noqa: E402
from agrilogic.eval.campaign.definition import CONFIG_NAME, Campaign, plan_trials  # noqa: E402
from agrilogic.eval.campaign.resume import check_records, check_run_config, read_config  # noqa: E402
from agrilogic.eval.campaign.runner import finish_log, run_campaign  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog, write_json  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "run" / "trials.jsonl"
SMALL = TrialConfig(perception="noise:mild", mix="ripe_leaf_occluded=1,ripe_free=1,dense_unripe=1",
                    width=160, height=90, arms="proxy")
LLM = {"model_path": None, "url": None, "max_repairs": 3, "temperature": 0.2, "top_p": 0.9, "max_tokens": 512,
       "n_ctx": 8192, "n_threads": 1, "timeout_s": 120.0}


def campaign(trial: TrialConfig = SMALL, **llm: Any) -> Campaign:
    return Campaign(3, (PlannerSpec("rules"), PlannerSpec("llm", "free", {**LLM, **llm})), trial, seed=1)


def started(tmp_path: Path, c: Campaign) -> Path:
    write_json(tmp_path / CONFIG_NAME, check_run_config(tmp_path, c))
    return tmp_path


def record(index: int, label: str = "rules", **cfg: Any) -> dict[str, Any]:
    """A schema-valid record of trial ``index`` of :func:`campaign` (fields as the campaign writes them)."""
    spec = plan_trials(3, SMALL.mix, 1)[index] if index < 3 else None
    raw: dict[str, Any] = copy.deepcopy(json.loads(FIXTURE.read_text(encoding="utf-8").splitlines()[0]))
    pair = spec.pair_id if spec else f"t{index:04d}"
    raw["trial_id"] = f"{pair}-{label}"
    raw["seed"] = spec.seed if spec else 100_000 + index
    raw["config"] = {**raw["config"], "planner": label.split("-")[0], "label": label, "pair": pair,
                     "index": index, "scenario": spec.scenario if spec else "ripe_free", **cfg}
    return raw


# -- campaign.json ---------------------------------------------------------------------------
@pytest.mark.parametrize(("text", "problem"), [
    ("[]", "a JSON list, not an object"),
    ('"hello"', "a JSON str, not an object"),
    ("{" * 100 + "}" * 100, "nested deeper"),
    ('{"version": 1, "seed": 1, "trial": {}, "trials": 3, "planners": "rules"}', "planners must be"),
    ('{"version": 1, "seed": "1", "trial": {}, "trials": 3, "planners": []}', "seed must be an integer"),
    ('{"version": 1, "seed": 1, "trial": {}, "trials": 3, "planners": [{"planner": "rules", '
     '"label": "../../other_run"}]}', "planners must be"),
    ("{not json", "malformed JSON"),
])
def test_a_damaged_campaign_json_is_one_line(tmp_path: Path, text: str, problem: str) -> None:
    (tmp_path / CONFIG_NAME).write_text(text)
    with pytest.raises(InputError, match=CONFIG_NAME) as err:
        check_run_config(tmp_path, campaign())
    assert problem in str(err.value)
    with pytest.raises(InputError):
        read_config(tmp_path / CONFIG_NAME)


# -- options ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("option", "value"), [("max_repairs", 1), ("temperature", 0.7),
                                               ("url", "http://127.0.0.1:9/v1"), ("model_path", "other.gguf")])
def test_changed_llm_options_are_refused(tmp_path: Path, option: str, value: Any) -> None:
    run = started(tmp_path, campaign())
    with pytest.raises(InputError, match=f"planner llm-free.llm.{option}: was"):
        check_run_config(run, campaign(**{option: value}))


def test_the_thread_count_may_change(tmp_path: Path) -> None:
    run = started(tmp_path, campaign())
    merged = check_run_config(run, campaign(n_threads=2))
    assert [p["label"] for p in merged["planners"]] == ["rules", "llm-free"]


def test_changed_rules_content_is_refused(tmp_path: Path) -> None:
    rules = tmp_path / "my_rules"
    rules.mkdir()
    (rules / "extra.lp").write_text("% nothing yet\n")
    trial = TrialConfig(**{**SMALL.__dict__, "rules": (str(rules),)})
    run = tmp_path / "run"
    run.mkdir()
    started(run, campaign(trial))
    check_run_config(run, campaign(trial))  # unchanged: fine
    (rules / "extra.lp").write_text("violation(x, y, z, w) :- obj(_, fruit).\n")  # same path, other content
    with pytest.raises(InputError, match=f"the content of the rules {rules} changed"):
        check_run_config(run, campaign(trial))


def test_a_run_started_before_the_digest_resumes(tmp_path: Path) -> None:
    run = started(tmp_path, campaign())
    old = json.loads((run / CONFIG_NAME).read_text())
    del old["rules_sha256"]
    (run / CONFIG_NAME).write_text(json.dumps(old))
    assert "rules_sha256" in check_run_config(run, campaign())


# -- foreign records -------------------------------------------------------------------------
def test_the_runs_own_records_pass(tmp_path: Path) -> None:
    c = campaign()
    merged = check_run_config(tmp_path, c)
    check_records([record(0), record(1, "llm-free"), record(2)], c, merged, tmp_path)


@pytest.mark.parametrize(("bad", "why"), [
    (lambda: record(7), "index 7 is not one of the run's 3 trials"),
    (lambda: {**record(1), "seed": 5}, "with seed 5"),
    (lambda: record(1, "llm-choices"), "planner 'llm-choices' is not one of the run's"),
    (lambda: record(1, "rules", pair="t0099"), "the record says 't0099'"),
    (lambda: {**record(1), "config": {**record(1)["config"], "index": "1"}}, "index '1' is not one"),
    (lambda: record(1, "../../other_run"), "planner '../../other_run' is not one"),
])
def test_a_foreign_record_is_refused(tmp_path: Path, bad: Any, why: str) -> None:
    c = campaign()
    merged = check_run_config(tmp_path, c)
    with pytest.raises(InputError, match="is not a trial of this run") as err:
        check_records([record(0), bad()], c, merged, tmp_path)
    assert why in str(err.value)


def test_resume_refuses_a_foreign_record_before_running_anything(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    c = Campaign(3, (PlannerSpec("rules"),), SMALL, seed=1)
    run_campaign(c, tmp_path, progress=False, limit=0)
    TrialLog(tmp_path / LOG_NAME).append(record(9))
    with pytest.raises(InputError, match="t0009-rules is not a trial of this run"):
        run_campaign(c, tmp_path, progress=False, limit=0)


def test_a_hand_edited_line_on_resume_is_one_line(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    c = Campaign(3, (PlannerSpec("rules"),), SMALL, seed=1)
    run_campaign(c, tmp_path, progress=False, limit=0)
    for line in ("[]", '"hello"', '{"a": NaN}', "[" * 5000 + "]" * 5000):
        (tmp_path / LOG_NAME).write_text(json.dumps(record(0)) + "\n" + line + "\n")
        with pytest.raises(InputError, match=f"{LOG_NAME}:2: not "):
            run_campaign(c, tmp_path, progress=False, limit=0)


# -- labels never become paths outside the run -----------------------------------------------
@pytest.mark.parametrize("label", ["../../other_run", "ABSOLUTE", "..", "."])
def test_a_log_label_cannot_write_outside_the_run(tmp_path: Path, label: str) -> None:
    runs = tmp_path / "runs"
    other = runs / "other_run"
    other.mkdir(parents=True)
    (other / LOG_NAME).write_text("precious\n")
    label = str(other) if label == "ABSOLUTE" else label
    run = runs / "run"
    run.mkdir()
    log = TrialLog(run / LOG_NAME)
    log.rewrite([record(0), record(0, label) | {"trial_id": "t0000-other"}])
    views = finish_log(run, {"planners": [{"label": "rules"}]})
    assert len(views) == 2
    for view in views:
        assert view.resolve().is_relative_to((run / "planners").resolve()), view
    assert (other / LOG_NAME).read_text() == "precious\n"
    assert sorted(p.name for p in runs.iterdir()) == ["other_run", "run"]
    assert len(log.records()) == 2  # the run's own log is not overwritten by a view either
