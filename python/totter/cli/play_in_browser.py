"""``totter play-in-browser``: play a gait file on a QWOP page in headless Chromium."""

from __future__ import annotations

import contextlib
import json
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from totter.browser.detect import ColourSignature
from totter.browser.interface import MAX_PACE, MIN_PACE
from totter.cli.common import FitnessOption, ForceOption, GaitSecondsOption
from totter.cli.errors import UserError, check_number, check_writable_file, fail
from totter.errors import InputError
from totter.gaits.files import MAX_FILE_UPDATES
from totter.units import UPDATES_PER_SECOND

if TYPE_CHECKING:
    from totter.browser.page import BrowserRun

#: Page layouts ``--page`` accepts.
PAGE_NAMES = ("totter", "qwop", "other")


#: Longest run played in a browser (real time): one game hour, the bound of a file's own.
MAX_BROWSER_UPDATES = MAX_FILE_UPDATES
#: Longest wait before the click, in seconds.
MAX_SETTLE_SECONDS = 600.0


def _floats(text: str | None, n: int, name: str, high: float = 1.0) -> tuple[float, ...] | None:
    if text is None:
        return None
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != n:
        raise fail(f"{name} takes {n} comma-separated numbers, got {text!r}")
    if not all(0.0 <= v <= high for v in values):  # NaN fails too
        raise fail(f"{name} takes numbers in 0-{high:g}, got {text!r}")
    return values


def _check_numbers(
    seconds: float | None,
    max_updates: int | None,
    over_fraction: float | None,
    settle: float | None,
) -> int | None:
    """Check the numeric options; returns the time limit in updates, if one is given."""
    from totter.cli.common import renamed

    try:
        check_number("--max-updates", max_updates, low=1, high=MAX_BROWSER_UPDATES)
        high = MAX_BROWSER_UPDATES / UPDATES_PER_SECOND
        check_number("--seconds", seconds, low=0, low_open=True, high=high)
        if seconds is not None:
            seconds = max(1, round(seconds * UPDATES_PER_SECOND))
        limit = renamed("--seconds", seconds, "--max-updates", max_updates)
        check_number("--over-fraction", over_fraction, low=0, low_open=True, high=1)
        check_number("--settle", settle, low=0, high=MAX_SETTLE_SECONDS)
    except UserError as exc:
        raise fail(str(exc)) from None
    return limit


