"""vertexflow: fast simulation and analysis of active vertex models of epithelial tissue.

Implements Lin, Merkel & Rupprecht, "Tissue fluidization by cell-shape-controlled active
stresses": a periodic 2D vertex model in which every cell exerts the active stress
``-beta Q`` along its own shape tensor Q.
"""

from importlib.metadata import PackageNotFoundError, version as _version

from .box import Box
from .builders import from_arrays, hexagonal, perturb, rhombile, single_cell, voronoi
from .errors import MeshError, ParameterError, SimulationError, TrajectoryError, VertexflowError
from .geometry import (
    SHAPE_TENSORS,
    cell_areas,
    cell_centres,
    cell_perimeters,
    compute_geometry,
    elongation,
    shape_tensors,
)
from .config import RunConfig
from .forces import forces_from_cell_stress
from .mesh import Tissue
from .model import VertexModel
from .observables import T1RateCounter, cell_hexatic, coordination, g6, psi6, vertex_clusters
from .preparation import prepare_stress_free
from .runner import resume_run, start_run
from .simulation import Simulation
from .stress import cell_stress, tissue_stress
from .topology import t1_flip
from .trajectory import Trajectory, TrajectoryWriter, open_trajectory

try:
    __version__ = _version("vertexflow")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = [
    "Box", "Tissue", "VertexModel", "Simulation", "RunConfig",
    "hexagonal", "voronoi", "single_cell", "rhombile", "from_arrays", "perturb",
    "cell_areas", "cell_perimeters", "cell_centres", "shape_tensors", "elongation",
    "compute_geometry", "SHAPE_TENSORS", "forces_from_cell_stress", "cell_stress",
    "tissue_stress", "psi6", "cell_hexatic", "coordination", "vertex_clusters", "g6",
    "T1RateCounter", "t1_flip", "prepare_stress_free", "start_run", "resume_run",
    "Trajectory", "TrajectoryWriter", "open_trajectory",
    "VertexflowError", "ParameterError", "MeshError", "SimulationError", "TrajectoryError",
    "__version__",
]
