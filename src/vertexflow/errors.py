"""Exceptions raised by vertexflow.  Every message names the problem and how to fix it."""


class VertexflowError(Exception):
    """Base class of every error vertexflow raises on purpose."""


class ParameterError(VertexflowError, ValueError):
    """A parameter is out of range, of the wrong type, or unknown."""


class MeshError(VertexflowError, ValueError):
    """A mesh fails one of the invariants checked by :meth:`Tissue.validate`."""


class SimulationError(VertexflowError, RuntimeError):
    """A run stopped on a numerical blow-up (NaN, inverted cell); the data written so far is kept.

    Attributes ``step`` and ``cell`` say when and where.
    """

    def __init__(self, message: str, step: int, cell: int):
        super().__init__(message)
        self.step = step
        self.cell = cell


class TrajectoryError(VertexflowError, OSError):
    """A trajectory file is missing, corrupt or not a vertexflow trajectory."""


class FrameIndexError(TrajectoryError, IndexError):
    """A frame index outside the frames a trajectory holds."""


class Interrupted(VertexflowError):
    """A run stopped by Ctrl-C while it wrote a trajectory.

    ``path`` is the file that keeps every step up to ``step`` (None if nothing was written
    yet), ``kind`` the protocol stored in it (None: a plain run), which says how to
    continue it.
    """

    def __init__(self, path: str | None, step: int | None, kind: str | None):
        where = (f"{path!r} keeps every step up to {step}" if path is not None
                 else "nothing was written")
        super().__init__(f"interrupted; {where}")
        self.path = path
        self.step = step
        self.kind = kind
