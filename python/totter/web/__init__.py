"""``totter serve``: play our QWOP in a browser and watch stored gaits.

A Starlette app (:func:`~totter.web.app.create_app`) served by uvicorn
(:func:`~totter.web.server.serve`, or :class:`~totter.web.server.ServerThread` in a
background thread). The physics runs in the server on :class:`totter.game.Game`, one
per WebSocket session; the pages only draw. Needs the ``web`` extra.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ServerThread", "create_app", "serve"]


def __getattr__(name: str) -> Any:
    try:
        if name == "create_app":
            from totter.web.app import create_app

            return create_app
        if name in ("ServerThread", "serve"):
            from totter.web import server

            return getattr(server, name)
    except ImportError as exc:
        raise ImportError(
            f"totter.web needs the web extra ({exc.name} is missing): pip install 'totter[web]'"
        ) from exc
    raise AttributeError(f"module 'totter.web' has no attribute {name!r}")
