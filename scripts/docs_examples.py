#!/usr/bin/env python3
"""Run the console examples of the README and docs/*.md and compare their output with the page.

A ```console block holds commands (``$ `` lines; a line ending in ``\\`` continues on the next) and
the output each prints, stdout and stderr together as a terminal shows them. Each block runs in one
working directory, its commands one after another in one bash shell (an ``export`` carries over).
Compared after normalising only what must vary between runs: wall times (``38.9 ms``, ``in 4.0 s
(60.3 records/min)``, ``"generation_s": 7.6`` and jq's ``"generation_s":7.6``), the working
directory's own path, and trailing blanks.
A line ``...`` of the page stands for any number of lines, and ``...`` inside a line for any text.

A comment on the line before the fence marks a block: ``<!-- example: slow -->`` (the language
model: run, but left out by ``--fast``), ``<!-- example: skip REASON -->`` (not run; the reason is
printed).

    python scripts/docs_examples.py README.md docs/*.md --workdir DIR [--fast] [--update]

``--update`` writes each command's actual output back into the page (commands whose expected
output holds ``...`` are left as they are and reported). Exit 0 when every example matches, 1 when
one differs, 2 for unusable arguments.
"""

from __future__ import annotations

import argparse
import difflib
import os
import re
import secrets
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

FENCE = re.compile(r"^(\s*)```console\s*$")
MARK = re.compile(r"<!--\s*example:\s*(slow|skip)\b\s*(.*?)\s*-->")
#: (pattern, replacement): what must vary between runs, applied to the page and to the output alike.
NORMALISE: tuple[tuple[re.Pattern[str], str], ...] = (
    (re.compile(r"\b\d+(?:\.\d+)? ms\b"), "<T> ms"),
    (re.compile(r"\bin \d+(?:\.\d+)? s \(\d+(?:\.\d+)? records/min\)"), "in <T> s (<R> records/min)"),
    (re.compile(r'"(\w+_s)":( ?)\d+(?:\.\d+)?(?:e-?\d+)?'), r'"\1":\2<T>'),  # json.dumps and jq -c
)


@dataclass(frozen=True)
class Command:
    """One ``$`` command of a block and the output the page shows for it."""

    text: str  # as bash reads it (continuation lines joined by a backslash-newline)
    expected: tuple[str, ...]
    line: int  # 1-based line of the ``$`` in the page
    output_start: int  # 0-based index of the first output line in the page (== output_end when none)
    output_end: int
    indent: str


@dataclass(frozen=True)
class Block:
    """One ```console block."""

    path: Path
    line: int  # 1-based line of the fence
    commands: tuple[Command, ...]
    mark: str  # "", "slow" or "skip"
    reason: str

    @property
    def name(self) -> str:
        return f"{self.path.name}:{self.line}"


def parse(path: Path, text: str | None = None) -> list[Block]:
    """Every ```console block of ``path`` (``text``: its content, read from ``path`` when None)."""
    lines = (path.read_text(encoding="utf-8") if text is None else text).splitlines()
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, fence = m.group(1), i
        mark = MARK.search(lines[i - 1]) if i else None
        i += 1
        starts: list[tuple[list[str], int, int]] = []  # (command lines, 1-based line, first output index)
        outputs: list[list[str]] = []
        while i < len(lines) and lines[i].strip() != "```":
            raw = lines[i][len(indent):] if lines[i].startswith(indent) else lines[i].lstrip()
            if raw.startswith("$ "):
                cmd, line = [raw[2:]], i + 1
                while cmd[-1].endswith("\\") and i + 1 < len(lines):
                    i += 1
                    cmd.append(lines[i].strip())
                starts.append((cmd, line, i + 1))
                outputs.append([])
            elif starts:
                outputs[-1].append(raw.rstrip())
            i += 1
        ends = [s[2] for s in starts[1:]]
        ends = [e - (len(starts[k + 1][0])) for k, e in enumerate(ends)] + [i]
        commands = tuple(Command("\n".join(c), tuple(out), line, first, end, indent)
                         for (c, line, first), out, end in zip(starts, outputs, ends, strict=True))
        blocks.append(Block(path, fence + 1, commands, mark.group(1) if mark else "",
                            mark.group(2) if mark else ""))
        i += 1
    return blocks


def normalise(line: str) -> str:
    for pattern, replacement in NORMALISE:
        line = pattern.sub(replacement, line)
    return line.rstrip()


def matches(expected: tuple[str, ...], actual: list[str]) -> bool:
    """Whether ``actual`` is what the page shows (``...`` lines and ``...`` inside lines as wildcards)."""
    parts = []
    for line in expected:
        if line.strip() == "...":
            parts.append(r"(?:[^\n]*\n)*?")
        else:
            parts.append(".*".join(re.escape(p) for p in normalise(line).split("...")) + r"\n")
    text = "".join(normalise(a) + "\n" for a in actual)
    return re.fullmatch("".join(parts), text) is not None


