"""scripts/count_any.py: the uses of ``typing.Any`` in the production code, and their bounds.

The bounds are the counts when they were set (issue #30: the evaluation's ``Any`` halved, the
raw records typed as ``agrilogic.eval.records.trial_json.TrialJson``). A new ``Any`` in one of
these folders fails here: give the value its type, or raise the bound in the same commit and
say why.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("count_any", ROOT / "scripts" / "count_any.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


CA = _load()

#: The most uses of Any each folder (with its subfolders) may hold: the counts when set. ``agrilogic/eval``
#: includes ``eval/trial``, whose record is typed (TrialJson) but not yet every helper (issue #30).
BOUNDS = {
    "agrilogic/eval": 42,
    "agrilogic/eval/records": 0,
    "agrilogic/eval/metrics": 0,
    "agrilogic/eval/report": 1,  # the report's memo of computed tables, each of its own kind
    "agrilogic/eval/results": 1,
    "agrilogic/eval/replay": 3,
    "agrilogic/eval/campaign": 15,  # campaign.json and the sweep's and operating point's results, read by key
    "agrilogic/cli": 1,  # explain --fix's text reads the fix's diff entries by key
    "agrilogic/solver": 0,
    "agrilogic/ros": 16,  # the scene, plan and motion JSON of a decision; a deserialised message
    "agrilogic/sim": 10,  # the ground-truth graph's blocks and records (read by key), a bundle's sim block
    "motion": 2,  # the gate config's **overrides and a violation's **extra
    "perception": 27,  # scene JSON read and written by key (views, noise, datasets), untyped h5py
}

#: The same for a folder's own modules, without its subfolders: ``agrilogic``'s top-level modules (parsed
#: JSON from jsonio.loads, a plan's and a scene's JSON, the scene's extras, which later stages read by key).
OWN_BOUNDS = {
    "agrilogic": 10,
}

SOURCE = '''"""Any in a docstring is no use."""
from typing import Any  # nor is the import, or this comment: Any
import typing

X: Any = 1
Y: "dict[str, Any]" = {}


def f(a: list[Any], b: "Any") -> typing.Any:
    return cast("Any", a), "Any"
'''


def test_a_use_is_counted_in_code_and_quoted_annotations_not_in_text() -> None:
    # X, dict[str, Any], list[Any], "Any", typing.Any, cast("Any", ...): six; the strings, the import and
    # the comment are none
    assert CA.count_source(SOURCE) == 6


def test_the_count_is_per_folder_and_the_totals_include_the_subfolders(tmp_path: Path) -> None:
    for rel, text in (("agrilogic/a.py", "from typing import Any\nx: Any\n"),
                      ("agrilogic/eval/b.py", "from typing import Any\ny: list[Any]\nz: Any\n"),
                      ("motion/c.py", "w = 1\n")):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text, encoding="utf-8")
    counts = CA.count_tree(tmp_path)
    assert counts["agrilogic"] == 1 and counts["agrilogic/eval"] == 2 and counts["motion"] == 0
    assert CA.total(counts, "agrilogic") == 3 and CA.total(counts, "agrilogic/eval") == 2


def test_any_stays_within_its_bounds() -> None:
    counts = CA.count_tree(ROOT)
    over = {folder: (CA.total(counts, folder), bound) for folder, bound in BOUNDS.items()
            if CA.total(counts, folder) > bound}
    assert not over, "more uses of Any than the bound (folder: (count, bound)); type the new value instead:\n" + \
        "\n".join(f"  {folder}: {n} > {bound}" for folder, (n, bound) in over.items())


def test_the_own_modules_of_a_folder_stay_within_their_bounds() -> None:
    counts = CA.count_tree(ROOT)
    over = {folder: (counts[folder], bound) for folder, bound in OWN_BOUNDS.items() if counts[folder] > bound}
    assert not over, "more uses of Any than the bound (folder: (count, bound)); type the new value instead:\n" + \
        "\n".join(f"  {folder}: {n} > {bound}" for folder, (n, bound) in over.items())
