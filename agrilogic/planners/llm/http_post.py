"""One HTTP POST under a whole-request deadline and a response-size cap (the HTTP backend's transport).

``urllib``'s ``timeout`` bounds each socket operation, not the request: a server that sends a
byte every few seconds held one ``plan`` for 203 s under a 120 s timeout.  Here a watchdog
timer shuts the socket down when the deadline passes, whatever the request is blocked on
(connect, headers, body), and the body is read in chunks up to a byte cap.  Every way it can
go wrong is one typed, one-line :class:`~agrilogic.errors.BackendError`.
"""

from __future__ import annotations

import contextlib
import http.client
import socket
import threading
import urllib.parse
from collections.abc import Mapping

from agrilogic.errors import BackendError

_CHUNK = 64 * 1024


class BackendUnavailable(BackendError):
    """The backend cannot be used at all (library missing, model file missing, server down)."""


class BackendTimeout(BackendError):
    """A generation ran past its time limit."""


class BackendFault(BackendError):
    """The backend failed during a generation (exception, HTTP error status, bad response)."""


class _Watchdog:
    """Shuts a connection's socket down once ``seconds`` have passed (and any socket attached later)."""

    def __init__(self, seconds: float) -> None:
        self.fired = threading.Event()
        self._lock = threading.Lock()
        self._sock: socket.socket | None = None
        self._timer = threading.Timer(seconds, self._fire)
        self._timer.daemon = True
        self._timer.start()

    def _fire(self) -> None:
        with self._lock:
            self.fired.set()
            self._shutdown()

    def _shutdown(self) -> None:
        if self._sock is not None:
            with contextlib.suppress(OSError):  # already closed: nothing left to stop
                self._sock.shutdown(socket.SHUT_RDWR)

    def attach(self, sock: socket.socket) -> None:
        with self._lock:
            self._sock = sock
            if self.fired.is_set():
                self._shutdown()

    def cancel(self) -> None:
        self._timer.cancel()


def _connection(url: urllib.parse.SplitResult, timeout_s: float, dog: _Watchdog) -> http.client.HTTPConnection:
    base: type[http.client.HTTPConnection] = (
        http.client.HTTPSConnection if url.scheme == "https" else http.client.HTTPConnection)

    class Watched(base):  # type: ignore[valid-type,misc]
        def connect(self) -> None:
            super().connect()
            dog.attach(self.sock)

    return Watched(url.hostname or "", url.port, timeout=timeout_s)


def _read_capped(resp: http.client.HTTPResponse, cap: int, where: str) -> bytes:
    length = resp.getheader("Content-Length")
    if length is not None and length.strip().isdigit() and int(length) > cap:
        raise BackendFault(f"{where}: response of {int(length)} bytes is over the {cap}-byte cap")
    parts: list[bytes] = []
    size = 0
    while True:
        chunk = resp.read(min(_CHUNK, cap + 1 - size))
        if not chunk:
            if resp.length:  # read(amt) returns b"" when the server closes early; say so
                raise http.client.IncompleteRead(b"".join(parts), resp.length)
            return b"".join(parts)
        parts.append(chunk)
        size += len(chunk)
        if size > cap:
            raise BackendFault(f"{where}: response over the {cap}-byte cap (stopped reading)")


def post(url: str, data: bytes, headers: Mapping[str, str], timeout_s: float, max_bytes: int) -> bytes:
    """POST ``data`` to ``url``; the response body (status 2xx) within ``timeout_s`` in all.

    Raises:
        BackendTimeout: the deadline passed (whatever the request was waiting for).
        BackendUnavailable: no connection (refused, unknown host).
        BackendFault: an HTTP error status, a body over ``max_bytes``, a connection closed
            mid-response, or any other protocol failure.
    """
    parts = urllib.parse.urlsplit(url)
    path = parts.path + (f"?{parts.query}" if parts.query else "")
    dog = _Watchdog(timeout_s)
    conn = _connection(parts, timeout_s, dog)
    try:
        try:
            conn.request("POST", path or "/", body=data, headers=dict(headers))
        except (ConnectionRefusedError, socket.gaierror) as exc:
            raise BackendUnavailable(f"{url}: cannot connect ({exc})") from exc
        resp = conn.getresponse()
        with resp:  # a closing response owns the socket: close it here, conn.close() will not
            if not 200 <= resp.status < 300:
                detail = " ".join(resp.read(300).decode("utf-8", "replace").split())
                raise BackendFault(f"{url}: HTTP {resp.status} {resp.reason}: {detail}")
            body = _read_capped(resp, max_bytes, url)
        if dog.fired.is_set():
            raise BackendTimeout(f"{url}: no complete answer within {timeout_s:g} s")
        return body
    except BackendError:
        raise
    except (OSError, http.client.HTTPException, ValueError) as exc:
        if dog.fired.is_set() or isinstance(exc, TimeoutError):
            raise BackendTimeout(f"{url}: no complete answer within {timeout_s:g} s") from exc
        raise BackendFault(f"{url}: {_describe(exc)}") from exc
    finally:
        dog.cancel()
        conn.close()


def _describe(exc: BaseException) -> str:
    if isinstance(exc, http.client.IncompleteRead):
        more = f"{exc.expected} more" if exc.expected is not None else "more"
        return f"the server closed the connection mid-response ({len(exc.partial)} bytes read, {more} expected)"
    if isinstance(exc, http.client.RemoteDisconnected):
        return "the server closed the connection without a response"
    text = " ".join(str(exc).split()) or type(exc).__name__
    return f"request failed ({type(exc).__name__}: {text[:200]})"