def play_in_browser(
    gait: Annotated[Path, typer.Argument(help="A gait JSON file (from evolve or a report).")],
    url: Annotated[
        str | None,
        typer.Option(help="The page to play on (default: start our own `totter serve` page)."),
    ] = None,
    seconds: GaitSecondsOption = None,
    max_updates: Annotated[int | None, typer.Option(hidden=True)] = None,  # old: in updates
    page: Annotated[
        str,
        typer.Option(
            help="Page layout: 'totter' (our play page), 'qwop' (the real HTML5 QWOP page: "
            "give its --url, no other option needed) or 'other' (set the options below)."
        ),
    ] = "totter",
    canvas: Annotated[str | None, typer.Option(help="CSS selector of the game canvas.")] = None,
    click: Annotated[str | None, typer.Option(help="Where to click to start: X,Y in 0-1.")] = None,
    over_colour: Annotated[
        str | None, typer.Option(help="Game-over screen colour R,G,B (0-255).")
    ] = None,
    over_fraction: Annotated[
        float | None, typer.Option(help="Share of the canvas in that colour that means game over.")
    ] = None,
    over_reference: Annotated[
        Path | None, typer.Option(help="A screenshot of the game-over screen to learn its colour.")
    ] = None,
    normal_reference: Annotated[
        Path | None,
        typer.Option(help="A screenshot of normal play, to learn the game-over colour better."),
    ] = None,
    result_box: Annotated[
        str | None, typer.Option(help="Where the result text is: LEFT,TOP,RIGHT,BOTTOM in 0-1.")
    ] = None,
    hud_box: Annotated[
        str | None,
        typer.Option(help="Where the running distance is: LEFT,TOP,RIGHT,BOTTOM in 0-1."),
    ] = None,
    settle: Annotated[
        float | None, typer.Option(help="Seconds to wait after loading, before the click.")
    ] = None,
    fitness: FitnessOption = "paper",
    exact: Annotated[
        bool | None,
        typer.Option(
            "--exact/--real-time",
            help="Exact (the default with --page qwop): run the page's own loop under a "
            "paused browser clock, keys between updates, checked against the engine as it "
            "goes (the engine's run, bit for bit, or an error naming the update where the "
            "page left it). Real time (the default on our own play page, which runs its game "
            "on the server and cannot be paused): keys at wall-clock moments, as the paper "
            "did; on the real page it misreads (keys land between updates: an evolved gait "
            "the engine scores 30.4 m read 'fallen 1.5 m').",
        ),
    ] = None,
    pace: Annotated[
        float | None,
        typer.Option(
            help=f"With --exact: advance the page at this many times wall speed, "
            f"{MIN_PACE:g} to {MAX_PACE:g} (1: watch it with --headed) (default: as fast as "
            "the page goes)."
        ),
    ] = None,
    shot: Annotated[
        Path | None, typer.Option(help="Save the canvas at the end here (PNG).")
    ] = None,
    video: Annotated[
        Path | None,
        typer.Option(
            help="With --exact: save a video of the whole run here (.gif, or .mp4 "
            "with totter[video], checked before the play). A video that cannot be saved "
            "(a full disk) is said after the result, with exit status 2."
        ),
    ] = None,
    headed: Annotated[bool, typer.Option(help="Show the browser window.")] = False,
    json_out: Annotated[
        bool, typer.Option("--json", help="End the output with one JSON line.")
    ] = False,
    force: ForceOption = False,
) -> None:
    """Play GAIT on a QWOP page, in real time as the paper did, or exactly.

    Real time (the default, the paper's interface): key presses at real-time moments
    at least 50 ms apart, game over detected by colour sampling every 0.25 s, the
    distance read by Tesseract OCR. --exact: the page's own loop is run update by
    update under a paused browser clock, the game started before any update and each
    key change placed between two updates, so the page plays the engine's run; the
    panel is read by OCR and a verdict line compares it with the engine. Both report
    outcome, distance and time (the fields of a simulated evaluation) beside what our
    engine predicts for the same schedule.

    --shot and --video never replace GAIT or a reference screenshot (through any link),
    nor a file that is there already unless --force is given.
    """
    from totter.browser.interface import BrowserPlayer, VideoNotSavedError
    from totter.browser.request import predicted, verdict

    if page not in PAGE_NAMES:
        raise fail(f"unknown --page {page!r} (valid: {', '.join(PAGE_NAMES)})")
    if exact is None:  # exact where it is exact: the real page's layout runs its own loop
        exact = page == "qwop"
    max_updates = _check_numbers(seconds, max_updates, over_fraction, settle)
    _check_exact_options(exact, pace, shot, video, page, url)
    _check_outputs(gait, shot, video, (over_reference, normal_reference), force)
    fit_fn = _fitness(fitness)
    g, limit = _gait(gait, max_updates)

    server = None
    video_error: VideoNotSavedError | None = None
    try:
        if url is None:
            if page != "totter":
                raise fail(f"--page {page} needs --url (the page with the game)")
            from totter.web.server import ServerThread

            server = ServerThread().start()
        profile = _profile(
            page,
            url if server is None else None,
            None if server is None else server.url,
            canvas=canvas,
            click=click,
            result_box=result_box,
            hud_box=hud_box,
            settle=settle,
            references=(over_reference, normal_reference),
            over_colour=over_colour,
            over_fraction=over_fraction,
        )
        with BrowserPlayer(profile, headless=not headed, exact=exact, pace=pace) as player:
            # A run is played once (no keys after it); a gait loops after its intro.
            try:
                run = player.play(g.schedule, limit, shot=shot, video=video)
            except VideoNotSavedError as exc:  # said after the result, which it never hides
                run, video_error = exc.run, exc
    except typer.Exit:
        raise
    except (RuntimeError, ValueError, OSError) as exc:  # no Chromium, bad option or image
        raise fail(str(exc)) from None
    finally:
        if server is not None:
            server.stop()

    simulated = predicted(g.unrolled(limit), limit)
    result = run.to_dict()
    differences = verdict(run, simulated) if exact and run.status != "error" else None
    if differences is not None:
        result["exact"] = not differences
    result["fitness"] = None
    if fit_fn is not None and result["distance"] is not None:
        with contextlib.suppress(ValueError):
            result["fitness"] = float(
                fit_fn(run.distance, run.game_seconds, finished=run.status == "finished")
            )
    if json_out:
        typer.echo(json.dumps({"url": profile.url, **result, "simulated": simulated}))
    else:
        _print_play(gait, g, run, result, simulated, differences, fitness, profile.url, exact)
    if video_error is not None:
        raise fail(video_error)
    if run.status == "error":
        raise typer.Exit(1)


def _fitness(name: str) -> Any:
    """The fitness function that scores the run (None when it cannot be loaded)."""
    try:
        from totter.fitness import get_fitness

        return get_fitness(name)
    except ImportError:  # scored only when the fitness module is installed
        return None
    except ValueError as exc:
        raise fail(str(exc)) from None


def _gait(path: Path, max_updates: int | None) -> tuple[Any, int]:
    """The gait file and the updates to play of it."""
    from totter.gaits.files import play_updates
    from totter.web.replay import GaitError, load_gait_file

    try:
        g = load_gait_file(path)
    except GaitError as exc:
        raise fail(str(exc)) from None
    try:
        limit = play_updates(path, g.schedule, g.extra, max_updates, option="--max-updates")
    except ValueError as exc:
        raise fail(exc) from None
    return g, limit


