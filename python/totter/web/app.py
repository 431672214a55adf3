"""The ``totter serve`` web app: play our QWOP in a browser and watch stored gaits.

Pages (hand-written HTML/JS/CSS in ``static/``):
    ``/``: the index (gait files from ``--gaits DIR`` and an experiment's best gaits).
    ``/play``: play the game with Q, W, O, P and R; the physics runs here, in the server.
    ``/watch?id=...``: replay a stored gait with play / pause / step / scrub / speed.
    ``/qwop-layout``: the play page drawn in the real QWOP page's layout (canvas, distance,
    game-over panel), to test the browser interface's ``qwop`` profile.

API:
    ``GET /api/world``: static drawing data (part sizes, hurdle, lines).
    ``GET /api/gaits``: the gait listing.
    ``GET /api/replay?id=file:NAME|trial:ID``: a replay computed with ``rollout(trace=True)``.
    ``POST /api/replay``: the same for a gait file sent as the request body.
    ``WS /ws/play``: a play session (see :mod:`totter.web.session`).
    ``POST /api/layout``, ``POST /api/layout/{id}/update``, ``POST /api/layout/{id}/reset``:
    the ``/qwop-layout`` page's sessions, stepped by the page's own loop, one request an
    update (see :mod:`totter.web.layout`).

Files are served only through Starlette's ``StaticFiles`` on the static folder; a
gait is looked up by name in the gait folder's listing, never by joining a path.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import json
import logging
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from totter.errors import InputError
from totter.game import UPDATES_PER_SECOND
from totter.web.layout import (
    MAX_LOAD_MS,
    MAX_UPDATE_BYTES,
    LayoutError,
    LayoutSessions,
    parse_update,
)
from totter.web.replay import (
    MAX_GAIT_BYTES,
    MAX_REPLAY_UPDATES,
    GaitError,
    GaitNotFoundError,
    compute_replay,
    gait_from_json,
    list_gait_files,
    load_gait_file,
    parse_gait_json,
    resolve_gait_file,
)
from totter.web.session import PlaySession
from totter.web.store import (
    StoreUnavailableError,
    TrialNotFoundError,
    list_best_gaits,
    load_trial_gait,
)
from totter.web.world import world_description

log = logging.getLogger("totter.web")

#: The folder of the page files.
STATIC_DIR = Path(__file__).parent / "static"
#: Play sessions served at once; more are refused (close code 1013, try again later).
MAX_SESSIONS = 64
#: Play sessions served at once to one client address (the rest refused with 1013), so
#: that no one address can take every session.
MAX_SESSIONS_PER_ADDRESS = 8
#: A play session whose page sends nothing for this long is closed (code 1001), so that
#: idle connections do not hold sessions others could use.
IDLE_SECONDS = 180.0
#: Replays computed at once.
MAX_CONCURRENT_REPLAYS = 2
#: Largest WebSocket message the protocol layer accepts (larger closes with 1009).
WS_MAX_BYTES = 1024 * 1024
_SECURITY_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-store",
}


def _page(name: str) -> Any:
    path = STATIC_DIR / name

    async def endpoint(request: Request) -> Response:
        return FileResponse(path, media_type="text/html", headers=_SECURITY_HEADERS)

    return endpoint


def _error(status: int, message: str) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status, headers=_SECURITY_HEADERS)


async def api_world(request: Request) -> Response:
    """Static drawing data."""
    return JSONResponse(world_description(), headers=_SECURITY_HEADERS)


async def api_gaits(request: Request) -> Response:
    """Gait files and, with ``--store``, the experiment's best gaits."""
    state = request.app.state
    gaits = await run_in_threadpool(list_gait_files, state.gaits_dir)
    body: dict[str, Any] = {"gaits": gaits, "store": None, "store_error": None}
    if state.store_dir is not None:
        try:
            body["store"] = await run_in_threadpool(list_best_gaits, state.store_dir)
        except StoreUnavailableError as exc:
            body["store_error"] = str(exc)
    return JSONResponse(body, headers=_SECURITY_HEADERS)


