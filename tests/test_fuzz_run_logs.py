"""Fuzzing run logs in-process: at least 500 damaged run directories per run, each through the three readers
of a received or hand-edited run (``report RUN``, ``campaign replay RUN`` and a campaign's resume into RUN).

A document is a copy of one small real run (one trial, rules and asp) with a seeded damage: a
``trials.jsonl`` line replaced by hostile text (``[]``, ``"hello"``, NaN, 10,000 levels deep, a 5,000-digit
integer, bytes that are not UTF-8, a torn or newline-less last line), a record with a value of the wrong type,
a key removed or added, or a path-like value (a label ``../../other_run`` or an absolute path, an image outside
the run, a server URL, an index beyond the trials, another seed), two lines repeated, the log a link to a file
outside the run; or a damaged ``campaign.json`` (any of the same, truncated, not JSON, removed).

Properties, over every document and reader:

- no internal error: every outcome is a result (exit 0 or 1) or exactly one line on stderr with exit 2;
- nothing outside the run directory is written, and no file outside it is embedded in ``report.html``.

The resume runs no simulation: the campaign's trial function is replaced by one that hands back the base run's
own record of the trial, so what is exercised is the reading, checking, repair and rewriting of the log.
Seeds are fixed: the same documents every run.
"""

from __future__ import annotations

import base64
import copy
import json
import os
import random
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from agrilogic.cli import main  # noqa: E402
from agrilogic.cli.exit_codes import run_command  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = 520
#: Text a whole log line becomes.
HOSTILE_LINES: list[bytes] = [
    b"[]", b'"hello"', b"1", b"null", b"{}", b"true", b'{"trial_id": NaN}', b'{"config": "rules"}',
    b"[" * 10_000 + b"]" * 10_000, b'{"n": ' + b"9" * 5000 + b"}", b"\xff\xfe{}", b"\xef\xbb\xbf{}", b"{",
    b'{"trial_id": "t0000-rules", "config": {"label": "../../other_run"}}', b"\x00", b"{}\r", b"  ",
]
HOSTILE_VALUES: list[Any] = [
    None, True, False, 0, -1, 2**31, 2**63, 10**30, 1e308, -0.0, 0.5, "", "x" * 300, "\x00", "\x1b[31mred\x07",
    "\ud800", [], {}, [[[[1]]]], {"a": {"b": {"c": 1}}}, "../../other_run", "/etc/passwd", "..", ".",
    "rules/../../x", "a" * 300,
]
#: Values a record's path-like fields become (labels, images, URLs, rules, robot and model paths).
PATHLIKE: dict[tuple[str, ...], list[Any]] = {
    ("config", "label"): ["../../other_run", "/tmp/other_run", "..", "\x1b]0;title\x07", "a/b", "a" * 300, ""],
    ("scene", "image"): ["SECRET", "../../../secret.png", "/dev/zero", "/proc/self/environ", "trials", "", 7],
    ("config", "index"): [99, -1, 2**40, "0", None],
    ("config", "seed"): [6, -1, 2**64, "5"],
    ("config", "pair"): ["t0099", "../x", ""],
    ("trial_id",): ["t0000-rules", "../x", "", "t0099-asp"],
}


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            out += _paths(v, (*prefix, k))
    return out


def _set(node: Any, path: tuple[Any, ...], value: Any) -> Any:
    if not path:
        return value
    key, rest = path[0], path[1:]
    if isinstance(node, dict) and (key in node or not rest):
        node[key] = _set(node.get(key), rest, value)
    elif isinstance(node, list) and isinstance(key, int) and key < len(node):
        node[key] = _set(node[key], rest, value)
    return node


