"""Labels from a run log made safe as a file-name component and for a terminal line."""

from __future__ import annotations

import pytest

from agrilogic.eval.records.labels import MAX_FILE_LABEL, file_label, shown, shown_lines


@pytest.mark.parametrize("label", ["rules", "asp", "llm-free", "llm-choices", "a.b+c_d-1"])
def test_the_campaigns_labels_come_back_unchanged(label: str) -> None:
    assert file_label(label) == label


@pytest.mark.parametrize("label", ["../../other_run", "/tmp/abs", "..", ".", "", ".hidden", "a/../b",
                                   "x\x00y", "\u00e9t\u00e9", "a" * 300, "C:\\win"])
def test_every_label_becomes_one_plain_component(label: str) -> None:
    safe = file_label(label)
    assert safe and "/" not in safe and "\\" not in safe and "\x00" not in safe
    assert not safe.startswith(".") and safe not in (".", "..")
    assert len(safe) <= MAX_FILE_LABEL and safe.isascii()


def test_long_labels_stay_distinct() -> None:
    assert file_label("a" * 300) != file_label("a" * 301)


def test_control_characters_are_shown_escaped() -> None:
    assert shown("llm-free") == "llm-free"
    assert shown("a\x1b[2Jb\x07c\x9bd\ne") == "a\\x1b[2Jb\\x07c\\x9bd\\ne"
    assert shown("caf\u00e9 \u2013 ok") == "caf\u00e9 \u2013 ok"  # printable text is untouched
    assert shown_lines("| a\x1b | b |\n| c | d |") == "| a\\x1b | b |\n| c | d |"
