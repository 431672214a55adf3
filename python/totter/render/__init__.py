"""Pictures and videos of runs, drawn from the engine's state arrays as the game draws them.

``draw_frame(bodies)`` draws one (12, 6) bodies array (parts in ``totter.game.PARTS``
order) as a Pillow image: the 12 body parts as rotated boxes of their real sizes, the
track, the hurdle at 50 m, the start and finish lines and the distance text, with the
camera following the torso. ``render_frames(trace)`` draws a trace and ``render_race``
two on one track (the second faded, a ghost) with a card of their finish times;
``save_gif`` writes a GIF with Pillow and ``save_mp4`` an MP4 with imageio-ffmpeg
(optional, imported lazily). ``iter_frames`` and ``iter_race`` draw the same frames one at
a time, so a writer streams them; ``video_memory_bytes`` estimates a video's peak memory.
"""

from totter.render.draw import (
    draw_frame,
    frame_indices,
    iter_frames,
    iter_race,
    race_frames,
    render_frames,
    render_race,
    save_gif,
    save_mp4,
    save_video,
    video_memory_bytes,
)

__all__ = [
    "draw_frame",
    "frame_indices",
    "iter_frames",
    "iter_race",
    "race_frames",
    "render_frames",
    "render_race",
    "save_gif",
    "save_mp4",
    "save_video",
    "video_memory_bytes",
]