def _mutated_value(doc: Any, rng: random.Random, secret: Path) -> Any:
    """One seeded edit of a JSON document: a value replaced, a key removed or added, or a path-like value."""
    doc = copy.deepcopy(doc)
    kind = rng.randrange(4)
    places = _paths(doc)[1:]
    if kind == 0 and isinstance(doc, dict):
        path = rng.choice(list(PATHLIKE))
        value = rng.choice(PATHLIKE[path])
        return _set(doc, path, str(secret) if value == "SECRET" else value)
    if kind == 1 and places:
        path = rng.choice([p for p in places if isinstance(p[-1], str)] or places)
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        if isinstance(parent, dict):
            del parent[path[-1]]
        return doc
    if kind == 2 and isinstance(doc, dict):
        target = rng.choice([doc] + [v for v in doc.values() if isinstance(v, dict)])
        target[rng.choice(["extra", "", "\x00", "label", "url"])] = rng.choice(HOSTILE_VALUES)
        return doc
    return _set(doc, rng.choice(places), rng.choice(HOSTILE_VALUES)) if places else rng.choice(HOSTILE_VALUES)


def _dumps(value: Any, rng: random.Random) -> bytes:
    try:
        return json.dumps(value, ensure_ascii=rng.random() < 0.5).encode("utf-8", errors="surrogatepass")
    except ValueError:
        return json.dumps(value).encode()


def _damage_log(run: Path, rng: random.Random, secret: Path, outside: Path) -> str:
    log = run / "trials.jsonl"
    lines = log.read_bytes().split(b"\n")[:-1]
    at = rng.randrange(len(lines))
    kind = rng.randrange(9)
    if kind <= 2:  # a record edited
        lines[at] = _dumps(_mutated_value(json.loads(lines[at]), rng, secret), rng)
        what = "record edited"
    elif kind == 3:
        lines[at] = rng.choice(HOSTILE_LINES)
        what = "line replaced"
    elif kind == 4:  # torn: the last line cut anywhere, with or without its newline
        cut = lines[-1][: rng.randrange(len(lines[-1]) + 1)]
        log.write_bytes(b"\n".join(lines[:-1]) + b"\n" + cut + (b"\n" if rng.random() < 0.3 else b""))
        return "torn last line"
    elif kind == 5:  # a complete last record without its newline, or two records on one line
        if rng.random() < 0.5:
            log.write_bytes(b"\n".join(lines))
            return "no final newline"
        lines[at] = lines[at] + lines[(at + 1) % len(lines)]
        what = "two records on one line"
    elif kind == 6:  # repeated records (two logs concatenated), one of them edited
        extra = _dumps(_mutated_value(json.loads(lines[at]), rng, secret), rng) if rng.random() < 0.5 else lines[at]
        lines.insert(rng.randrange(len(lines) + 1), extra)
        what = "repeated record"
    elif kind == 7:  # the log a link to a file outside the run
        target = outside / "linked.jsonl"
        target.write_bytes(b"\n".join(lines) + b"\n")
        log.unlink()
        log.symlink_to(target)
        return "log is a link"
    else:
        lines[at] = lines[at].replace(b'"', b"'", 1) if rng.random() < 0.5 else lines[at][::-1]
        what = "line garbled"
    log.write_bytes(b"\n".join(lines) + b"\n")
    return what


def _damage_config(run: Path, rng: random.Random, secret: Path) -> str:
    path = run / "campaign.json"
    text = path.read_bytes()
    kind = rng.randrange(5)
    if kind <= 1:
        path.write_bytes(_dumps(_mutated_value(json.loads(text), rng, secret), rng))
        return "campaign.json edited"
    if kind == 2:
        path.write_bytes(text[: rng.randrange(len(text))])
        return "campaign.json truncated"
    if kind == 3:
        path.write_bytes(rng.choice(HOSTILE_LINES))
        return "campaign.json replaced"
    path.unlink()
    return "campaign.json removed"


def _snapshot(root: Path, run: Path) -> dict[str, tuple[int, int]]:
    """(size, mtime) of every file under ``root`` outside ``run``."""
    out = {}
    for dirpath, _dirs, files in os.walk(root):
        if Path(dirpath).is_relative_to(run):
            continue
        for name in files:
            st = (Path(dirpath) / name).lstat()
            out[os.path.join(dirpath, name)] = (st.st_size, st.st_mtime_ns)
    return out


#: The base run: one trial, rules and asp (the same options in the subprocess and for the resume).
CAMPAIGN_ARGV = ["campaign", "--trials", "1", "--planner", "rules,asp", "--perception", "noise:mild", "--mix",
                 "ripe_leaf_occluded=1,ripe_free=1", "--width", "160", "--height", "90", "--arms", "proxy",
                 "--seed", "5", "--no-progress"]