@dataclass(frozen=True)
class Outcome:
    """What one command printed, and whether it matches the page."""

    command: Command
    actual: tuple[str, ...]
    exit_code: int | None  # None: the block timed out before it ended
    ok: bool

    def diff(self) -> str:
        return "\n".join(difflib.unified_diff([normalise(x) for x in self.command.expected],
                                              [normalise(x) for x in self.actual], "page", "actual", lineterm=""))


def run_block(block: Block, workdir: Path, env: dict[str, str], timeout_s: float) -> list[Outcome]:
    """Run the block's commands in one bash shell in ``workdir``; one outcome per command."""
    token = f"@@example-{secrets.token_hex(8)}@@"
    script = ["set -u"]
    for k, c in enumerate(block.commands):
        script += [f"printf '%s\\n' '{token} start {k}'", f"{{ {c.text}\n}} 2>&1", f"echo \"{token} end {k} $?\""]
    try:
        proc = subprocess.run(["bash", "-c", "\n".join(script)], cwd=workdir, env=env, stdin=subprocess.DEVNULL,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout_s, check=False)
        out = proc.stdout.decode("utf-8", "replace")
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or b"").decode("utf-8", "replace") + f"\n(timed out after {timeout_s:.0f} s)\n"
    here = str(workdir.resolve()) + "/"
    outputs: dict[int, list[str]] = {}
    codes: dict[int, int] = {}
    current = -1
    for line in out.splitlines():
        if line.startswith(token):
            _, what, index, *rc = line.split()
            current = int(index) if what == "start" else -1
            if what == "end":
                codes[int(index)] = int(rc[0])
            continue
        if current >= 0:
            outputs.setdefault(current, []).append(line.replace(here, ""))
    result = []
    for k, c in enumerate(block.commands):
        actual = tuple(outputs.get(k, []))
        result.append(Outcome(c, actual, codes.get(k), k in codes and matches(c.expected, list(actual))))
    return result


def has_wildcard(expected: tuple[str, ...], actual: tuple[str, ...]) -> bool:
    """Whether the page's output uses ``...`` as a wildcard: a ``...`` line, or a line holding ``...``
    that the actual output does not print as it stands (``obj(...)`` printed by the command is text)."""
    printed = {normalise(a) for a in actual}
    return any(x.strip() == "..." or ("..." in x and normalise(x) not in printed) for x in expected)


def update(path: Path, outcomes: list[Outcome]) -> int:
    """Write each differing command's actual output into ``path``; returns how many were rewritten
    (an output that uses ``...`` as a wildcard is left as it is: that is the page's choice)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    done = 0
    for o in sorted(outcomes, key=lambda o: o.command.output_start, reverse=True):
        c = o.command
        if o.ok or o.exit_code is None or has_wildcard(c.expected, o.actual):
            continue
        lines[c.output_start:c.output_end] = [(c.indent + x).rstrip() for x in o.actual]
        done += 1
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return done


def default_env(bin_dir: Path | None) -> dict[str, str]:
    env = dict(os.environ)
    if bin_dir is not None:
        env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("MUJOCO_GL", "egl")
    env["COLUMNS"] = "120"
    return env


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    ap.add_argument("pages", nargs="+", type=Path, help="Markdown files (README.md docs/*.md)")
    ap.add_argument("--workdir", type=Path, required=True, help="where the examples run (their relative paths)")
    ap.add_argument("--bin", type=Path, help="put this folder first on PATH (where `agrilogic` is)")
    ap.add_argument("--fast", action="store_true", help="leave out the blocks marked slow")
    ap.add_argument("--update", action="store_true", help="write the actual outputs back into the pages")
    ap.add_argument("--timeout", type=float, default=600, help="per block [s] (600)")
    args = ap.parse_args(argv)
    if not args.workdir.is_dir():
        print(f"docs_examples: error: --workdir {args.workdir}: no such folder", file=sys.stderr)
        return 2
    env = default_env(args.bin)
    failed = run = 0
    for page in args.pages:
        outcomes: list[Outcome] = []
        for block in parse(page):
            if block.mark == "skip" or (block.mark == "slow" and args.fast):
                print(f"{block.name}: not run ({block.mark}{': ' + block.reason if block.reason else ''})")
                continue
            for o in run_block(block, args.workdir, env, args.timeout):
                run += 1
                outcomes.append(o)
                first = o.command.text.splitlines()[0]
                print(f"{page.name}:{o.command.line}: {'ok  ' if o.ok else 'DIFF'} (exit {o.exit_code}) $ {first}")
                if not o.ok:
                    failed += 1
                    print(o.diff())
        if args.update and outcomes:
            print(f"{page}: {update(page, outcomes)} output(s) rewritten")
    print(f"{run - failed} of {run} example command(s) match")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
