"""The analysis room: one module per analysis, and the table of recorded observables.

:mod:`.hexatic` (Psi_j, psi6), :mod:`.coordination` (vertex clusters, Z), :mod:`.g6`
(g6(r)), :mod:`.t1_rate` (k_T1), :mod:`.elongation` (q), :mod:`.cell_shape` (L_min, edges per
cell, theta_M of small systems), :mod:`.nematic` (the coarse-grained nematic field and its
topological defects), :mod:`.defects` (defect-centred maps of stress, flow and T1 rate),
:mod:`.observables` (what a run records).
"""

from .cell_shape import cell_corners, edges_per_cell, min_cell_angle, min_edge_length
from .coordination import Clusters, coordination, vertex_clusters, vertex_coordination
from .defects import analyze_defects, cell_velocities
from .elongation import mean_elongation
from .g6 import G6, g6
from .hexatic import cell_hexatic, psi6
from .nematic import find_defects, nematic_field
from .observables import OBSERVABLES, Observable, Observables, State, measure, register, unregister
from .t1_rate import T1RateCounter

__all__ = ["cell_hexatic", "psi6", "g6", "G6", "coordination", "vertex_clusters", "Clusters",
           "vertex_coordination", "mean_elongation", "T1RateCounter", "OBSERVABLES",
           "Observable", "Observables", "State", "measure", "register", "unregister",
           "min_edge_length", "cell_corners", "edges_per_cell", "min_cell_angle",
           "nematic_field", "find_defects", "analyze_defects", "cell_velocities"]