def _profile(
    page: str,
    url: str | None,
    own_server: str | None,
    *,
    canvas: str | None,
    click: str | None,
    result_box: str | None,
    hud_box: str | None,
    settle: float | None,
    references: tuple[Path | None, Path | None],
    over_colour: str | None,
    over_fraction: float | None,
) -> Any:
    """How to read the page: its layout's profile, with the options given over it."""
    from totter.browser.interface import PageProfile

    if own_server is not None:
        profile = PageProfile.totter(own_server)
    elif page == "totter":
        profile = PageProfile.totter_at(url)
    elif page == "qwop":
        profile = PageProfile.qwop(url)
    else:
        profile = PageProfile(url=url, settle_seconds=3.0)
    changes: dict = {}
    if canvas is not None:
        changes["canvas"] = canvas
    if page == "other" or canvas is not None:
        changes["ready"] = None
    if (xy := _floats(click, 2, "--click")) is not None:
        changes["click"] = xy
    if (box := _floats(result_box, 4, "--result-box")) is not None:
        changes["result_box"] = box
    if (box := _floats(hud_box, 4, "--hud-box")) is not None:
        changes["hud_box"] = box
    if settle is not None:
        changes["settle_seconds"] = settle
    sig = profile.game_over
    over_reference, normal_reference = references
    if over_reference is not None:
        if not over_reference.is_file():
            raise fail(f"--over-reference {over_reference} is not a file")
        if normal_reference is not None and not normal_reference.is_file():
            raise fail(f"--normal-reference {normal_reference} is not a file")
        sig = ColourSignature.from_reference(over_reference, normal=normal_reference)
    if (rgb := _floats(over_colour, 3, "--over-colour", high=255)) is not None:
        sig = replace(sig, colour=tuple(int(c) for c in rgb))
    if over_fraction is not None:
        sig = replace(sig, min_fraction=over_fraction)
    changes["game_over"] = sig
    return replace(profile, **changes)


def _print_play(
    path: Path,
    g: Any,
    run: BrowserRun,
    result: dict,
    simulated: dict,
    differences: list[str] | None,
    fitness: str,
    url: str,
    exact: bool,
) -> None:
    """The human report of a play: the page's run, the engine's, the verdict."""
    d = "?" if result["distance"] is None else f"{result['distance']:.1f} m"
    typer.echo(f"page:          {url}", err=True)
    typer.echo(f"outcome:       {run.status}", err=True)
    typer.echo(f"distance:      {d}", err=True)
    typer.echo(f"game seconds:  {run.game_seconds:.2f}", err=True)
    typer.echo(f"updates:       {run.updates}", err=True)
    if result["fitness"] is not None:
        typer.echo(f"fitness:       {result['fitness']:.2f} ({fitness})", err=True)
    typer.echo(
        f"our engine:    {simulated['status']}, {simulated['distance']:.1f} m, "
        f"{simulated['game_seconds']:.2f} s",
        err=True,
    )
    if exact:
        typer.echo(
            "mode:          exact: the page's own loop under a paused clock, clicked "
            "before any update (0 updates before the first click); "
            f"{run.wall_seconds or 0:.1f} s of wall time",
            err=True,
        )
        if g.pre_click_updates:
            typer.echo(
                f"note:          {path.name} was made for a game clicked after "
                f"{g.pre_click_updates} updates; the page's starts at once",
                err=True,
            )
    if differences is not None:
        typer.echo(
            "verdict:       exact: the page's outcome, distance and shown time are the engine's"
            if not differences
            else "verdict:       not exact: " + "; ".join(differences),
            err=True,
        )
    if run.error:
        typer.echo(f"error:         {run.error}", err=True)


def _check_exact_options(
    exact: bool,
    pace: float | None,
    shot: Path | None,
    video: Path | None,
    page: str,
    url: str | None,
) -> None:
    from totter.browser.request import check_play_mode

    try:
        check_number("--pace", pace, low=MIN_PACE, high=MAX_PACE)
        check_play_mode(exact, page, url, pace=pace, video=video)
        if video is not None:
            check_writable_file("--video", video)
            if video.suffix.lower() == ".mp4":
                _check_mp4_writer()
        if shot is not None:
            check_writable_file("--shot", shot)
    except InputError as exc:
        raise fail(str(exc)) from None


def _check_mp4_writer() -> None:
    """An MP4 needs imageio-ffmpeg: refused before the play, never after it."""
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise UserError(
            "--video: an MP4 needs imageio-ffmpeg: pip install 'totter[video]' (or give a .gif)"
        ) from None


def _check_outputs(
    gait: Path,
    shot: Path | None,
    video: Path | None,
    references: tuple[Path | None, Path | None],
    force: bool,
) -> None:
    """The rule for outputs (:mod:`totter.outputs`): no input overwritten, no stranger's file."""
    from totter.outputs import OutputError, check_outputs

    try:
        check_outputs(
            [("--shot", shot), ("--video", video)],
            [
                ("gait file", gait),
                ("--over-reference", references[0]),
                ("--normal-reference", references[1]),
            ],
            force=force,
        )
    except OutputError as exc:
        raise fail(str(exc)) from None


def main() -> None:  # pragma: no cover - for python -m totter.cli.play_in_browser
    """Run ``play_in_browser`` as a stand-alone command."""
    typer.run(play_in_browser)


if __name__ == "__main__":  # pragma: no cover
    main()