class ParameterError(InputError):
    """A request parameter that is not what it must be (answered with HTTP 400)."""


#: Largest trial id a request may name (SQLite's rowid is 64-bit signed).
MAX_TRIAL_ID = 2**63 - 1


def whole_number(text: str, name: str, low: int, high: int) -> int:
    """The one parser of every integer a request carries: ASCII digits only, in range.

    ``str.isdigit`` accepts characters ``int`` refuses (superscripts, circled digits)
    and ``int`` accepts what a URL should not carry (signs, spaces, underscores, other
    scripts' digits), so only ``0-9`` are taken, at most as many as ``high`` has.

    Raises:
        ParameterError: Naming the parameter, its range and what was sent.
    """
    ok = 0 < len(text) <= len(str(high)) and all("0" <= c <= "9" for c in text)
    if not ok or not low <= int(text) <= high:
        shown = text if len(text) <= 20 else f"{text[:20]}..."
        raise ParameterError(f"{name} must be a whole number in {low}..{high}, got {shown!r}")
    return int(text)


def query_int(request: Request, name: str, low: int, high: int) -> int | None:
    """A query parameter read by :func:`whole_number`; None when absent or empty."""
    raw = request.query_params.get(name)
    if not raw:
        return None
    return whole_number(raw, name, low, high)


def _max_updates(request: Request) -> int | None:
    return query_int(request, "max_updates", 1, MAX_REPLAY_UPDATES)


async def _replay_response(request: Request, load: Any) -> Response:
    state = request.app.state
    try:
        max_updates = _max_updates(request)
        async with state.replay_slots:
            gait = await run_in_threadpool(load)
            data = await run_in_threadpool(compute_replay, gait, max_updates)
    except ParameterError as exc:
        return _error(400, str(exc))
    except (GaitError, StoreUnavailableError) as exc:
        return _error(
            404 if isinstance(exc, (GaitNotFoundError, TrialNotFoundError)) else 400, str(exc)
        )
    return JSONResponse(data, headers=_SECURITY_HEADERS)


async def api_replay_get(request: Request) -> Response:
    """Replay a listed gait: ``?id=file:NAME`` or ``?id=trial:ID``."""
    ident = request.query_params.get("id", "")
    state = request.app.state
    kind, _, key = ident.partition(":")
    if kind == "file" and key:
        return await _replay_response(
            request, lambda: load_gait_file(resolve_gait_file(state.gaits_dir, key))
        )
    if kind == "trial":
        try:
            trial = whole_number(key, "the trial id of id=trial:ID", 0, MAX_TRIAL_ID)
        except ParameterError as exc:
            return _error(400, str(exc))
        if state.store_dir is None:
            return _error(404, "the server was started without an experiment store (--store)")
        return await _replay_response(request, lambda: load_trial_gait(state.store_dir, trial))
    return _error(400, "id must be file:NAME or trial:ID")


