"""MP4 movies of trajectories, encoded by the ffmpeg that the imageio-ffmpeg wheel ships.

One matplotlib figure is drawn per frame (see :func:`vertexflow.plot.plot_frame`:
polygons unbroken across the periodic boundary, coloured, with step, time and beta in
the title) and its pixels are piped to ffmpeg (H.264, yuv420p).  The figure is a
:class:`matplotlib.figure.Figure` on its own Agg canvas: no backend is switched and
pyplot's global state is left alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._progress import progress_bar
from ..errors import ParameterError, VertexflowError
from ..io import open_trajectory
from ..validation import require_choice, require_integer, require_number
from .tissue import COLORS, TissueDrawing, cell_values, frame_title


#: Largest movie width and height in pixels.
MAX_SIZE = 4096
#: Accepted frame rates (frames per second).
MIN_FPS, MAX_FPS = 0.01, 1000.0
#: Containers ffmpeg writes H.264 into, by extension.
CONTAINERS = (".mp4", ".m4v", ".mov", ".mkv")


def write_movie(path, out, fps: float = 20.0, stride: int = 1, color: str = "q",
                bars: bool = False, size: int = 640, progress: bool = False) -> int:
    """Render every ``stride``-th frame of the trajectory ``path`` into the MP4 ``out``.

    ``size`` is the movie's width and height in pixels (even, as H.264 needs); the
    colour range is fixed over the whole movie (from the first and last frames) so that
    colours compare across frames.  Returns the number of frames written.
    """
    import imageio_ffmpeg
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fps = require_number("fps", fps, minimum=0, strict=True)
    if not MIN_FPS <= fps <= MAX_FPS:
        raise ParameterError(f"fps = {fps:g}; expected {MIN_FPS:g} to {MAX_FPS:g} frames per "
                             "second (what H.264 encoders accept)")
    stride = require_integer("stride", stride, 1)
    size = require_integer("size", size, 64, MAX_SIZE,
                           "H.264 encoders take frames up to 4096 pixels wide")
    require_choice("color", color, COLORS)
    size -= size % 2
    out = Path(out)
    if out.suffix.lower() not in CONTAINERS:
        raise ParameterError(f"-o {str(out)!r}: a movie needs one of the extensions "
                             f"{', '.join(CONTAINERS)} (e.g. run.mp4)")
    if not out.parent.exists():
        raise ParameterError(f"the folder {str(out.parent)!r} does not exist; create it first")
    with open_trajectory(path) as traj:
        indices = list(range(0, traj.n_frames, stride))
        if not indices:
            raise ParameterError(f"{str(path)!r} holds no frames to render")
        limits = {}
        if color not in ("none", "orientation"):
            ends = [cell_values(traj.frame(i), color, traj.model) for i in (0, traj.n_frames - 1)]
            limits = {"vmin": float(min(v.min() for v in ends)),
                      "vmax": float(max(v.max() for v in ends))}
        dpi = 100
        fig = Figure(figsize=(size / dpi, size / dpi), dpi=dpi)
        FigureCanvasAgg(fig)
        ax = fig.add_axes([0.02, 0.02, 0.80, 0.92])
        drawing = TissueDrawing(ax, color, traj.model, bars, **limits)
        writer = imageio_ffmpeg.write_frames(str(out), (size, size), fps=fps, quality=7,
                                             macro_block_size=2, ffmpeg_log_level="error")
        try:
            writer.send(None)
            # blitting: the static parts (colorbar, box outline) are drawn once; each frame
            # redraws only the artists that change on top of that background
            drawing.update(traj.frame(indices[0]), title=frame_title(traj, indices[0]))
            moving = drawing.moving_artists()
            for artist in moving:
                artist.set_animated(True)
            fig.canvas.draw()
            background = fig.canvas.copy_from_bbox(fig.bbox)
            bar = progress_bar(len(indices), progress, unit="frame", desc="movie")
            for i in indices:
                drawing.update(traj.frame(i), title=frame_title(traj, i))
                fig.canvas.restore_region(background)
                for artist in moving:
                    fig.draw_artist(artist)
                rgb = np.asarray(fig.canvas.buffer_rgba())[:, :, :3]
                writer.send(np.ascontiguousarray(rgb))
                bar.update(1)
            bar.close()
        except (OSError, RuntimeError) as exc:  # ffmpeg stopped (a full disk, a bad path)
            raise VertexflowError(f"ffmpeg could not write {str(out)!r} ({exc}); check the "
                                  "folder and its free space") from None
        finally:
            try:
                writer.close()
            except (OSError, RuntimeError):
                pass  # already reported
    return len(indices)
