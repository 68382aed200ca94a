"""agrilogic.solver.rule_sources: which rule files are in force (packaged, added, replaced), the
``--replace-rules NAME=FILE`` items, and the bounds on the user's files (count, bytes, folder
entries, time). Issue #31 items 2 and 9."""

from __future__ import annotations

from pathlib import Path

import pytest

from agrilogic.errors import RulesError, SolveTimeout
from agrilogic.solver import rule_sources
from agrilogic.solver.rule_sources import Deadline, discover, gather, replacements
from agrilogic.solver.ruleset import RuleSet, packaged_dir

PACKAGED = discover(packaged_dir())
FOREVER = Deadline(None)


def _files(folder: Path, n: int, text: str = "a.\n") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        (folder / f"r{i:05d}.lp").write_text(text, encoding="utf-8")
    return folder


def test_packaged_files_alone() -> None:
    sources = gather(PACKAGED, (), (), FOREVER)
    assert [s.name for s in sources] == sorted(PACKAGED)
    assert {s.origin for s in sources} == {"packaged"}
    assert all(s.display == f"asp/{s.name}" and s.replaces is None for s in sources)


def test_user_files_are_added_under_any_other_name(tmp_path: Path) -> None:
    folder = _files(tmp_path / "mine", 2)
    (folder / "sub").mkdir()
    (folder / "sub" / "deep.lp").write_text("b.\n", encoding="utf-8")
    (folder / "notes.txt").write_text("not rules\n", encoding="utf-8")
    sources = gather(PACKAGED, [folder, folder / "r00000.lp"], (), FOREVER)  # the same file twice: once
    users = [s for s in sources if s.origin == "user"]
    assert [Path(s.display).name for s in users] == ["r00000.lp", "r00001.lp", "deep.lp"]
    assert all(s.name == f"user/{s.display}" for s in users)
    assert len(sources) == len(PACKAGED) + 3


@pytest.mark.parametrize("name", sorted(Path(n).name for n in PACKAGED))
def test_every_packaged_name_is_refused_for_a_rules_file(tmp_path: Path, name: str) -> None:
    (tmp_path / name).write_text("a.\n", encoding="utf-8")
    with pytest.raises(RulesError) as info:
        gather(PACKAGED, [tmp_path], (), FOREVER)
    (packaged,) = [n for n in PACKAGED if Path(n).name == name]
    assert info.value.location == str(tmp_path / name)
    assert f"--replace-rules {packaged}={tmp_path / name}" in str(info.value)


def test_a_replacement_names_both_files(tmp_path: Path) -> None:
    mine = tmp_path / "my_show.lp"
    mine.write_text("#show violation/4.\n", encoding="utf-8")
    sources = {s.name: s for s in gather(PACKAGED, (), [f"verify/show.lp={mine}"], FOREVER)}
    show = sources["verify/show.lp"]
    assert (show.origin, show.path, show.display, show.replaces) == ("replacement", mine, str(mine),
                                                                      "asp/verify/show.lp")
    assert len(sources) == len(PACKAGED)


@pytest.mark.parametrize(("item", "fragment"), [
    ("verify/show.lp", "expected NAME=FILE, e.g. verify/show.lp=my_show.lp (packaged files: agronomy.lp,"),
    ("=x.lp", "expected NAME=FILE"),
    ("verify/show.lp=", "expected NAME=FILE"),
    ("show.lp={mine}", "no packaged rules file show.lp (packaged files: "),
    ("verify/nothing.lp={mine}", "no packaged rules file verify/nothing.lp"),
    ("verify/show.lp={missing}", "rules file not found: "),
])
def test_bad_replacements(tmp_path: Path, item: str, fragment: str) -> None:
    mine = tmp_path / "mine.lp"
    mine.write_text("a.\n", encoding="utf-8")
    raw = item.format(mine=mine, missing=tmp_path / "missing.lp")
    with pytest.raises(RulesError) as info:
        replacements([raw], PACKAGED)
    assert info.value.location == f"--replace-rules {raw}"
    assert fragment in str(info.value)