async def api_replay_post(request: Request) -> Response:
    """Replay a gait file sent as the request body (the watch page's file picker)."""
    body = await _body_within(request, MAX_GAIT_BYTES)
    if body is None:
        return _error(413, f"gait files are limited to {MAX_GAIT_BYTES // 1024} KiB")
    try:
        obj = parse_gait_json(body.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        reason = "" if isinstance(exc, (UnicodeDecodeError, RecursionError)) else f": {exc}"
        return _error(400, f"the body is not a JSON gait file{reason}")
    name = request.query_params.get("name", "uploaded gait")[:200]
    return await _replay_response(request, lambda: gait_from_json(obj, name))


async def _body_within(request: Request, limit: int) -> bytes | None:
    """The request body, or None once it passes ``limit`` bytes (read no further)."""
    chunks = []
    size = 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            return None
        chunks.append(chunk)
    return b"".join(chunks)


async def api_layout_new(request: Request) -> Response:
    """A new ``/qwop-layout`` session: ``{"session": id, "world": {...}, "frame": {...}}``.

    ``?load=MS`` answers after MS milliseconds (at most a minute): the page's asset
    loading, which takes real time whatever the page's clock says.
    """
    try:
        load_ms = query_int(request, "load", 0, MAX_LOAD_MS)
    except ParameterError as exc:
        return _error(400, f"{exc} (milliseconds)")
    if load_ms:
        await asyncio.sleep(load_ms / 1000)
    session = request.app.state.layout_sessions.new()
    body = {"session": session.id, "world": world_description(), "frame": session.layout_frame()}
    return JSONResponse(body, headers=_SECURITY_HEADERS)


async def api_layout_update(request: Request) -> Response:
    """One update of a ``/qwop-layout`` page's loop; answers the frame to draw."""
    session = request.app.state.layout_sessions.get(request.path_params["session"])
    if session is None:
        return _error(404, "no such session (it expired: reload the page)")
    body = await _body_within(request, MAX_UPDATE_BYTES)
    if body is None:
        return _error(413, f"an update request is at most {MAX_UPDATE_BYTES} bytes")
    try:
        mask, clicked = parse_update(body)
    except LayoutError as exc:
        return _error(400, str(exc))
    return JSONResponse(session.update(mask, clicked), headers=_SECURITY_HEADERS)


async def api_layout_reset(request: Request) -> Response:
    """Restart a ``/qwop-layout`` session's game (space after the end)."""
    session = request.app.state.layout_sessions.get(request.path_params["session"])
    if session is None:
        return _error(404, "no such session (it expired: reload the page)")
    session.reset()
    return JSONResponse(session.layout_frame(), headers=_SECURITY_HEADERS)


async def _clock(ws: WebSocket, session: PlaySession, errors: collections.deque) -> None:
    """Step the session at 30 Hz and send what changed (the only sender on ``ws``)."""
    loop = asyncio.get_running_loop()
    period = 1.0 / UPDATES_PER_SECOND
    next_t = loop.time()
    while True:
        now = loop.time()
        if now >= next_t:
            due = int((now - next_t) / period) + 1
            session.tick(due)
            next_t += due * period
        frame = session.frame()
        if frame is not None:
            await ws.send_text(json.dumps(frame, separators=(",", ":")))
        while errors:
            await ws.send_text(json.dumps({"type": "error", "error": errors.popleft()}))
        await asyncio.sleep(max(0.0, next_t - loop.time()))


async def ws_play(ws: WebSocket) -> None:
    """One play session per connection."""
    state = ws.app.state
    origin = ws.headers.get("origin")
    # A refusal accepts, then closes with its code (1008 policy, 1013 try again later):
    # closing before the handshake would be an HTTP 403 that says neither. Nothing is
    # sent before the close, so a refused page learns nothing else.
    if origin is not None and urlsplit(origin).netloc != ws.headers.get("host"):
        # Another site's page in the user's browser must not drive sessions here.
        await _refuse(ws, 1008, "cross-origin connections are refused")
        return
    if len(state.sessions) >= MAX_SESSIONS:
        await _refuse(ws, 1013, "too many sessions: try again later")
        return
    address = ws.client.host if ws.client is not None else "unknown"
    if state.addresses[address] >= state.sessions_per_address:
        await _refuse(ws, 1013, "too many sessions from your address: close one first")
        return
    state.addresses[address] += 1
    try:
        await _play(ws, state)
    finally:
        state.addresses[address] -= 1
        if state.addresses[address] <= 0:
            del state.addresses[address]


async def _play(ws: WebSocket, state: Any) -> None:
    """Serve one accepted play session until the page leaves or stays idle too long."""
    await ws.accept()
    session = PlaySession()
    state.sessions[session.id] = session
    errors: collections.deque = collections.deque(maxlen=8)
    idle = False
    try:
        hello = {"type": "hello", "session": session.id, "world": world_description()}
        await ws.send_text(json.dumps(hello))
        clock = asyncio.create_task(_clock(ws, session, errors))
        try:
            while not clock.done():
                recv = asyncio.create_task(ws.receive())
                await asyncio.wait(
                    {recv, clock}, timeout=state.idle_seconds, return_when=asyncio.FIRST_COMPLETED
                )
                if not recv.done():
                    recv.cancel()
                    idle = not clock.done()  # nothing from the page for idle_seconds
                    break
                msg = recv.result()
                if msg["type"] == "websocket.disconnect":
                    break
                raw = msg.get("text")
                if raw is None:
                    raw = msg.get("bytes")
                error = session.handle(raw)
                if error is not None:
                    errors.append(error)
        finally:
            if clock.done() and not clock.cancelled():
                exc = clock.exception()
                if exc is not None and not isinstance(exc, (OSError, WebSocketDisconnect)):
                    log.warning("play session %s stopped: %r", session.id, exc)
            clock.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):  # client gone
                await clock
        if idle:
            seconds = f"{state.idle_seconds:g}"
            await ws.close(code=1001, reason=f"idle for {seconds} s: reload the page to play")
    except (WebSocketDisconnect, RuntimeError, OSError):
        pass
    finally:
        state.sessions.pop(session.id, None)
        state.closed_sessions.append(session)


