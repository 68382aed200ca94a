"""What a replay takes from a received log: the decisions and graphs, never a host, model, rules or robot.

A run log names the rules (``config.rules``), the robot (``config.robot_path``), the language
model (``config.llm.model_path``) and the server (``config.llm.url``) its trials ran with. A
replay re-plans with them, so a log someone sent could make ``campaign replay`` POST to any
host or load any file. It does neither unless the user says so:

* ``--rules``, ``--robot``, ``--model``, ``--llm-url`` on the replay's command line name them
  again (what the user names is used, in place of what the log names);
* ``--trust-log`` uses what the log names (a log you wrote yourself);
* otherwise a record that names one of them is refused in one line that says which option to
  give. A record that names none (the packaged rules, the embedded robot and model) replays
  as it is.

The log's other options (seed, gates, ``#const`` values, sampling) are data the re-plan takes
as they are; they are checked for their kinds (:func:`checked_config`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from agrilogic.errors import InputError
from agrilogic.eval.records.labels import shown
from agrilogic.eval.records.trial_json import TrialJson


@dataclass(frozen=True)
class Trust:
    """What the user named for a replay (None: not named) and whether the log is trusted."""

    trust_log: bool = False
    rules: tuple[str, ...] | None = None
    robot: str | None = None
    model: str | None = None
    llm_url: str | None = None


def trusted_record(record: TrialJson, trust: Trust, where: str) -> TrialJson:
    """``record`` with its rules, robot, model and url replaced by what the user named.

    Raises:
        InputError: the record names one the user did not name again (without ``--trust-log``).
    """
    cfg = record["config"].copy()  # the schema requires it, with its planner and perception
    llm = dict(cfg.get("llm") or {}) if isinstance(cfg.get("llm"), dict) else None
    rules = cfg.get("rules")
    kinds = [(rules is None or (isinstance(rules, list) and all(isinstance(x, str) for x in rules)), "config.rules"),
             (isinstance(cfg.get("robot_path"), str | None), "config.robot_path"),
             (llm is not None or cfg.get("llm") is None, "config.llm")]
    if llm is not None:
        kinds += [(isinstance(llm.get(k), str | None), f"config.llm.{k}") for k in ("model_path", "url")]
    for ok, field in kinds:
        if not ok:
            raise InputError(where, f"record {shown(record.get('trial_id'))[:60]}: {field} is not what a campaign "
                             "writes (a path, a list of paths or null)")

    def take(named: Any, logged: Any, option: str, what: str) -> Any:
        if named is not None:
            return named
        if logged in (None, "", [], ()) or trust.trust_log:
            return logged
        value = " ".join(logged) if isinstance(logged, list) else str(logged)
        raise InputError(where, f"record {shown(record.get('trial_id'))[:60]} names {what} "
                         f"{shown(value)[:120]}; a replay loads no rules, robot or model and contacts no host "
                         f"that only the log names: name it again ({option} ...) or pass --trust-log")

    cfg["rules"] = list(take(trust.rules, cfg.get("rules"), "--rules", "the rules") or [])
    if cfg.get("arms", "proxy") == "robot":
        cfg["robot_path"] = take(trust.robot, cfg.get("robot_path"), "--robot", "the robot")
    if cfg.get("planner") == "llm" and llm is not None:
        llm["model_path"] = take(trust.model, llm.get("model_path"), "--model", "the model")
        llm["url"] = take(trust.llm_url, llm.get("url"), "--llm-url", "the server")
        cfg["llm"] = llm
    return {**record, "config": cfg}


def trusted_records(records: Sequence[TrialJson], trust: Trust, where: str) -> list[TrialJson]:
    return [trusted_record(r, trust, where) for r in records]