@pytest.fixture(scope="module")
def base_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any, dict[tuple[str, str], dict[str, Any]]]:
    """One small real run, its campaign, and its records by (pair, label). The run renders in a subprocess:
    no MuJoCo EGL context in this process (torchvision, imported by a later test, crashes after one)."""
    pytest.importorskip("mujoco")
    from agrilogic.cli import build_parser
    from agrilogic.eval.campaign.commands import campaign_from_args
    from agrilogic.eval.records.log_writer import TrialLog, record_key

    out = tmp_path_factory.mktemp("fuzz_base") / "run"
    made = subprocess.run([sys.executable, "-m", "agrilogic", *CAMPAIGN_ARGV, "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600, env={**os.environ, "MUJOCO_GL": "egl"})
    assert made.returncode == 0, made.stderr
    campaign = campaign_from_args(build_parser().parse_args([*CAMPAIGN_ARGV, "--out", str(out)]))
    records = {record_key(r): r for r in TrialLog(out / "trials.jsonl").records()}
    assert len(records) == 2
    return out, campaign, records


def test_generated_run_logs_never_give_an_internal_error(
        tmp_path: Path, base_run: tuple[Path, Any, dict[tuple[str, str], dict[str, Any]]],
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    from agrilogic.eval.campaign import executors
    from agrilogic.eval.campaign.runner import run_campaign

    base, campaign, records = base_run

    def canned(spec: Any, _cfg: Any, planners: Any, _run_dir: Any) -> list[dict[str, Any]]:
        return [copy.deepcopy(records[(spec.pair_id, p.label)]) for p in planners]

    monkeypatch.setattr(executors, "run_trial", canned)  # the resume re-runs no simulation
    secret = tmp_path / "secret.png"
    secret.write_bytes(b"\x89PNG\r\n\x1a\n" + b"not in any report " * 8)
    secret_b64 = base64.b64encode(secret.read_bytes()).decode()
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "planners").mkdir()
    rng = random.Random(31)
    outcomes: Counter[tuple[str, int]] = Counter()
    damages: Counter[str] = Counter()
    run = tmp_path / "d" / "e" / "f" / "run"  # deep, so that ../../.. stays inside tmp_path
    readers = {
        "report": lambda: main(["report", str(run), "--no-plots"]),
        "replay": lambda: main(["campaign", "replay", str(run)]),
        "resume": lambda: run_command(lambda: run_campaign(campaign, run, progress=False) and 0),
    }
    for n in range(DOCUMENTS):
        shutil.copytree(base, run, symlinks=True)
        (outside / "linked.jsonl").unlink(missing_ok=True)
        what = _damage_config(run, rng, secret) if rng.random() < 0.2 else _damage_log(run, rng, secret, outside)
        damages[what] += 1
        before = _snapshot(tmp_path, run)
        for reader, call in readers.items():
            capsys.readouterr()
            code = call()
            err = capsys.readouterr().err
            if code == 3:  # say where: the same call again, with the traceback
                monkeypatch.setenv("AGRILOGIC_DEBUG", "1")
                call()
                err = "\n".join(capsys.readouterr().err.splitlines()[-8:])
            assert code != 3, (n, what, reader, err)
            if code == 2:
                assert err.count("\n") == 1 and err.startswith("agrilogic: error: "), (n, what, reader, err)
            outcomes[(reader, code)] += 1
        html = run / "report" / "report.html"
        if html.is_file():
            assert secret_b64 not in html.read_text(encoding="utf-8"), (n, what)
        after = _snapshot(tmp_path, run)
        assert after == before, (n, what, set(after) ^ set(before))
        shutil.rmtree(tmp_path / "d")
    print(dict(damages), dict(outcomes))
    assert sum(damages.values()) >= 500
    for reader in ("report", "replay", "resume"):  # the documents reach both outcomes of every reader
        assert outcomes[(reader, 0)] >= 20 and outcomes[(reader, 2)] >= 50, outcomes
