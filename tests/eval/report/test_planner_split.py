"""Splitting a run by planner label: grouping, the --planner spellings, one-line refusals."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.planner_split import labels, parse_names, select, split

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
GOOD = load_table(FIXTURES / "good.csv")


def labelled() -> tuple[object, ...]:
    names = ("rules", "asp", "rules", "llm-free")
    return tuple(dataclasses.replace(t, planner=n) for t, n in zip(GOOD, names, strict=True))


def test_groups_keep_first_appearance_order_and_pair_with_raw() -> None:
    trials = labelled()
    raw = tuple({"n": k} for k in range(len(trials)))
    groups = split(trials, raw)  # type: ignore[arg-type]
    assert labels(groups) == ("rules", "asp", "llm-free")
    rules = groups[0]
    assert [t.trial_id for t in rules.trials] == [GOOD[0].trial_id, GOOD[2].trial_id]
    assert rules.raw == ({"n": 0}, {"n": 2})
    with pytest.raises(ValueError):
        split(trials, raw[:2])  # type: ignore[arg-type]


def test_unlabelled_trials_are_one_group() -> None:
    (group,) = split(GOOD)
    assert group.label is None and group.name == "all trials" and group.raw is None
    assert labels((group,)) == ()


def test_planner_option_spellings() -> None:
    assert parse_names(["rules,asp", "llm-free", "rules"]) == ("rules", "asp", "llm-free")
    assert parse_names(None) == () and parse_names([" , "]) == ()


def test_select_in_the_order_asked_and_refuse_unknown_labels() -> None:
    groups = split(labelled())  # type: ignore[arg-type]
    assert [g.label for g in select(groups, ("llm-free", "rules"), "run")] == ["llm-free", "rules"]
    with pytest.raises(InputError) as info:
        select(groups, ("magic",), "runs/x/trials.jsonl")
    assert info.value.one_line() == ("--planner: no planner 'magic' in runs/x/trials.jsonl "
                                     "(this run has: rules, asp, llm-free)")
    with pytest.raises(InputError, match="its trials name no planner"):
        select(split(GOOD), ("rules",), "good.csv")
