"""``agrilogic sgg ...``: the parser registers every sub-command; bad input is one line, exit 2
(the handlers themselves: test_commands.py)."""

from __future__ import annotations

import argparse

import pytest

from perception.cli import add_sgg_parser, main


def test_parser_registers_every_command(capsys):
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_sgg_parser(parser.add_subparsers(dest="command"))
    for cmd in ("train", "eval", "predict", "import", "export", "eval-coco", "perturb"):
        with pytest.raises(SystemExit) as exc:
            parser.parse_args(["sgg", cmd, "--help"])
        assert exc.value.code == 0
    assert "eval-coco" in capsys.readouterr().out


def test_bad_input_is_one_line_exit_2(tmp_path, capsys):
    assert main(["sgg", "import", "coco", str(tmp_path / "missing.json"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("agrilogic: error:") and "\n" not in err
    assert main(["sgg", "perturb", str(tmp_path), "--out", str(tmp_path / "p"), "--preset", "awful"]) == 2
    assert "unknown preset" in capsys.readouterr().err
    assert main(["sgg", "eval", "--pred-scenes", str(tmp_path)]) == 2
