"""Which rule files are in force: the packaged ``asp/`` folder, the user's ``--rules`` files (added)
and ``--replace-rules NAME=FILE`` (one packaged file replaced, explicitly); with the bounds on them.

A file's name never decides what it does. A ``--rules`` file is *added* to the programs that check
validity, whatever it is called; one named like a packaged file (``show.lp``, ``precondition.lp``,
...) is refused in one line, because until now such a name silently replaced the packaged file (a
user's ``show.lp`` holding ``#show harvest_near_green/1.`` switched the verifier off). Replacing a
packaged file takes ``--replace-rules verify/show.lp=FILE``, naming both.

Bounds, checked before a file is parsed (one line, exit 2): at most :data:`MAX_USER_FILES` user
files and :data:`MAX_USER_BYTES` bytes in all, at most :data:`MAX_WALK_ENTRIES` directory entries
walked under one ``--rules`` folder (symbolic links to folders are not followed), and the whole
loading under ``--solve-timeout`` (:class:`Deadline`). Each step is linear in the number of files.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from agrilogic.errors import RulesError, SolveTimeout

#: At most this many user rule files (``--rules`` and ``--replace-rules`` together).
MAX_USER_FILES = 1000
#: At most this many bytes in all user rule files together (16 MiB; the packaged asp/ is ~90 KB).
MAX_USER_BYTES = 16 * 1024 * 1024
#: At most this many directory entries (files and folders, any name) walked under one ``--rules`` folder.
MAX_WALK_ENTRIES = 100_000


@dataclass(frozen=True)
class Source:
    """One rule file in force, before it is parsed."""

    name: str  # logical name: relative to asp/ (packaged, replacement) or user/<path> (added)
    display: str  # how messages name it (asp/verify/show.lp, or the path the user gave)
    path: Path
    origin: str  # "packaged" | "user" | "replacement"
    replaces: str | None = None  # the packaged file a replacement stands in for (asp/...)


class Deadline:
    """The ``--solve-timeout`` bound on loading the rules (walking folders, reading, parsing)."""

    def __init__(self, timeout_s: float | None) -> None:
        self.timeout_s = timeout_s
        self._end = None if timeout_s is None else time.monotonic() + timeout_s

    def check(self, what: str) -> None:
        """Raise SolveTimeout naming ``what`` (e.g. "loading the rules (12 of 900 files parsed)") once past it."""
        if self._end is not None and self.timeout_s is not None and time.monotonic() > self._end:
            raise SolveTimeout(what, self.timeout_s)


def discover(root: Path) -> dict[str, Path]:
    """The ``.lp`` files under a folder, by path relative to it (sorted)."""
    return {p.relative_to(root).as_posix(): p for p in sorted(root.rglob("*.lp"))}


def gather(
    packaged: Mapping[str, Path], extra: Sequence[str | Path], replace: Sequence[str], deadline: Deadline
) -> tuple[Source, ...]:
    """The rule files in force, sorted by logical name: every packaged file (or its replacement)
    and every user file.

    Raises:
        RulesError: a missing path, a ``--replace-rules`` item that is not ``NAME=FILE`` naming a
            packaged file, a ``--rules`` file named like a packaged one, a bound exceeded.
        SolveTimeout: the walk ran past ``--solve-timeout``.
    """
    replaced = replacements(replace, packaged)
    by_base = {Path(name).name: name for name in packaged}
    chosen = {name: Source(name, f"asp/{name}", path, "packaged") for name, path in packaged.items()}
    for name, (path, display) in replaced.items():
        chosen[name] = Source(name, display, path, "replacement", f"asp/{name}")
    replacing = {path.resolve(): display for path, display in replaced.values()}
    added: set[Path] = set()
    budget = _Budget([path for path, _ in replaced.values()])
    for path, display in _user_files(extra, budget, deadline):
        if (packaged_name := by_base.get(path.name)) is not None:
            raise RulesError(f"named like the packaged rules file asp/{packaged_name}, which a --rules file never "
                             f"replaces (it is always added): to replace it pass --replace-rules "
                             f"{packaged_name}={display}; to add it, rename it", display)
        key = path.resolve()
        if key in replacing:
            raise RulesError(f"given both with --rules and with --replace-rules (as {replacing[key]})", display)
        if key in added:
            continue  # the same file twice (a folder and a file in it): added once
        added.add(key)
        chosen[f"user/{display}"] = Source(f"user/{display}", display, path, "user")
    return tuple(chosen[name] for name in sorted(chosen))


def replacements(items: Iterable[str], packaged: Mapping[str, Path]) -> dict[str, tuple[Path, str]]:
    """``--replace-rules NAME=FILE`` items: packaged logical name -> (file, display).

    NAME is a packaged file as ``agrilogic rules --loaded`` lists it, with or without ``asp/``.

    Raises:
        RulesError: not NAME=FILE, no such packaged file, the same one twice, FILE not a file.
    """
    out: dict[str, tuple[Path, str]] = {}
    names = ", ".join(sorted(packaged))
    for raw in items:
        name, sep, file = raw.partition("=")
        name = name.strip().removeprefix("asp/")
        where = f"--replace-rules {raw}"
        if not sep or not name or not file:
            raise RulesError(f"expected NAME=FILE, e.g. verify/show.lp=my_show.lp (packaged files: {names})", where)
        if name not in packaged:
            raise RulesError(f"no packaged rules file {name} (packaged files: {names})", where)
        if name in out:
            raise RulesError(f"asp/{name} is replaced twice (by {out[name][1]} and {file})", where)
        if not Path(file).is_file():
            raise RulesError(f"rules file not found: {file}", where)
        out[name] = (Path(file), file)
    return out


class _Budget:
    """The file and byte bounds over every user file, counted as they are found."""

    def __init__(self, first: Iterable[Path]) -> None:
        self.files = 0
        self.bytes = 0
        for path in first:
            self.add(path, str(path))

    def add(self, path: Path, display: str) -> None:
        self.files += 1
        if self.files > MAX_USER_FILES:
            raise RulesError(f"more than {MAX_USER_FILES} user rule files (--rules, --replace-rules); "
                             "merge them into fewer files", display)
        try:
            self.bytes += path.stat().st_size
        except OSError as exc:
            raise RulesError(f"cannot read the rules file ({exc.strerror or exc})", display) from None
        if self.bytes > MAX_USER_BYTES:
            raise RulesError(f"the user rule files hold more than {MAX_USER_BYTES // 2**20} MiB together "
                             f"({self.files} files so far)", display)


def _user_files(extra: Sequence[str | Path], budget: _Budget, deadline: Deadline) -> list[tuple[Path, str]]:
    """(path, display) of every ``--rules`` file, in the order given (a folder's files sorted)."""
    out: list[tuple[Path, str]] = []
    for item in extra:
        p = Path(item)
        if p.is_dir():
            found = _walk(p, deadline)
        elif p.is_file():
            found = [p]
        else:
            raise RulesError(f"rules path not found: {item}")
        for path in found:
            budget.add(path, str(path))
            out.append((path, str(path)))
    return out


def _walk(root: Path, deadline: Deadline) -> list[Path]:
    """The ``.lp`` files under ``root``, sorted; bounded in entries and time; links to folders not followed."""

    def refuse(exc: OSError) -> None:
        raise RulesError(f"cannot read the rules folder ({exc.strerror or exc})", exc.filename or str(root))

    found: list[Path] = []
    entries = 0
    for folder, dirs, files in os.walk(root, onerror=refuse):
        entries += len(dirs) + len(files)
        if entries > MAX_WALK_ENTRIES:
            raise RulesError(f"more than {MAX_WALK_ENTRIES} entries under the rules folder; "
                             "give the folder that holds the .lp files", str(root))
        found.extend(Path(folder, f) for f in files if f.endswith(".lp"))
        deadline.check(f"loading the rules (walking {root}: {entries} entries so far)")
    return sorted(found)
