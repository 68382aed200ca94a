"""One way to write a file so that a reader never sees half of it: the project's only atomic write.

The bytes go to a temporary file in the destination's own folder (so the rename stays on one
file system), are flushed to disk, and the temporary file is renamed over the destination
with :func:`os.replace`, which is atomic on POSIX and Windows. A crash or a kill leaves
either the old file or the new one, never a truncated one, and no temporary file behind.
Campaign logs, reports, scene bundles, checkpoints and images all go through here; a writer
that serialises to a file object (``torch.save``, PIL) writes to :class:`io.BytesIO` first.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

#: Permissions of a written file: ``mkstemp`` makes 0600, but results are meant to be read.
FILE_MODE = 0o644


def write_atomic(path: str | os.PathLike[str], data: bytes | str) -> Path:
    """Write ``data`` (text is encoded as UTF-8) to ``path`` atomically; return the path.

    The parent folder is created if missing. On any error the temporary file is removed and
    the destination keeps its previous content.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target
