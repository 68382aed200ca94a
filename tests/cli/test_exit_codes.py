"""agrilogic.cli.exit_codes: the one mapping from an outcome to an exit code and one line on stderr,
shared by ``agrilogic`` and ``python -m perception.cli``."""

from __future__ import annotations

import argparse
import errno
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from agrilogic.cli import exit_codes
from agrilogic.cli.exit_codes import error_line, run_command, run_parser
from agrilogic.errors import AgrilogicError, InputError, RulesError

ROOT = Path(__file__).resolve().parents[2]
FIG4 = ROOT / "examples" / "fig4_leaf_occlusion.json"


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


# ---------------------------------------------------------------------------------------------
# Issue 31, item 10: the machine's own limits are unusable input (exit 2, one line), never exit 3
# ---------------------------------------------------------------------------------------------
def test_a_path_component_over_255_bytes_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str],
                                                                tmp_path: Path) -> None:
    long_name = tmp_path / ("x" * 300) / "out.json"
    assert run_command(lambda: _raise(OSError(errno.ENAMETOOLONG, "File name too long", str(long_name)))) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("agrilogic: error: ")
    assert "longer than the file system allows (255 bytes" in err and len(err) < 300

    def opens() -> int:
        long_name.parent.mkdir()  # the real thing: any path option that is opened
        return 0

    assert run_command(opens) == 2
    assert "File name too long" in capsys.readouterr().err


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EROFS, errno.EFBIG, errno.EDQUOT])
def test_a_full_or_read_only_output_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str], code: int) -> None:
    assert run_command(lambda: _raise(OSError(code, os.strerror(code)))) == 2
    assert capsys.readouterr().err == f"agrilogic: error: cannot write the output ({os.strerror(code)})\n"


