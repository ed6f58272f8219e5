"""The pictures room (matplotlib, imported only when used): tissues, observable series,
movies, small-system ramps beside the theory.  Nothing here changes matplotlib's global state."""

from .movie import write_movie
from .series import plot_observables
from .sweeps import plot_curves, plot_phase_diagram
from .theory import plot_ramp_files, plot_shape_ramps, theory_curves
from .tissue import COLORS, TissueDrawing, cell_values, draw_tissue, frame_title, plot_frame

__all__ = ["COLORS", "TissueDrawing", "cell_values", "draw_tissue", "frame_title", "plot_frame",
           "plot_curves", "plot_observables", "plot_phase_diagram", "plot_ramp_files",
           "plot_shape_ramps", "theory_curves", "write_movie"]
