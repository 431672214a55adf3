"""``totter replay``: play a gait or a run on the engine, alone or racing a ghost.

The outcome is printed; ``--video`` draws the game update by update (a film), each frame
streamed to the writer as it is drawn. With ``--ghost B.json`` a second run is played
beside the first, drawn faded on the same track, and the video ends on a card with each
one's finish time.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import typer

from totter.cli.common import FitnessOption, ForceOption, GaitSecondsOption
from totter.cli.errors import (
    UserError,
    check_number,
    check_writable_file,
    err,
    plain,
    stopped_cleanly,
)
from totter.units import UPDATES_PER_SECOND

#: Upper bounds of options (far above any real use: they catch slips, not choices).
#: --seconds: one game hour, the bound of a file's own length (MAX_FILE_UPDATES).
MAX_REPLAY_SECONDS = 3600.0
MAX_VIDEO_WIDTH = 3840
#: Refuse a video whose drawing and writing would need more memory than this.
MAX_VIDEO_BYTES = 4 * 1024**3
#: Bytes a film takes per update while it is recorded (its bodies, hurdle, score, camera
#: and keys: 0.7 KB kept, 1.2 KB at the peak of play_film, measured).
FILM_BYTES_PER_UPDATE = 1200
#: Game seconds the card at the end of a race shows for.
CARD_SECONDS = 2.5


@dataclass(frozen=True)
class _Played:
    """One gait or run played on the engine."""

    path: Path
    label: str
    status: str
    updates: int
    distance: float
    game_seconds: float

    def card_line(self) -> str:
        """How it ended, for the card at the end of a race."""
        if self.status == "finished":
            return f"{self.label}: finished in {self.game_seconds:.2f} s"
        return f"{self.label}: {self.status}, {self.distance:.1f} m at {self.game_seconds:.2f} s"

    def to_dict(self, fitness: float) -> dict[str, Any]:
        """Its JSON object."""
        return {
            "status": self.status,
            "updates": self.updates,
            "distance": self.distance,
            "game_seconds": self.game_seconds,
            "fitness": fitness,
        }

    def race_key(self) -> tuple[int, float, float]:
        """Its place in a race (:func:`totter.fitness.race_key`)."""
        from totter.fitness import race_key

        return race_key(self.status == "finished", self.distance, self.game_seconds)

    def outcome_text(self) -> str:
        """How it ended: a finish by its time, any other end by its status and distance."""
        if self.status == "finished":
            return (
                f"finished in {self.game_seconds:.2f} game s ({self.updates} updates), "
                f"{self.distance:.1f} m"
            )
        return (
            f"{self.status} after {self.updates} updates ({self.game_seconds:.2f} game s), "
            f"{self.distance:.1f} m"
        )


def _updates_for(path: Path, gf: Any, seconds: float | None) -> int:
    """Updates to play: ``seconds``, else the file's own length.

    That is its stored limit, a run's length or the 45 s default
    (:func:`~totter.gaits.files.play_updates`, the rule and the bound of every player).
    """
    from totter.gaits.files import play_updates
    from totter.game import UPDATES_PER_SECOND

    requested = None if seconds is None else max(1, round(seconds * UPDATES_PER_SECOND))
    return play_updates(path, gf.schedule, gf.extra, requested, option="--seconds")


def _load(path: Path) -> Any:
    from totter.game import GAME_VERSION
    from totter.policy.runs import load_gait_or_policy

    gf = load_gait_or_policy(path)
    if "policy" in gf.extra:
        # A learned policy plays as the run it makes from the reference start.
        err.print(f"{plain(path)} is a policy: playing its run from the reference start")
    if gf.game_version and gf.game_version != GAME_VERSION:
        err.print(
            f"[yellow]warning:[/yellow] {plain(path)} was written for "
            f"{plain(gf.game_version)}; this engine is {GAME_VERSION}"
        )
    return gf


def _play(path: Path, gf: Any, label: str, max_updates: int, threads: int | None) -> _Played:
    from totter.game import rollout

    if gf.pre_click_updates:
        err.print(f"{plain(path)} starts {gf.pre_click_updates} updates before the first click")
    res = rollout(
        [gf.masks_for(max_updates)],
        max_updates,
        loop=gf.loop,
        threads=threads,
        pre_click_updates=gf.pre_click_updates,
    )
    return _Played(
        path=path,
        label=label,
        status=str(res.status[0]),
        updates=int(res.updates[0]),
        distance=float(res.distance[0]),
        game_seconds=float(res.game_seconds[0]),
    )


def _frame_count(lengths: list[int], stride: int) -> int:
    """Frames of the video of plays of these lengths (a race adds its card)."""
    from totter.render import frame_indices, race_frames

    if len(lengths) == 1:
        return len(frame_indices(lengths[0], stride))
    return race_frames(lengths[0], lengths[1], stride)


def _check_video_memory(lengths: list[int], stride: int, width: int, *, gif: bool) -> None:
    """Refuse, before any work, a video whose drawing would need over MAX_VIDEO_BYTES.

    Frames are streamed to the writer; a GIF's writer keeps each (a byte a pixel), an
    MP4's none (:func:`totter.render.video_memory_bytes`, tested against measured peaks);
    the films they are drawn from are kept whole.
    """
    from totter.render import video_memory_bytes

    frames = _frame_count(lengths, stride)
    films = sum((n + 1) * FILM_BYTES_PER_UPDATE for n in lengths)
    need = video_memory_bytes(frames, width, width * 5 // 8, gif=gif) + films
    if need > MAX_VIDEO_BYTES:
        raise UserError(
            f"the GIF would need about {need / 1024**3:.1f} GiB of memory ({frames} frames "
            f"of {width} px, over the {MAX_VIDEO_BYTES // 1024**3} GiB limit): raise "
            "--stride or lower --seconds or --width, or write an --mp4 (streamed)"
        )


def _write_videos(
    played: list[_Played],
    files: list[tuple[Path, Any]],
    lengths: list[int],
    gif: Path | None,
    mp4: Path | None,
    stride: int,
    width: int,
) -> None:
    """Draw the run (or the race) and stream it, frame by frame, to each video asked for."""
    from totter.render import play_film, save_gif, save_mp4, stream_race, stream_run

    # The game itself, update by update: its score, camera and hurdle as shown.
    films = [
        play_film(gf.schedule.unrolled(n), n, pre_click_updates=gf.pre_click_updates, label=p.label)
        for (_, gf), p, n in zip(files, played, lengths, strict=True)
    ]
    height = width * 5 // 8
    if len(films) == 1:
        caption = f"{files[0][1].representation} gait" if files[0][1].loop else "run"
        reel = stream_run(films[0], stride=stride, width=width, height=height, caption=caption)
    else:
        reel = stream_race(
            films[0],
            films[1],
            card=_race_card(played[0], played[1]),
            stride=stride,
            width=width,
            height=height,
            caption=f"{played[0].label} against the ghost {played[1].label}",
            card_seconds=CARD_SECONDS,
        )
    if gif is not None:
        save_gif(reel, gif)
        err.print(f"wrote {plain(gif)} ({len(reel)} frames, GIF)")
    if mp4 is not None:
        save_mp4(reel, mp4)
        err.print(f"wrote {plain(mp4)} ({len(reel)} frames, MP4)")


def _race_card(run: _Played, ghost: _Played) -> list[str]:
    """Each run's finish time, and by how much the faster finished first."""
    lines = [run.card_line(), ghost.card_line()]
    gap = _first_by(run, ghost)
    if gap is not None:
        lines.append(f"{gap[0].label} first by {gap[1]:.2f} s")
    return lines


