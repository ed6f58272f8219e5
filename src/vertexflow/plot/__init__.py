"""The pictures room (matplotlib, imported only when used): tissues, observable series,
movies, small-system ramps beside the theory, topological defects.  Nothing here changes matplotlib's global state."""

from .defects import draw_defects, plot_defect_detection, plot_defect_maps
from .movie import write_movie
from .series import plot_observables
from .theory import plot_shape_ramps, theory_curves
from .tissue import COLORS, TissueDrawing, cell_values, draw_tissue, frame_title, plot_frame

__all__ = ["draw_defects", "plot_defect_detection", "plot_defect_maps", "COLORS", "TissueDrawing", "cell_values", "draw_tissue", "frame_title", "plot_frame",
           "plot_observables", "plot_shape_ramps", "theory_curves", "write_movie"]
