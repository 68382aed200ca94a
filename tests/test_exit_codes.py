"""agrilogic.exit_codes: the one mapping from an outcome to an exit code and one line on stderr,
shared by ``agrilogic`` and ``python -m perception.cli``."""

from __future__ import annotations

import argparse

import pytest

from agrilogic import exit_codes
from agrilogic.errors import AgrilogicError, InputError, RulesError
from agrilogic.exit_codes import error_line, run_command, run_parser


def _raise(exc: BaseException) -> int:
    raise exc


def test_a_command_s_own_code_passes_through(capsys: pytest.CaptureFixture[str]) -> None:
    assert run_command(lambda: 0) == 0
    assert run_command(lambda: 4) == 4
    assert capsys.readouterr().err == ""


def test_a_domain_error_is_one_line_and_its_exit_code(capsys: pytest.CaptureFixture[str]) -> None:
    assert run_command(lambda: _raise(InputError("scene.json", "not\n  JSON"))) == 2
    assert capsys.readouterr().err == "agrilogic: error: scene.json: not JSON\n"

    class Custom(AgrilogicError):
        exit_code = 5

    assert run_command(lambda: _raise(Custom("odd"))) == 5
    assert capsys.readouterr().err == "agrilogic: error: odd\n"
    assert error_line(RulesError("bad", "asp/x.lp:3")) == "agrilogic: error: asp/x.lp:3: bad"


def test_interrupt_broken_pipe_and_bugs(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("AGRILOGIC_DEBUG", raising=False)
    assert run_command(lambda: _raise(KeyboardInterrupt())) == exit_codes.INTERRUPTED == 130
    assert capsys.readouterr().err == "agrilogic: interrupted\n"
    assert run_command(lambda: _raise(BrokenPipeError())) == 0
    assert capsys.readouterr().err == ""
    assert run_command(lambda: _raise(ZeroDivisionError("division by zero"))) == exit_codes.INTERNAL == 3
    assert capsys.readouterr().err == (
        "agrilogic: internal error: ZeroDivisionError: division by zero (set AGRILOGIC_DEBUG=1 for the traceback)\n"
    )
    monkeypatch.setenv("AGRILOGIC_DEBUG", "1")
    assert run_command(lambda: _raise(ZeroDivisionError("x"))) == 3
    assert "Traceback" in capsys.readouterr().err


def test_run_parser_usage_help_and_dispatch(capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser(prog="t")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("go")
    p.add_argument("n", type=int)
    p.set_defaults(func=lambda args: args.n)
    assert run_parser(parser, ["go", "7"]) == 7
    assert run_parser(parser, ["--help"]) == 0
    assert run_parser(parser, ["go", "seven"]) == 2
    assert "invalid int value" in capsys.readouterr().err


def test_the_epilog_names_every_code() -> None:
    for code in (exit_codes.OK, exit_codes.INVALID, exit_codes.USAGE, exit_codes.INTERNAL, exit_codes.REOBSERVE):
        assert f"{code} " in exit_codes.EPILOG
