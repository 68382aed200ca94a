"""Keep llama.cpp's own log lines (``llama_kv_cache_iswa: ...``) off the terminal unless asked.

llama.cpp writes some lines straight to file descriptor 2 while a model loads, below
llama-cpp-python's ``verbose=False``; the backend runs the load inside
:func:`agrilogic.native_stderr.quiet_native_stderr` (the one implementation, shared with the
URDF loader), and ``--verbose`` skips the redirection (and turns llama-cpp-python's own logging on).
"""

from __future__ import annotations

from agrilogic.native_stderr import NativeLog, quiet_native_stderr

__all__ = ["NativeLog", "quiet_native_stderr"]