async def _refuse(ws: WebSocket, code: int, reason: str) -> None:
    """Accept the connection only to close it at once with ``code`` and ``reason``."""
    with contextlib.suppress(WebSocketDisconnect, RuntimeError, OSError):  # client gone
        await ws.accept()
        await ws.close(code=code, reason=reason)


def _allowed_hosts(host: str) -> list[str]:
    if host in ("0.0.0.0", "::", ""):
        return ["*"]
    return sorted({"127.0.0.1", "localhost", "::1", "[::1]", host})


def create_app(
    store: Path | None = None,
    gaits: Path | None = None,
    host: str = "127.0.0.1",
    *,
    idle_seconds: float = IDLE_SECONDS,
    sessions_per_address: int = MAX_SESSIONS_PER_ADDRESS,
) -> Starlette:
    """Build the app.

    Args:
        store: An experiment run directory whose best gaits the index lists.
        gaits: A folder of gait ``*.json`` files to list and replay.
        host: The interface the server binds; requests must name it (or a loopback
            name) in their Host header, unless it is all interfaces.
        idle_seconds: Close a play session whose page sends nothing for this long.
        sessions_per_address: Play sessions one client address may hold at once.

    Returns:
        The Starlette app; ``app.state.sessions`` maps session ids to live
        :class:`~totter.web.session.PlaySession` objects (``closed_sessions`` keeps
        the last few ended ones).
    """
    routes = [
        Route("/", _page("index.html")),
        Route("/play", _page("play.html")),
        Route("/watch", _page("watch.html")),
        Route("/qwop-layout", _page("qwop-layout.html")),
        Route("/api/world", api_world),
        Route("/api/gaits", api_gaits),
        Route("/api/replay", api_replay_get, methods=["GET"]),
        Route("/api/replay", api_replay_post, methods=["POST"]),
        Route("/api/layout", api_layout_new, methods=["POST"]),
        Route("/api/layout/{session:str}/update", api_layout_update, methods=["POST"]),
        Route("/api/layout/{session:str}/reset", api_layout_reset, methods=["POST"]),
        WebSocketRoute("/ws/play", ws_play),
        Mount("/static", StaticFiles(directory=STATIC_DIR), name="static"),
    ]
    app = Starlette(
        routes=routes,
        # Refuse requests for other host names (DNS rebinding); any name when bound to all.
        middleware=[Middleware(TrustedHostMiddleware, allowed_hosts=_allowed_hosts(host))],
    )
    app.state.store_dir = Path(store) if store is not None else None
    app.state.gaits_dir = Path(gaits) if gaits is not None else None
    app.state.sessions = {}
    app.state.layout_sessions = LayoutSessions()
    app.state.addresses = collections.Counter()
    app.state.idle_seconds = float(idle_seconds)
    app.state.sessions_per_address = int(sessions_per_address)
    app.state.closed_sessions = collections.deque(maxlen=32)
    app.state.replay_slots = asyncio.Semaphore(MAX_CONCURRENT_REPLAYS)
    return app
