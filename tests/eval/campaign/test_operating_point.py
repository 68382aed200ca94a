"""``agrilogic campaign operating-point``: the decision agreement per tau_det, the choice, and the
operating point written into a model's config.json (then used when no --tau-det is given)."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from agrilogic.eval.campaign.operating_point import decision_agreement, operating_point_markdown
from agrilogic.eval.records.record import TrialRecord


def rec(trial_id: str, planner: str, task: str | None, target: str | None, coop: bool | None) -> TrialRecord:
    return TrialRecord(trial_id=trial_id, task_ref="thin", task_pred=task, coop_ref=False, coop_pred=coop,
                       target_ref="3", target_pred=target, psr=task is not None, fne=task is not None,
                       cas=task is not None, hallucination=False, executed=False, success=False,
                       safety_risk=False, abort_reason=None if task else "invalid_plan", exec_time_s=None,
                       planner=planner, execution_skipped=task is not None)


def test_decisions_agree_only_when_task_target_and_cooperation_all_match() -> None:
    truth = [rec("t0-asp", "asp", "thin", "3", False), rec("t1-asp", "asp", "prune", "7", True),
             rec("t2-asp", "asp", None, None, None), rec("t0-rules", "rules", "thin", "3", False)]
    model = [rec("t0-asp", "asp", "thin", "3", False),  # agrees
             rec("t1-asp", "asp", "prune", "7", False),  # cooperation differs
             rec("t2-asp", "asp", None, None, None),  # no plan on either side: not an agreement
             rec("t9-asp", "asp", "thin", "3", False),  # not paired: not counted
             rec("t0-rules", "rules", "thin", "false:12", False)]  # a false detection as the target
    got = decision_agreement(model, truth)
    assert (got["asp"].numerator, got["asp"].denominator) == (1, 3)
    assert (got["rules"].numerator, got["rules"].denominator) == (0, 1)


def test_the_table_names_the_choice() -> None:
    rows = [{"tau_det": 0.05, "mean": 0.25, "agreement": {"asp": {"numerator": 1, "denominator": 4, "rate": 0.25}}},
            {"tau_det": 0.5, "mean": 0.5, "agreement": {"asp": {"numerator": 2, "denominator": 4, "rate": 0.5}}}]
    text = operating_point_markdown({"perception": "sgg", "seed": 1, "planners": ["asp"], "rows": rows,
                                     "tau_det": 0.5})
    assert "| 0.5 | 0.50 (2/4) | 0.50 |" in text and "tau_det = 0.5" in text


def _agrilogic(*args: str | Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "agrilogic", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=900, check=False)


def _records(run: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (run / "trials.jsonl").read_text().splitlines()]


def _decision(r: dict[str, Any]) -> tuple[str, str, bool] | None:
    """(task, target as the ground truth names it, cooperation) of a raw record."""
    plan = r["plan"]
    if plan is None:
        return None
    predicted = r["scene"].get("predicted")
    target = str(plan["target_id"])
    if predicted:
        gt_ids = {str(o["id"]): o.get("gt_id") for o in predicted["objects"]}
        target = "false" if gt_ids.get(target) is None else str(gt_ids[target])
    return plan["task"], target, plan["cooperation"]


# looked up, not imported: torchvision must not be imported after another test's MuJoCo EGL render
# in this process (the command itself runs in its own)
HAS_SGG = all(importlib.util.find_spec(m) for m in ("torchvision", "efficientnet_lite_pytorch", "mujoco"))


@pytest.mark.skipif(not HAS_SGG, reason="needs the perception and sim extras")
def test_the_command_runs_the_campaigns_chooses_and_writes_the_operating_point(tmp_path: Path) -> None:
    from perception.digest import read_digest, verify_files, write_digest
    from perception.shipped import CONFIG, DEFAULT_MODEL, SHIPPED_DIR, operating_tau_det

    model = tmp_path / "model"  # a copy: the shipped folder itself stays as it is
    shutil.copytree(SHIPPED_DIR / DEFAULT_MODEL, model)
    write_digest(model)  # a copied folder is sealed by its user (agrilogic sgg seal): its digest lives beside it
    out = tmp_path / "op"
    run = _agrilogic("campaign", "operating-point", "--perception", f"sgg:{model}", "--trials", "2", "--planner",
                     "rules", "--mix", "ripe_free=1,dense_unripe=1", "--arms", "proxy", "--taus", "0.05,0.99",
                     "--out", out, "--no-progress", "--write")
    assert run.returncode == 0, run.stderr[-2000:]
    result = json.loads((out / "operating_point.json").read_text())
    assert [row["tau_det"] for row in result["rows"]] == [0.05, 0.99] and result["seed"] == 1
    assert all(row["agreement"]["rules"]["denominator"] == 2 for row in result["rows"])
    assert result["tau_det"] == max(result["rows"], key=lambda r: (r["mean"], -r["tau_det"]))["tau_det"]
    for name, tau in (("gt", 0.05), ("tau0.05", 0.05), ("tau0.99", 0.99)):
        records = [json.loads(line) for line in (out / name / "trials.jsonl").read_text().splitlines()]
        assert len(records) == 2 and all(r["config"]["gates"]["tau_det"] == tau for r in records)
        assert all(r["config"]["execute"] is False for r in records)  # decisions only
    truth = {r["trial_id"]: _decision(r) for r in _records(out / "gt")}
    for row in result["rows"]:  # an independent count from the raw records
        mine = {r["trial_id"]: _decision(r) for r in _records(out / f"tau{row['tau_det']:g}")}
        agree = sum(d is not None and d == truth[t] for t, d in mine.items())
        assert row["agreement"]["rules"]["numerator"] == agree
    meta = json.loads((model / CONFIG).read_text())
    assert meta["operating_point"]["tau_det"] == result["tau_det"] == operating_tau_det(model)
    assert "campaign seed 1" in meta["operating_point"]["chosen_on"]
    assert "Chosen: tau_det" in run.stdout and "wrote operating_point" in run.stdout
    verify_files(model, read_digest(model))  # --write re-sealed the folder: it still loads


def test_a_ground_truth_perception_or_a_bad_threshold_is_one_line(tmp_path: Path) -> None:
    for extra, message in ((("--perception", "gt"), "scene-graph model"), (("--taus", "0.1,x"), "--taus"),
                           (("--taus", "1.5"), "must be in [0, 1]")):
        run = _agrilogic("campaign", "operating-point", "--out", tmp_path / "x", "--arms", "proxy", *extra)
        assert run.returncode == 2 and message in run.stderr
        assert len(run.stderr.strip().splitlines()) == 1 and "Traceback" not in run.stderr


def _shipped_copy(tmp_path: Path, git: bool) -> tuple[Path, Path]:
    """A fake install: ROOT/perception/shipped/m/config.json, ROOT a checkout when ``git``."""
    shipped = tmp_path / "site" / "perception" / "shipped"
    (shipped / "m").mkdir(parents=True)
    (shipped / "m" / "config.json").write_text('{"name": "m"}\n')
    if git:
        (tmp_path / "site" / ".git").mkdir()
    return shipped, shipped / "m"


def test_write_refuses_a_model_inside_an_installed_package(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from agrilogic.errors import InputError
    from agrilogic.eval.campaign import operating_point

    shipped, model = _shipped_copy(tmp_path, git=False)
    monkeypatch.setattr(operating_point, "SHIPPED_DIR", shipped)
    result = {"model": str(model), "tau_det": 0.5, "seed": 1, "trials": 2, "planners": ["rules"], "rows": []}
    with pytest.raises(InputError, match="ships inside the package"):
        operating_point.write_operating_point(result)
    assert json.loads((model / "config.json").read_text()) == {"name": "m"}


def test_write_updates_the_shipped_model_of_a_source_checkout(tmp_path: Path,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    from agrilogic.eval.campaign import operating_point

    shipped, model = _shipped_copy(tmp_path, git=True)
    monkeypatch.setattr(operating_point, "SHIPPED_DIR", shipped)
    result = {"model": str(model), "tau_det": 0.5, "seed": 1, "trials": 2, "planners": ["rules"], "rows": []}
    operating_point.write_operating_point(result)
    assert json.loads((model / "config.json").read_text())["operating_point"]["tau_det"] == 0.5


def test_write_re_seals_a_sealed_model_folder_and_refuses_a_damaged_one(tmp_path: Path) -> None:
    from agrilogic.errors import InputError
    from agrilogic.eval.campaign import operating_point
    from perception.digest import read_digest, verify_files, write_digest

    model = tmp_path / "run"
    model.mkdir()
    (model / "config.json").write_text('{"train": {}}\n')
    (model / "checkpoint.pt").write_bytes(b"weights")
    write_digest(model)
    result = {"model": str(model), "tau_det": 0.4, "seed": 1, "trials": 2, "planners": ["rules"], "rows": []}
    operating_point.write_operating_point(result)
    verify_files(model, read_digest(model))  # the new config.json is covered: the folder still loads
    (model / "checkpoint.pt").write_bytes(b"damaged")
    with pytest.raises(InputError, match="differs from the recorded"):
        operating_point.write_operating_point(result)
