#!/usr/bin/env python3
"""Every path a traced run wrote, read from ``strace -f -y`` output, and those outside the allowed folders.

    strace -f -qq -y -e trace=$(python scripts/trace_writes.py --syscalls) -o TRACE COMMAND...
    python scripts/trace_writes.py TRACE --cwd DIR --allow DIR [--allow DIR ...]

A write is a successful ``open``/``openat``/``creat`` with a write flag (the path strace decodes for
the returned descriptor), or a ``mkdir``/``rename``/``unlink``/``rmdir``/``link``/``symlink``/
``truncate`` (each path argument, resolved against the process's current directory, which is
followed through ``chdir`` and inherited on ``clone``/``fork``). Exit 0 when every write is under an
allowed folder (``/dev`` and ``/proc`` always are), 1 otherwise (the paths are listed), 2 for
unusable input.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

SYSCALLS = ("open,openat,creat,mkdir,mkdirat,rename,renameat,renameat2,unlink,unlinkat,rmdir,link,linkat,"
            "symlink,symlinkat,truncate,chdir,fchdir,clone,clone3,fork,vfork")
LINE = re.compile(r"^(\d+) +(.*)$")
CALL = re.compile(r"^(\w+)\((.*)\) += (-?\d+)(?:<([^>]*)>)?")
STRING = re.compile(r'(?:(AT_FDCWD|\d+)<([^>]*)>, )?"((?:[^"\\]|\\.)*)"')
WRITE_FLAGS = ("O_WRONLY", "O_RDWR", "O_CREAT", "O_TRUNC", "O_APPEND")
PATH_CALLS = {"mkdir", "mkdirat", "rename", "renameat", "renameat2", "unlink", "unlinkat", "rmdir", "link",
              "linkat", "symlink", "symlinkat", "truncate"}
ALWAYS = ("/dev", "/proc")


FORKS = ("clone", "clone3", "fork", "vfork")


def _calls(text: str) -> list[tuple[int, str]]:
    """(pid, "name(args) = ret") with strace's unfinished/resumed halves joined; an unfinished fork is
    also reported at once as (pid, "<forking>"), so a child that runs before its parent's fork returns
    inherits the parent's directory."""
    pending: dict[int, str] = {}
    out: list[tuple[int, str]] = []
    for raw in text.splitlines():
        m = LINE.match(raw)
        if not m:
            continue
        pid, rest = int(m.group(1)), m.group(2)
        if rest.endswith("<unfinished ...>"):
            pending[pid] = rest[: -len("<unfinished ...>")].rstrip()
            if pending[pid].split("(", 1)[0] in FORKS:
                out.append((pid, "<forking>"))
            continue
        resumed = re.match(r"^<\.\.\. \w+ resumed>(.*)$", rest)
        if resumed:
            rest = pending.pop(pid, "") + resumed.group(1)
        out.append((pid, rest))
    return out


def writes(text: str, cwd: Path) -> list[str]:
    """Every path written (absolute, in order, repeats dropped)."""
    cwds: dict[int, str] = {}
    first: int | None = None
    seen: dict[str, None] = {}
    forking: list[int] = []  # parents inside a fork call, most recent last
    for pid, call in _calls(text):
        if first is None:
            first = pid
            cwds[pid] = str(cwd)
        if pid not in cwds:  # a new process: its parent's directory
            cwds[pid] = cwds[forking[-1]] if forking else str(cwd)
        here = cwds[pid]
        if call == "<forking>":
            forking.append(pid)
            continue
        m = CALL.match(call)
        if not m:
            continue
        name, args, ret, ret_path = m.group(1), m.group(2), int(m.group(3)), m.group(4)
        if name in FORKS and pid in forking:
            forking.remove(pid)
        if ret < 0:
            continue
        if name in FORKS:
            cwds.setdefault(ret, here)
        elif name == "chdir":
            s = STRING.search(args)
            if s:
                cwds[pid] = os.path.normpath(os.path.join(here, s.group(3)))
        elif name == "fchdir":
            d = re.match(r"\d+<([^>]*)>", args)
            if d:
                cwds[pid] = d.group(1)
        elif name in ("open", "openat", "creat"):
            if (name == "creat" or any(f in args for f in WRITE_FLAGS)) and ret_path:
                seen[ret_path] = None
        elif name in PATH_CALLS:
            for s in STRING.finditer(args):
                base = s.group(2) if s.group(2) else here
                seen[os.path.normpath(os.path.join(base, s.group(3)))] = None
    return list(seen)


def outside(paths: list[str], allowed: list[Path]) -> list[str]:
    roots = [*ALWAYS, *(str(a.resolve()) for a in allowed)]
    return [p for p in paths if not any(p == r or p.startswith(r.rstrip("/") + "/") for r in roots)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    ap.add_argument("trace", nargs="?", type=Path, help="strace -f -y output")
    ap.add_argument("--cwd", type=Path, help="the directory the traced command started in")
    ap.add_argument("--allow", type=Path, action="append", default=[], help="a folder writes may go to")
    ap.add_argument("--syscalls", action="store_true", help="print the -e trace= list and exit")
    args = ap.parse_args(argv)
    if args.syscalls:
        print(SYSCALLS)
        return 0
    if args.trace is None or args.cwd is None or not args.trace.is_file():
        print("trace_writes: error: give TRACE (a file) and --cwd DIR", file=sys.stderr)
        return 2
    paths = writes(args.trace.read_text(encoding="utf-8", errors="replace"), args.cwd.resolve())
    bad = outside(paths, args.allow)
    print(f"{len(paths)} path(s) written, {len(bad)} outside {', '.join(str(a) for a in args.allow)}")
    for p in bad:
        print(f"  outside: {p}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
