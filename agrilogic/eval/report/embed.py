"""Which trial images report.html embeds: only image files inside the run, of a bounded size.

A record's ``scene.image`` is data from the log, so it may name any path (``../../home/...``,
``/etc/passwd``, a 1.5 GB file). The report embeds it only when every check passes, and
otherwise shows ``image not embedded: REASON`` in the trial's section and goes on:

* the path, with every link resolved, lies inside the run directory (the folder holding
  ``campaign.json``: the log's own folder, or two levels up for a planner view
  ``RUN/planners/LABEL/trials.jsonl``);
* it is a regular file of at most :data:`MAX_IMAGE_BYTES` (checked before reading; the read
  itself stops at the bound);
* its first bytes are a PNG or JPEG signature (the campaign writes PNG).

The same checks hold for every image a record names: the trial's image (``scene.image``), the
robot's look after a push (``execution.pushes[].seen.image``) and the second view
(``second_view.image``); :func:`image_html` is the one way the page shows any of them.
"""

from __future__ import annotations

import base64
import os
import stat
from dataclasses import dataclass
from html import escape
from pathlib import Path

#: Largest image file report.html embeds [bytes]; a campaign's 320 x 180 PNG is about 100 KB.
MAX_IMAGE_BYTES = 8 * 2**20
#: Signatures of the image formats embedded, and their MIME types.
SIGNATURES = ((b"\x89PNG\r\n\x1a\n", "image/png"), (b"\xff\xd8\xff", "image/jpeg"))
#: The file that marks a run directory's root.
RUN_MARKER = "campaign.json"


@dataclass(frozen=True)
class Embedded:
    """An image to embed (``data``, ``mime``) or why not (``reason``)."""

    data: bytes | None = None
    mime: str = ""
    reason: str = ""


def run_root(log_dir: Path) -> Path:
    """The run directory a log folder belongs to: the nearest of the folder, its parent and
    grandparent that holds ``campaign.json`` (a planner view lies at ``RUN/planners/LABEL``);
    the folder itself when none does."""
    for candidate in (log_dir, *list(log_dir.parents)[:2]):
        if (candidate / RUN_MARKER).is_file():
            return candidate
    return log_dir


def image_to_embed(name: object, log_dir: Path, root: Path | None = None) -> Embedded:
    """The image a record names (relative to ``log_dir``), checked as the module says."""
    if not isinstance(name, str) or not name or "\x00" in name:
        return Embedded(reason="not a file name")
    base = (root or run_root(log_dir)).resolve()
    try:
        path = (log_dir / name).resolve()
    except (OSError, RuntimeError, ValueError):  # a link loop, a name the OS refuses
        return Embedded(reason="the path cannot be resolved")
    if not path.is_relative_to(base):
        return Embedded(reason="outside the run directory")
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # O_NONBLOCK: a FIFO never blocks the report
    except OSError as exc:
        return Embedded(reason=f"cannot be read ({exc.strerror or exc})")
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            return Embedded(reason="not a regular file")
        if st.st_size > MAX_IMAGE_BYTES:
            return Embedded(reason=f"larger than {MAX_IMAGE_BYTES // 2**20} MiB ({st.st_size} bytes)")
        with os.fdopen(os.dup(fd), "rb") as fh:
            data = fh.read(MAX_IMAGE_BYTES + 1)
    except OSError as exc:
        return Embedded(reason=f"cannot be read ({exc.strerror or exc})")
    finally:
        os.close(fd)
    if len(data) > MAX_IMAGE_BYTES:
        return Embedded(reason=f"larger than {MAX_IMAGE_BYTES // 2**20} MiB")
    mime = next((m for sig, m in SIGNATURES if data.startswith(sig)), None)
    if mime is None:
        return Embedded(reason="not a PNG or JPEG image")
    return Embedded(data, mime)


def img_tag(data: bytes, alt: str, mime: str = "image/png") -> str:
    """An ``<img>`` with ``data`` inline as a data URI (the page references no file)."""
    return f'<img alt="{escape(alt)}" src="data:{mime};base64,{base64.b64encode(data).decode("ascii")}">'


def image_html(name: object, log_dir: Path, alt: str, what: str = "image", root: Path | None = None) -> str:
    """The image a record names, embedded when :func:`image_to_embed` allows it, else the line
    ``WHAT not embedded: REASON``."""
    found = image_to_embed(name, log_dir, root)
    if found.data is not None:
        return img_tag(found.data, alt, found.mime)
    return f'<p class="note">{escape(what)} not embedded: {escape(found.reason)}</p>'
