"""The storage room: trajectory files (HDF5) and exports for ParaView.

:mod:`.trajectory` is imported with the package; :mod:`.export` (meshio) only when used.
"""

from .trajectory import Trajectory, TrajectoryWriter, open_trajectory, refuse_existing

__all__ = ["Trajectory", "TrajectoryWriter", "open_trajectory", "refuse_existing"]
