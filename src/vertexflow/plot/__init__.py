"""The pictures room (matplotlib, imported only when used): tissues, observable series,
movies, small-system ramps beside the theory, sweeps, topological defects.  Nothing here
changes matplotlib's global state."""

from .defects import draw_defects, plot_defect_detection, plot_defect_maps
from .movie import write_movie
from .series import plot_observables
from .sweeps import plot_curves, plot_phase_diagram
from .theory import plot_ramp_files, plot_shape_ramps, theory_curves
from .tissue import COLORS, TissueDrawing, cell_values, draw_tissue, frame_title, plot_frame

__all__ = ["COLORS", "TissueDrawing", "cell_values", "draw_defects", "draw_tissue", "frame_title",
           "plot_curves", "plot_defect_detection", "plot_defect_maps", "plot_frame",
           "plot_observables", "plot_phase_diagram", "plot_ramp_files", "plot_shape_ramps",
           "theory_curves", "write_movie"]