def _first_by(run: _Played, ghost: _Played) -> tuple[_Played, float] | None:
    """The run that finished first and by how many game seconds, if both finished apart."""
    if run.status == ghost.status == "finished" and run.updates != ghost.updates:
        ahead, behind = sorted((run, ghost), key=_Played.race_key)
        return ahead, (behind.updates - ahead.updates) / UPDATES_PER_SECOND
    return None


#: The video formats ``--video`` writes, by suffix.
VIDEO_SUFFIXES = (".gif", ".mp4")


def _videos(video: Path | None, gif: Path | None, mp4: Path | None) -> tuple[Path | None, ...]:
    """The GIF and MP4 to write: ``--video``'s by its suffix, or the old ``--gif``/``--mp4``.

    The old names (hidden, kept for one release) write their format whatever the suffix.

    Raises:
        UserError: For a ``--video`` suffix that names no format, or two videos of a kind.
    """
    from totter.cli.common import renamed

    if video is None:
        gif = renamed("--video", None, "--gif", gif)
        mp4 = renamed("--video", None, "--mp4", mp4)
        return gif, mp4
    suffix = video.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise UserError(
            f"--video {video}: the format comes from the suffix "
            f"(valid: {', '.join(VIDEO_SUFFIXES)})"
        )
    if (gif if suffix == ".gif" else mp4) is not None:
        raise UserError(f"--video {video} and the old --{suffix[1:]} both name a {suffix} video")
    return (video, mp4) if suffix == ".gif" else (gif, video)


