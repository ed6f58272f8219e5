"""The storage room: trajectory files (HDF5) and exports for ParaView.

:mod:`.trajectory` is imported with the package; :mod:`.export` (meshio) only when used.
"""

from .files import check_output
from .trajectory import Trajectory, TrajectoryWriter, open_trajectory

__all__ = ["Trajectory", "TrajectoryWriter", "check_output", "open_trajectory"]
