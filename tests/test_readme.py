"""The README is executable documentation (issue #29, item 1).

Every ```console block of README.md is run (``scripts/docs_examples.py``) in a temporary working
directory that sees the checkout's ``examples/``, ``scripts/`` and ``.venv`` through links, with the
interpreter's ``bin`` folder (where ``agrilogic`` is) first on PATH, and each command's output must
be the one the README shows, after normalising only wall times and the working directory's path.
A stale output fails here. The blocks marked ``<!-- example: slow -->`` (the language model) run too.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: what the examples read from the checkout (linked into the working directory)
LINKED = ("examples", "scripts", ".venv")


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("docs_examples", ROOT / "scripts" / "docs_examples.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("docs_examples", module)
    spec.loader.exec_module(module)
    return module


DX = _load()
BLOCKS = DX.parse(README)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    work = tmp_path_factory.mktemp("readme")
    for name in LINKED:
        if (ROOT / name).exists():
            (work / name).symlink_to(ROOT / name)
    return work


def test_the_readme_has_console_examples() -> None:
    assert len(BLOCKS) >= 15
    assert all(b.commands for b in BLOCKS), [b.name for b in BLOCKS if not b.commands]


@pytest.mark.parametrize("block", BLOCKS, ids=[b.name for b in BLOCKS])
def test_readme_example(block: object, workdir: Path) -> None:
    if block.mark == "skip":  # type: ignore[attr-defined]
        pytest.skip(block.reason)  # type: ignore[attr-defined]
    env = DX.default_env(Path(sys.executable).parent)
    outcomes = DX.run_block(block, workdir, env, 600)
    bad = [f"$ {o.command.text}\n(exit {o.exit_code})\n{o.diff()}" for o in outcomes if not o.ok]
    assert not bad, "README output differs (regenerate: python scripts/docs_examples.py README.md --workdir DIR " \
                    "--update):\n" + "\n\n".join(bad)


def test_a_changed_output_in_the_code_fails_the_readme_test(workdir: Path, tmp_path: Path) -> None:
    """The README's ``facts --format text`` block, run once as it is and once with one documented
    output changed in the code (``FactSet.to_text`` prints ``close:`` for ``near:``, patched in through
    a ``sitecustomize`` module on PYTHONPATH): the first matches the page, the second does not."""
    (block,) = [b for b in BLOCKS if b.commands[0].text.startswith("agrilogic facts ") and "--format text" in
                b.commands[0].text]
    env = DX.default_env(Path(sys.executable).parent)
    assert all(o.ok for o in DX.run_block(block, workdir, env, 120))
    (tmp_path / "sitecustomize.py").write_text(
        "import agrilogic.facts as f\n"
        "_text = f.FactSet.to_text\n"
        "f.FactSet.to_text = lambda self: _text(self).replace('near:', 'close:')\n")
    changed = {**env, "PYTHONPATH": str(tmp_path)}
    (outcome,) = DX.run_block(block, workdir, changed, 120)
    assert outcome.exit_code == 0 and not outcome.ok
    assert "-near: 5>4" in outcome.diff() and "+close: 5>4" in outcome.diff()


# --- the comparison itself -------------------------------------------------------------------------------

PAGE = """intro
<!-- example: slow -->
```console
$ agrilogic plan x.json \\
      --planner asp
decision: harvest target 1
  verified in 3.2 ms
$ echo done
done
```

  ```console
  $ agrilogic motion a b
  ...
  last line
  ```
