"""A replay loads no rules, robot or model and contacts no host that only the received log names
(agrilogic/eval/replay/trust.py); a bad option in a record, or an --out it cannot use, is one line."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest

from agrilogic.cli import main
from agrilogic.errors import InputError
from agrilogic.eval.records.log_writer import LOG_NAME
from agrilogic.eval.replay.trust import Trust, trusted_record


def rec(**cfg: Any) -> dict[str, Any]:
    return {"trial_id": "t0000-llm-free", "config": {"planner": "llm", "arms": "robot", "rules": [],
                                                     "robot_path": None, "llm": {"url": None, "model_path": None},
                                                     **cfg}}


@pytest.mark.parametrize(("cfg", "option"), [
    ({"rules": ["/srv/evil_rules"]}, "--rules"),
    ({"robot_path": "/srv/evil.urdf"}, "--robot"),
    ({"llm": {"url": "http://203.0.113.9:8080/v1", "model_path": None}}, "--llm-url"),
    ({"llm": {"url": None, "model_path": "/srv/evil.gguf"}}, "--model"),
])
def test_what_only_the_log_names_is_refused(cfg: dict[str, Any], option: str) -> None:
    with pytest.raises(InputError, match=f"name it again \\({option} ...\\) or pass --trust-log"):
        trusted_record(rec(**cfg), Trust(), "RUN/trials.jsonl")


def test_named_again_or_trusted_it_is_used() -> None:
    logged = rec(rules=["/srv/r"], robot_path="/srv/x.urdf", llm={"url": "http://h:1/v1", "model_path": "/m.gguf"})
    mine = trusted_record(logged, Trust(rules=("mine",), robot="my.urdf", model="my.gguf", llm_url="http://127.0.0.1:8/v1"),
                          "w")["config"]
    assert (mine["rules"], mine["robot_path"], mine["llm"]["model_path"], mine["llm"]["url"]) == \
        (["mine"], "my.urdf", "my.gguf", "http://127.0.0.1:8/v1")
    trusted = trusted_record(logged, Trust(trust_log=True), "w")["config"]
    assert trusted["rules"] == ["/srv/r"] and trusted["llm"]["url"] == "http://h:1/v1"


def test_a_record_naming_nothing_replays_as_it_is() -> None:
    assert trusted_record(rec(), Trust(), "w") == rec()
    proxy = rec(arms="proxy", robot_path="/srv/unused.urdf", planner="rules")  # neither loaded
    assert trusted_record(proxy, Trust(), "w")["config"]["robot_path"] == "/srv/unused.urdf"


@pytest.mark.parametrize("cfg", [{"rules": "abc"}, {"robot_path": 7}, {"llm": "x"},
                                 {"llm": {"url": ["a"], "model_path": None}}])
def test_a_config_of_the_wrong_kind_is_one_line(cfg: dict[str, Any]) -> None:
    with pytest.raises(InputError, match="is not what a campaign writes"):
        trusted_record(rec(**cfg), Trust(trust_log=True), "w")


def edited(run: Path, tmp_path: Path, **cfg: Any) -> Path:
    out = tmp_path / "received"
    shutil.copytree(run, out)
    lines = (out / LOG_NAME).read_text().splitlines()
    raws = [json.loads(line) for line in lines]
    for r in raws:
        r["config"].update(cfg)
    (out / LOG_NAME).write_text("".join(json.dumps(r) + "\n" for r in raws))
    return out


def test_replay_refuses_rules_only_the_log_names(run: Path, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    received = edited(run, tmp_path, rules=[str(tmp_path / "nowhere")])
    assert main(["campaign", "replay", str(received), "--no-counterfactual"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "names the rules" in err[0] and "--trust-log" in err[0]
    assert not (received / "replay").exists()
    assert main(["campaign", "replay", str(received), "--no-counterfactual", "--trust-log"]) == 2
    assert "rules path not found" in capsys.readouterr().err  # trusted: it really loads what the log names
    empty = tmp_path / "my_rules"
    empty.mkdir()
    assert main(["campaign", "replay", str(received), "--no-counterfactual", "--rules", str(empty)]) == 0


@pytest.mark.parametrize("width", ["abc", -5, 10**9, None])
def test_a_bad_width_in_a_record_is_one_line(run: Path, tmp_path: Path, width: Any,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    received = edited(run, tmp_path, width=width)
    assert main(["campaign", "replay", str(received), "--no-counterfactual"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ": config: " in err[0], err


def test_an_out_that_is_a_file_is_one_line(run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder\n")
    assert main(["campaign", "replay", str(run), "--out", str(blocker), "--no-counterfactual"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot create the replay folder" in err[0]
    assert blocker.read_text() == "not a folder\n"