def test_a_packaged_file_replaced_twice_or_also_added(tmp_path: Path) -> None:
    mine = tmp_path / "mine.lp"
    mine.write_text("a.\n", encoding="utf-8")
    with pytest.raises(RulesError, match="asp/verify/show.lp is replaced twice"):
        replacements([f"verify/show.lp={mine}", f"asp/verify/show.lp={mine}"], PACKAGED)
    with pytest.raises(RulesError, match="given both with --rules and with --replace-rules"):
        gather(PACKAGED, [tmp_path], [f"verify/show.lp={mine}"], FOREVER)


# ---------------------------------------------------------------------------
# Bounds (issue #31 item 9): one line each, before any file is parsed
# ---------------------------------------------------------------------------
def test_too_many_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(rule_sources, "MAX_USER_FILES", 5)
    folder = _files(tmp_path / "many", 6)
    assert len(gather(PACKAGED, [tmp_path / "many" / f"r{i:05d}.lp" for i in range(5)], (), FOREVER)) > 5
    with pytest.raises(RulesError, match=r"r00005\.lp: more than 5 user rule files"):
        gather(PACKAGED, [folder], (), FOREVER)


def test_the_documented_file_bound_holds_without_patching(tmp_path: Path) -> None:
    """MAX_USER_FILES + 1 empty files are refused by RuleSet.load itself, in one line."""
    folder = _files(tmp_path / "many", rule_sources.MAX_USER_FILES + 1, "")
    with pytest.raises(RulesError) as info:
        RuleSet.load([folder])
    assert f"more than {rule_sources.MAX_USER_FILES} user rule files" in info.value.one_line()


def test_too_many_bytes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(rule_sources, "MAX_USER_BYTES", 2**20)
    big = tmp_path / "big.lp"
    big.write_text("% " + "x" * 2**20 + "\n", encoding="utf-8")
    with pytest.raises(RulesError, match=r"big\.lp: the user rule files hold more than 1 MiB together \(1 files"):
        gather(PACKAGED, [big], (), FOREVER)
    with pytest.raises(RulesError, match="more than 1 MiB"):
        gather(PACKAGED, (), [f"domain.lp={big}"], FOREVER)


def test_the_documented_byte_bound_holds_without_patching(tmp_path: Path) -> None:
    big = tmp_path / "big.lp"
    with big.open("wb") as f:  # sparse: the bound is read from the size, before the file is
        f.truncate(rule_sources.MAX_USER_BYTES + 1)
    with pytest.raises(RulesError, match="the user rule files hold more than 16 MiB together"):
        RuleSet.load([big])


def test_too_many_entries_under_a_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(rule_sources, "MAX_WALK_ENTRIES", 10)
    for i in range(11):
        (tmp_path / f"n{i}.txt").write_text("", encoding="utf-8")
    with pytest.raises(RulesError, match="more than 10 entries under the rules folder"):
        gather(PACKAGED, [tmp_path], (), FOREVER)


def test_links_to_folders_are_not_followed(tmp_path: Path) -> None:
    folder = _files(tmp_path / "mine", 1)
    (folder / "loop").symlink_to(folder)  # rglob-style walks would go round
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "far.lp").write_text("a.\n", encoding="utf-8")
    (folder / "far").symlink_to(tmp_path / "elsewhere")
    users = [s for s in gather(PACKAGED, [folder], (), FOREVER) if s.origin == "user"]
    assert [Path(s.display).name for s in users] == ["r00000.lp"]


def test_the_walk_is_under_the_deadline(tmp_path: Path) -> None:
    _files(tmp_path / "mine", 1)
    deadline = Deadline(1e-9)
    with pytest.raises(SolveTimeout, match="loading the rules \\(walking "):
        gather(PACKAGED, [tmp_path / "mine"], (), deadline)