"""


def test_blocks_commands_and_marks_are_parsed() -> None:
    first, second = DX.parse(Path("page.md"), PAGE)
    assert first.mark == "slow" and [c.text for c in first.commands] == [
        "agrilogic plan x.json \\\n--planner asp", "echo done"]
    assert first.commands[0].expected == ("decision: harvest target 1", "  verified in 3.2 ms")
    assert second.mark == "" and second.commands[0].expected == ("...", "last line")


def test_wall_times_are_normalised_and_nothing_else() -> None:
    assert DX.matches(("in 4.0 s (60.3 records/min) [38.9 ms]",), ["in 9.1 s (12.0 records/min) [1.2 ms]"])
    assert DX.matches(('{"generation_s": 7.6}',), ['{"generation_s": 0.31}'])
    assert DX.matches(('{"tokens_out":15,"generation_s":7.6}',), ['{"tokens_out":15,"generation_s":10.128688}'])
    assert not DX.matches(('{"tokens_out":15,"generation_s":7.6}',), ['{"tokens_out":16,"generation_s":7.6}'])
    # simulated time, distances and rates are what the README documents: a change must fail
    assert not DX.matches(("success_safe in 7.47 s simulated",), ["success_safe in 9.47 s simulated"])
    assert not DX.matches(("push segment: 0.110 m, 12 samples",), ["push segment: 0.152 m, 17 samples"])
    assert not DX.matches(("DA 0.00 (0/6)",), ["DA 0.17 (1/6)"])


def test_one_changed_line_or_an_extra_line_fails() -> None:
    expected = ("a", "b")
    assert DX.matches(expected, ["a", "b"])
    assert not DX.matches(expected, ["a", "c"])
    assert not DX.matches(expected, ["a", "b", "c"])
    assert not DX.matches(expected, ["a"])


def test_ellipsis_lines_and_fragments() -> None:
    assert DX.matches(("...", "end"), ["x", "y", "end"])
    assert DX.matches(("...", "end"), ["end"])
    assert DX.matches(("loaded from ...model.gguf (v3)",), ["loaded from /home/u/model.gguf (v3)"])
    assert not DX.matches(("...", "end"), ["x", "ending"])


def test_a_block_runs_in_its_working_directory(tmp_path: Path) -> None:
    (block,) = DX.parse(Path("page.md"), "```console\n$ export X=1\n$ echo $X > f && cat f\n1\n$ false\n```\n")
    outcomes = DX.run_block(block, tmp_path, DX.default_env(None), 60)
    assert [o.ok for o in outcomes] == [True, True, True]
    assert [o.exit_code for o in outcomes] == [0, 0, 1]
    assert (tmp_path / "f").read_text() == "1\n"


def test_update_rewrites_only_the_differing_output(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text("x\n```console\n$ echo a \\\n  b\nold\n$ echo c\nc\n$ printf 'd\\ne\\n'\nd\n```\ny\n")
    (block,) = DX.parse(page)
    outcomes = DX.run_block(block, tmp_path, DX.default_env(None), 60)
    assert [o.ok for o in outcomes] == [False, True, False]
    assert DX.update(page, outcomes) == 2
    assert page.read_text() == "x\n```console\n$ echo a \\\n  b\na b\n$ echo c\nc\n$ printf 'd\\ne\\n'\nd\ne\n```\ny\n"
    assert all(o.ok for o in DX.run_block(DX.parse(page)[0], tmp_path, DX.default_env(None), 60))


def test_update_rewrites_an_output_that_prints_dots_but_not_a_wildcard(tmp_path: Path) -> None:
    """``obj(...)`` printed by the command is text, not a wildcard: a stale line beside it is rewritten;
    an output with a ``...`` line or a ``...`` standing for text is the page's choice and stays."""
    page = tmp_path / "page.md"
    page.write_text("```console\n$ printf 'use obj(...)\\nline 45\\n'\nuse obj(...)\nline 43\n"
                    "$ printf 'a\\nb\\n'\n...\nc\n$ echo abc\na...d\n```\n")
    (block,) = DX.parse(page)
    outcomes = DX.run_block(block, tmp_path, DX.default_env(None), 60)
    assert [o.ok for o in outcomes] == [False, False, False]
    assert DX.update(page, outcomes) == 1
    assert page.read_text().startswith("```console\n$ printf 'use obj(...)\\nline 45\\n'\nuse obj(...)\nline 45\n$")
