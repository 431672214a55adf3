"""Pictures and videos of runs, drawn as the game shows them.

A :class:`Film` is a game state by state with what the game showed (its score, camera,
hurdle and keys): ``play_film`` records one on the engine, ``film_from_trace`` derives
one from a bare trace. ``render_run`` draws a film as a :class:`Clip` at game speed (30
updates a second whatever the stride), its end stamped and held; ``render_race`` draws two
on one track (the second faded, a ghost), each stopping at its own end, and a card of
their times. ``stream_run`` and ``stream_race`` give the same videos as a :class:`Reel`,
each frame drawn as the writer takes it, so a video is written without keeping its frames
(``video_memory_bytes`` estimates its peak memory); ``iter_frames`` is a bare trace's
frames one at a time. ``draw_frame`` draws one state. ``save_gif`` writes a GIF with
Pillow and ``save_mp4`` an MP4 with imageio-ffmpeg (optional, imported lazily). What is
drawn, and how, is ``totter.render.look``, shared with the web pages.
"""

from totter.render.draw import (
    draw_film,
    draw_frame,
    draw_race,
    iter_frames,
    race_frames,
    race_line,
    render_frames,
    render_race,
    render_run,
    stream_race,
    stream_run,
)
from totter.render.film import Film, film_from_trace, play_film
from totter.render.video import (
    Clip,
    Reel,
    frame_indices,
    gif_delays,
    save_gif,
    save_mp4,
    save_video,
    video_memory_bytes,
)

__all__ = [
    "Clip",
    "Film",
    "Reel",
    "draw_film",
    "draw_frame",
    "draw_race",
    "film_from_trace",
    "frame_indices",
    "gif_delays",
    "iter_frames",
    "play_film",
    "race_frames",
    "race_line",
    "render_frames",
    "render_race",
    "render_run",
    "save_gif",
    "save_mp4",
    "save_video",
    "stream_race",
    "stream_run",
    "video_memory_bytes",
]