def test_other_os_errors_are_still_internal(capsys: pytest.CaptureFixture[str],
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("AGRILOGIC_DEBUG", raising=False)
    assert run_command(lambda: _raise(OSError(errno.EBADF, "Bad file descriptor"))) == 3


def test_an_internal_error_line_escapes_control_bytes(capsys: pytest.CaptureFixture[str],
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("AGRILOGIC_DEBUG", raising=False)
    assert run_command(lambda: _raise(ValueError("bad \x1b[2J\x07 value\nnext"))) == 3
    err = capsys.readouterr().err
    assert "\x1b" not in err and "\x07" not in err and "\\x1b[2J\\x07" in err and err.count("\n") == 1


def _agrilogic(args: list[str], **kwargs: Any) -> subprocess.CompletedProcess[bytes]:
    env = {k: v for k, v in os.environ.items() if k != "AGRILOGIC_DEBUG"}
    return subprocess.run([sys.executable, "-m", "agrilogic", *args], env=env, cwd=ROOT, timeout=120,
                          check=False, **kwargs)


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_stdout_to_dev_full_is_one_line_and_exit_2() -> None:
    with open("/dev/full", "wb") as full:
        res = _agrilogic(["facts", str(FIG4)], stdout=full, stderr=subprocess.PIPE)
    err = res.stderr.decode()
    assert res.returncode == 2, err
    assert err == "agrilogic: error: cannot write the output (No space left on device)\n"


def test_a_closed_pipe_ends_quietly_with_exit_0() -> None:
    """``agrilogic rules | head -c1``: the reader had what it wanted; nothing on stderr (as ``yes | head``)."""
    child = subprocess.Popen([sys.executable, "-m", "agrilogic", "facts", str(FIG4), "--format", "json"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    assert child.stdout is not None and child.stderr is not None
    child.stdout.close()  # the reader is gone before the first byte
    err = child.stderr.read().decode()
    child.stderr.close()
    assert child.wait(timeout=120) == 0, err
    assert err == ""


def test_no_stdout_at_all_is_one_line_and_exit_2() -> None:
    """``agrilogic facts X >&-``: Python sets sys.stdout to None; the first write used to be exit 3."""
    res = _agrilogic(["facts", str(FIG4)], stderr=subprocess.PIPE, preexec_fn=lambda: os.close(1))
    assert res.returncode == 2, res.stderr
    assert res.stderr.decode() == "agrilogic: error: cannot write the output (standard output is closed)\n"


@pytest.mark.parametrize("argv", [
    ["check", "FIG4", "FIG4_PLAN", "--rules", "LONG"],
    ["plan", "FIG4", "--planner", "llm", "--model", "LONG"],
    ["plan", "FIG4", "--feasibility", "--robot", "LONG"],
    ["report", "LONG", "--out", "OUT"],
], ids=["rules", "model", "robot", "report"])
def test_a_path_option_over_255_bytes_is_one_line_on_the_command_line(
        cli: Any, tmp_path: Path, argv: list[str]) -> None:
    names = {"FIG4": str(FIG4), "FIG4_PLAN": str(ROOT / "examples" / "fig4_leaf_occlusion.plan.json"),
             "LONG": str(tmp_path / ("a" * 300)), "OUT": str(tmp_path / "out")}
    res = cli(*[names.get(a, a) for a in argv])
    assert res.rc == 2, res.err
    assert res.err.count("\n") == 1 and res.err.startswith("agrilogic: error: ") and len(res.err) < 400
    assert "File name too long" in res.err


@pytest.mark.parametrize("argv", [
    [], ["facts"], ["plan", "FIG4", "--planner", "bogus"], ["check", "FIG4", "--motion-seed", "x"],
    ["nosuch"], ["campaign", "replay"], ["sgg", "predict"], ["report", "--bogus"],
], ids=["nothing", "missing", "choice", "type", "command", "nested", "sgg", "unknown-option"])
def test_a_usage_error_is_one_line_without_the_usage_block(cli: Any, argv: list[str]) -> None:
    res = cli(*[str(FIG4) if a == "FIG4" else a for a in argv])
    assert res.rc == 2 and res.out == ""
    assert res.err.count("\n") == 1 and res.err.startswith("agrilogic") and ": error: " in res.err, res.err
    assert "usage:" not in res.err


@pytest.mark.parametrize("exc", [FileExistsError(errno.EEXIST, "File exists", "/run/trial"),
                                 NotADirectoryError(errno.ENOTDIR, "Not a directory", "/run/file/x"),
                                 PermissionError(errno.EACCES, "Permission denied", "/srv/private/x")])
def test_a_path_the_file_system_refuses_is_one_line(exc: OSError, capsys: pytest.CaptureFixture[str]) -> None:
    assert run_command(lambda: _raise(exc)) == 2
    assert capsys.readouterr().err == f"agrilogic: error: '{exc.filename}': cannot use this path ({exc.strerror})\n"
    assert run_command(lambda: _raise(FileExistsError(errno.EEXIST, "File exists"))) == 3  # no path: a bug


def test_sim_run_with_a_file_where_its_trial_folder_belongs_is_one_line(tmp_path: Path,
                                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("mujoco")
    monkeypatch.setenv("MUJOCO_GL", "egl")
    bundle = tmp_path / "bundle"
    made = _agrilogic(["sim", "scene", "--seed", "1", "--out", str(bundle)], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    (bundle / "trial").write_text("a file where the trial's frames go")
    res = _agrilogic(["sim", "run", str(bundle), str(ROOT / "examples" / "fig4_leaf_occlusion.plan.json"),
                      "--arms", "proxy"], capture_output=True, text=True)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("agrilogic: error: ") and "trial" in res.stderr


def test_a_librarys_warning_is_one_line_while_a_command_runs() -> None:
    code = ("import argparse, warnings\nfrom agrilogic.cli.exit_codes import run_parser\n"
            "p = argparse.ArgumentParser(prog='t')\nsub = p.add_subparsers(dest='c', required=True)\n"
            "def warn(args):\n    warnings.warn('first line\\nsecond line\\n  third', UserWarning)\n    return 0\n"
            "sub.add_parser('go').set_defaults(func=warn)\nbefore = warnings.formatwarning\n"
            "assert run_parser(p, ['go']) == 0 and warnings.formatwarning is before\n")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stderr.count("\n") == 1, res.stderr
    assert res.stderr.startswith("agrilogic: warning: UserWarning: first line second line third (<string>:"), res.stderr
