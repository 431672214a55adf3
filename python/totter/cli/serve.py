"""``totter serve``: the play and watch pages on a local web server."""

from __future__ import annotations

import ipaddress
from pathlib import Path
from typing import Annotated

import typer

from totter.cli.errors import fail

# Kept here (not imported from totter.web.server) so that the `totter` command loads
# without the web extra; `serve` imports uvicorn only when it runs.
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8000
# The same as totter.web.app's IDLE_SECONDS and MAX_SESSIONS_PER_ADDRESS (a test checks).
DEFAULT_IDLE_SECONDS = 180.0
DEFAULT_SESSIONS_PER_ADDRESS = 8


def serve(
    host: Annotated[
        str, typer.Option(help="Interface to bind; the default serves this machine only.")
    ] = DEFAULT_HOST,
    port: Annotated[int, typer.Option(min=1, max=65535, help="TCP port.")] = DEFAULT_PORT,
    store: Annotated[
        Path | None,
        typer.Option(help="An experiment run directory: list its best gaits on the index page."),
    ] = None,
    gaits: Annotated[
        Path | None, typer.Option(help="A folder of gait JSON files to list and replay.")
    ] = None,
    idle_timeout: Annotated[
        float,
        typer.Option(
            min=1.0,
            max=86400.0,
            help="Close a /play session whose page sends nothing for this many seconds.",
        ),
    ] = DEFAULT_IDLE_SECONDS,
    sessions_per_address: Annotated[
        int,
        typer.Option(
            min=1,
            max=64,
            help="Play sessions one client address may hold at once (of 64 in all).",
        ),
    ] = DEFAULT_SESSIONS_PER_ADDRESS,
) -> None:
    """Play QWOP on our engine in a browser, and watch stored gaits.

    Open http://HOST:PORT/ for the index, /play to play (Q W O P, R to restart) and
    /watch to replay a gait file. The physics runs in this server, 30 updates/s.
    A /play session idle for --idle-timeout seconds is closed, and one address may
    hold at most --sessions-per-address sessions, so idle pages cannot lock others out.
    """
    if gaits is not None and not gaits.is_dir():
        raise fail(f"--gaits {gaits} is not a folder")
    if store is not None:
        from totter.experiments.store import Store, StoreError

        if not store.exists():
            raise fail(f"--store {store} does not exist")
        try:
            Store.open(store).close()
        except StoreError as exc:
            raise fail(f"--store: {exc}") from None
    try:
        from totter.web.server import base_url, listen
        from totter.web.server import serve as run
    except ImportError as exc:
        raise fail(
            f"totter serve needs the web extra ({exc.name} is missing): pip install 'totter[web]'"
        ) from None
    try:
        sock = listen(host, port)  # here, so that a port in use is one clear line
    except OSError as exc:
        raise fail(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    try:
        loopback = ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = host == "localhost"
    if not loopback:
        typer.echo(f"warning: serving on {host}: other machines can reach this server", err=True)
    typer.echo(f"Totter: {base_url(host, port)}/  (Ctrl-C to stop)", err=True)
    run(
        host=host,
        port=port,
        store=store,
        gaits=gaits,
        sock=sock,
        idle_seconds=idle_timeout,
        sessions_per_address=sessions_per_address,
    )


def main() -> None:  # pragma: no cover - for python -m totter.cli.serve
    """Run ``serve`` as a stand-alone command."""
    typer.run(serve)


if __name__ == "__main__":  # pragma: no cover
    main()