def replay(
    gait: Annotated[Path, typer.Argument(help="A gait file written by totter.")],
    ghost: Annotated[
        Path | None,
        typer.Option(help="A second gait or run to race against, drawn faded on the same track."),
    ] = None,
    video: Annotated[
        Path | None,
        typer.Option(
            help="Write the run as a video, its format from the suffix: .gif, or .mp4 "
            "(needs imageio-ffmpeg)."
        ),
    ] = None,
    gif: Annotated[Path | None, typer.Option(hidden=True)] = None,  # old name: a GIF
    mp4: Annotated[Path | None, typer.Option(hidden=True)] = None,  # old name: an MP4
    seconds: GaitSecondsOption = None,
    stride: Annotated[int, typer.Option(help="Draw every STRIDE-th update.")] = 2,
    width: Annotated[int, typer.Option(help="Video width in pixels (height = 5/8).")] = 640,
    fitness: FitnessOption = "paper",
    json_out: Annotated[
        bool, typer.Option("--json", help="End the output with one JSON line of the outcome.")
    ] = False,
    threads: Annotated[
        int | None,
        typer.Option(
            help="Native engine threads in this process: the outcome is the same for any "
            "(default: all cores)."
        ),
    ] = None,
    force: ForceOption = False,
) -> None:
    """Replay a gait or a run on the engine: print the outcome, optionally render a video.

    A run file (``"loop": false``, as `totter sprint` writes) is played once from spawn,
    by default for its whole length; a gait loops, by default for the limit it was
    evolved with (its stored max_updates) or 45 game seconds.

    The video plays at game speed (30 updates a second, whatever --stride): the runner in
    kit on the track with its metre marks, the hurdle, the start and the 100 m line, the
    game's score and clock and the keys held; a finish or fall is stamped and held on
    screen. With --ghost, the second run is drawn faded beside it (the camera follows the
    first), each stops at its own end, and the video ends on a card with each one's time.
    Frames are drawn one at a time and streamed to the writer.

    A video never replaces the gait or the ghost it plays (through any link), nor a file
    that is there already unless --force is given. Ctrl-C or SIGTERM leaves no partial
    video (exit 130 or 143).
    """
    with stopped_cleanly("no video was written"):
        from totter.fitness import get_fitness
        from totter.game import MAX_THREADS
        from totter.outputs import check_outputs

        if seconds is not None:
            check_number("--seconds", seconds, low=0, low_open=True, high=MAX_REPLAY_SECONDS)
        if threads is not None:
            check_number("--threads", threads, low=1, high=MAX_THREADS)
        check_number("--stride", stride, low=1)
        check_number("--width", width, low=64, high=MAX_VIDEO_WIDTH)
        inputs = [("gait file", gait), ("--ghost", ghost)]
        named = [("--video", video), ("--gif", gif), ("--mp4", mp4)]
        # An output that is an input is the first thing refused, whatever its suffix.
        check_outputs([(o, p) for o, p in named if p is not None], inputs, force=True)
        gif, mp4 = _videos(video, gif, mp4)
        for option, target in (("--video", gif), ("--video", mp4)):
            if target is not None:
                check_writable_file(option, target)
        check_outputs([("--gif", gif), ("--mp4", mp4)], inputs, force=force)
        if mp4 is not None:
            try:
                import imageio_ffmpeg  # noqa: F401
            except ImportError:
                raise UserError(
                    "MP4 output needs imageio-ffmpeg: pip install 'totter[video]' (or write a .gif)"
                ) from None
        fit_fn = get_fitness(fitness)
        files = [(gait, _load(gait))]
        if ghost is not None:
            files.append((ghost, _load(ghost)))
        lengths = [_updates_for(p, gf, seconds) for p, gf in files]
        check_number("--stride", stride, low=1, high=max(max(lengths), 1))
        want_video = gif is not None or mp4 is not None
        if want_video:
            _check_video_memory(lengths, stride, width, gif=gif is not None)
        labels = [p.name for p, _ in files]
        if len(labels) == 2 and labels[0] == labels[1]:
            labels = ["run", "ghost"]
        played = [
            _play(p, gf, label, n, threads)
            for (p, gf), label, n in zip(files, labels, lengths, strict=True)
        ]
        if want_video:
            _write_videos(played, files, lengths, gif, mp4, stride, width)
    fits = [
        float(fit_fn(p.distance, p.game_seconds, finished=p.status == "finished")) for p in played
    ]
    # With a ghost, the lines are in race order: a finish by its time, ahead of any run
    # that did not finish (the fitness, shown by name, does not rank).
    order = sorted(range(len(played)), key=lambda i: played[i].race_key())
    for place, i in enumerate(order, 1):
        p = played[i]
        who = f"{place}. " if len(played) > 1 else ""
        who += "ghost " if i else ""
        err.print(
            f"{who}{plain(p.path)}: {p.outcome_text()}, {plain(fitness)} fitness {fits[i]:.2f}"
        )
    if ghost is not None:
        gap = _first_by(played[0], played[1])
        if gap is not None:
            err.print(f"{plain(gap[0].path)} finished first, by {gap[1]:.2f} game s")
    if json_out:
        obj = played[0].to_dict(fits[0])
        obj["fitness_name"] = fitness if isinstance(fitness, str) else None
        if ghost is not None:
            obj["ghost"] = played[1].to_dict(fits[1])
            obj["first"] = "ghost" if order[0] == 1 else "run"
        sys.stderr.flush()
        sys.stdout.write(json.dumps(obj, allow_nan=False) + "\n")
        sys.stdout.flush()
