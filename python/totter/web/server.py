"""Run the web app with uvicorn: in the foreground (``totter serve``) or in a thread.

The thread form (:class:`ServerThread`) is what the browser interface and the tests
use to start a private server on a free port of 127.0.0.1.
"""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import uvicorn
from starlette.applications import Starlette

from totter.closing import Closing
from totter.errors import TotterError
from totter.web.app import IDLE_SECONDS, MAX_SESSIONS_PER_ADDRESS, WS_MAX_BYTES, create_app

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8000


def make_config(app: Starlette, host: str, port: int, log_level: str = "warning") -> uvicorn.Config:
    """The uvicorn settings the app is meant to run with (message size cap, no reload)."""
    return uvicorn.Config(
        app,
        host=host,
        port=port,
        log_level=log_level,
        ws_max_size=WS_MAX_BYTES,
        access_log=False,
        lifespan="off",
    )


def base_url(host: str, port: int) -> str:
    """``http://HOST:PORT``, with an IPv6 address in brackets as URLs need it."""
    return f"http://[{host}]:{port}" if ":" in host else f"http://{host}:{port}"


def listen(host: str, port: int) -> socket.socket:
    """A TCP socket bound to ``host``:``port`` (0: a free port), ready for uvicorn.

    Raises:
        OSError: If the address cannot be bound (a port in use, an unknown host, ...).
    """
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
    except OSError:
        sock.close()
        raise
    return sock


def serve(
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    store: Path | None = None,
    gaits: Path | None = None,
    log_level: str = "info",
    sock: socket.socket | None = None,
    idle_seconds: float = IDLE_SECONDS,
    sessions_per_address: int = MAX_SESSIONS_PER_ADDRESS,
) -> None:
    """Serve the app in the foreground until interrupted.

    Args:
        host: Interface to bind (127.0.0.1: this machine only).
        port: TCP port.
        store: Experiment run directory to list best gaits from.
        gaits: Folder of gait JSON files.
        log_level: uvicorn's log level.
        sock: A socket already bound by :func:`listen` (default: bind one here).
        idle_seconds: Close a play session whose page sends nothing for this long.
        sessions_per_address: Play sessions one client address may hold at once.

    Raises:
        OSError: If the address cannot be bound.
    """
    app = create_app(
        store=store,
        gaits=gaits,
        host=host,
        idle_seconds=idle_seconds,
        sessions_per_address=sessions_per_address,
    )
    sock = sock if sock is not None else listen(host, port)
    try:
        uvicorn.Server(make_config(app, host, port, log_level)).run(sockets=[sock])
    finally:
        sock.close()


class ServerStartError(TotterError, RuntimeError):
    """The web server did not start (in time, or at all)."""


class ServerThread(Closing):
    """``totter serve`` in a background thread, on a free port unless one is given.

    Example:
        >>> with ServerThread() as srv:  # doctest: +SKIP
        ...     print(srv.url)
        http://127.0.0.1:53211

    Args:
        host: Interface to bind.
        port: Port (0: a free one).
        store: Experiment run directory.
        gaits: Folder of gait files.
        **limits: The play sessions' limits (``idle_seconds``, ``sessions_per_address``)
            of :func:`~totter.web.app.create_app`.
    """

    def __init__(
        self,
        host: str = DEFAULT_HOST,
        port: int = 0,
        store: Path | None = None,
        gaits: Path | None = None,
        **limits: float,
    ) -> None:
        self.app = create_app(store=store, gaits=gaits, host=host, **limits)
        self._sock = listen(host, port)
        self.host, self.port = self._sock.getsockname()[:2]
        config = make_config(self.app, self.host, self.port)
        self._server = uvicorn.Server(config)
        # The thread must not touch signal handlers (they belong to the main thread).
        self._server.install_signal_handlers = lambda: None  # type: ignore[method-assign]
        self._thread = threading.Thread(
            target=self._server.run, kwargs={"sockets": [self._sock]}, daemon=True
        )

    @property
    def url(self) -> str:
        """The server's base URL."""
        return base_url(self.host, self.port)

    def start(self, timeout: float = 15.0) -> ServerThread:
        """Start serving and wait until the server accepts connections."""
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise ServerStartError("the web server did not start")
            time.sleep(0.02)
        return self

    def stop(self, timeout: float = 10.0) -> None:
        """Stop serving (open WebSockets are closed) and join the thread."""
        self._server.should_exit = True
        if self._thread.is_alive():
            self._thread.join(timeout)
        self._sock.close()

    def _open(self) -> ServerThread:
        return self.start()

    def close(self) -> None:
        """Stop the server (as :meth:`stop`)."""
        self.stop()
