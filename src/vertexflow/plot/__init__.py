"""The pictures room (matplotlib, imported only when used): tissues, observable series,
movies.  Nothing here changes matplotlib's global state."""

from .movie import write_movie
from .series import plot_observables
from .tissue import COLORS, TissueDrawing, cell_values, draw_tissue, frame_title, plot_frame

__all__ = ["COLORS", "TissueDrawing", "cell_values", "draw_tissue", "frame_title", "plot_frame",
           "plot_observables", "write_movie"]
