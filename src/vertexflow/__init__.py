"""vertexflow: fast simulation and analysis of active vertex models of epithelial tissue.

Implements Lin, Merkel & Rupprecht, "Tissue fluidization by cell-shape-controlled active
stresses": a periodic 2D vertex model in which every cell exerts the active stress
``-beta Q`` along its own shape tensor Q (docs/model.md).

The package is one room per concept, imports pointing down only::

    defaults, errors, validation   the paper's parameters, error classes, input checks
    _kernels/   every numba kernel (box maths, geometry, forces, stress, T1, time step, analyses)
    mesh/       Box, Tissue (building, storing, validating), Geometry, the polygon unwrapper
    tissues/    initial tissues and the registry of --init names
    physics/    the model, forces, stresses, T1 rules
    analysis/   one module per analysis, and the table of recorded observables
    dynamics/   the run loop with writers and updaters, stress-free preparation, protocols
    rheology    step shear and shear ramp
    theory      the paper's single-cell and mean-field theory (closed forms)
    io/         trajectory files, exports (ParaView)
    plot/       pictures, observable series, movies
    config, runner   run parameters; runs from parameters to files
    cli/        the command line, one module per command group

``vertexflow.plot``, ``vertexflow.io`` (h5py), the runner (which writes files) and their
functions, and ``__version__`` (package metadata) are imported on first use, so ``import
vertexflow`` loads neither matplotlib, meshio nor h5py.
"""

from importlib import import_module

from .analysis import (OBSERVABLES, Observable, T1RateCounter, cell_hexatic, coordination, g6,
                       psi6, vertex_clusters)
from .config import RunConfig
from . import theory
from .dynamics import ActivityRamp, Periodic, ShapeRamp, Simulation, prepare_stress_free, shape_ramp
from .errors import MeshError, ParameterError, SimulationError, TrajectoryError, VertexflowError
from .mesh import (SHAPE_TENSORS, Box, Tissue, cell_areas, cell_centres, cell_perimeters,
                   compute_geometry, elongation, shape_tensors)
from .physics import VertexModel, cell_stress, forces_from_cell_stress, t1_flip, tissue_stress
from .tissues import (four_cell_cluster, four_cell_periodic, from_arrays, hexagonal, perturb,
                      rhombile, single_cell, voronoi)
from .dynamics import background as _background

# the first import after an installation or an edit of the kernels: compile the kernels of
# the forces and the records in another process while this one compiles the time step
_background.start_precompiling()

#: Names imported on first use: name -> module (heavy optional parts).
_LAZY = {
    "plot": "vertexflow.plot", "draw_tissue": "vertexflow.plot", "plot_frame": "vertexflow.plot",
    "plot_observables": "vertexflow.plot", "write_movie": "vertexflow.plot",
    "export_trajectory": "vertexflow.io.export",
    "io": "vertexflow.io", "Trajectory": "vertexflow.io", "TrajectoryWriter": "vertexflow.io",
    "open_trajectory": "vertexflow.io", "start_run": "vertexflow.runner",
    "resume_run": "vertexflow.runner", "__version__": "vertexflow._version",
}


def __getattr__(name):
    if name in _LAZY:
        module = import_module(_LAZY[name])
        value = module if module.__name__.endswith("." + name) else getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'vertexflow' has no attribute {name!r}")


__all__ = [
    "Box", "Tissue", "VertexModel", "Simulation", "RunConfig", "Periodic", "ActivityRamp",
    "hexagonal", "voronoi", "single_cell", "rhombile", "from_arrays", "perturb",
    "four_cell_cluster", "four_cell_periodic", "shape_ramp", "ShapeRamp", "theory",
    "cell_areas", "cell_perimeters", "cell_centres", "shape_tensors", "elongation",
    "compute_geometry", "SHAPE_TENSORS", "forces_from_cell_stress", "cell_stress",
    "tissue_stress", "psi6", "cell_hexatic", "coordination", "vertex_clusters", "g6",
    "T1RateCounter", "OBSERVABLES", "Observable", "t1_flip", "prepare_stress_free",
    "VertexflowError", "ParameterError", "MeshError", "SimulationError", "TrajectoryError",
    *_LAZY,
]
