"""Export the frames of a trajectory as polygon meshes for ParaView (through meshio).

:func:`export_trajectory` writes every selected frame of a trajectory file as a 2D
polygon mesh with per-cell data, in one of two formats that ParaView opens directly:

``format="vtk"``
    One VTK unstructured grid ``{out}_{index:05d}.vtu`` per frame (``index`` is the
    frame's index in the trajectory) and a ParaView collection ``{out}.pvd`` listing
    them with their times: open the ``.pvd`` to get a time series.
``format="xdmf"``
    One XDMF time series ``{out}.xdmf`` with its heavy data in ``{out}.h5``.

Layout of every frame (the same in both formats)
------------------------------------------------
Points
    Every cell gets its own copy of its vertices, unwrapped across the periodic boundary
    by :func:`vertexflow.mesh.cell_polygons` (placed around the cell's vertex mean, which
    lies in the box; the vertices follow one another by minimum-image steps), so that
    cells crossing the boundary stay whole instead of becoming long slivers.  Points are stored cell after cell in cell order: cell ``c``
    owns the points ``offsets[c]:offsets[c + 1]`` with ``offsets = [0, *cumsum(sides)]``,
    counterclockwise.  Points are 3D with ``z = 0`` (ParaView wants 3D points).
    Point data ``vertex_id`` is the tissue vertex each point copies.
Cells
    ``vtk``: meshio cell blocks of type ``"polygon"`` (VTK_POLYGON), one block per side
    count in increasing order (meshio needs one size per block); within a block cells
    keep their index order.  meshio 5.3.5 reads such a file back into exactly these
    blocks.
    ``xdmf``: meshio 5.3.5 has no polygon type for XDMF (neither writing nor reading,
    single or ``Mixed`` topology), so every cell is cut into ``sides - 2`` triangles
    (fan for convex cells, ear clipping for the others; the triangles tile the cell
    exactly, on the cell's own points), all in one ``"triangle"`` block, cell after cell
    in cell order.  Every triangle carries the data of its cell; group by ``cell_id``
    (e.g. ParaView's Threshold) to get whole cells.  Use ``format="vtk"`` for true
    polygons.
Cell data (one value per meshio cell, i.e. per polygon or per triangle)
    ``cell_id`` (int64) the cell's index in the tissue, to map data back;
    ``sides`` (int64) its number of sides;
    ``area`` (units A0) and ``perimeter`` (units sqrt(A0));
    ``q`` the elongation ``sqrt(2 tr Q^2)`` of the model's shape tensor (dimensionless);
    ``Q`` that shape tensor and ``stress`` the cell's Batchelor stress
    (:meth:`VertexModel.cell_stress`, active part included, units K_A A0, positive in
    tension), both as 9 components, the row-major 3x3 tensor
    ``[xx, xy, 0, yx, yy, 0, 0, 0, 0]``: ParaView treats 9-component arrays as tensors
    (Tensor Glyph, eigenvalues, ``Q_XX``-style component names) and the layout needs no
    convention for the order of symmetric components.
Time
    ``vtk``: the ``timestep`` of every file in the ``.pvd``, and field data
    ``TimeValue`` (float64, the name ParaView uses for a file's time) and ``step``
    (int64) in every ``.vtu`` (meshio 5.3.5 does not write field data to VTU, so it is
    added to the XML afterwards; meshio reads it back).
    ``xdmf``: the ``Time`` of every grid of the temporal collection.

Times are in units of gamma/(K_A A0), lengths sqrt(A0), stresses K_A A0.

Reading an XDMF export back with meshio: meshio's ``TimeSeriesReader`` assumes one mesh
for all steps, while here the mesh moves and changes with T1 flips; :func:`read_xdmf`
reads each step with its own mesh.
"""

from __future__ import annotations

import numbers
import os
import re
from pathlib import Path
from xml.etree import ElementTree as ET
from xml.sax.saxutils import quoteattr

import h5py
import meshio
import meshio.xdmf

from .._progress import progress_bar
from ..errors import ParameterError, TrajectoryError
from ..validation import require_integer
from .meshes import frame_mesh
from .trajectory import FORMAT as TRAJECTORY_FORMAT
from .trajectory import Trajectory, open_trajectory

#: Export formats and what they write.
FORMATS = {
    "vtk": "one .vtu file per frame and a ParaView .pvd collection",
    "xdmf": "one .xdmf time series with its .h5 data file",
}


# --------------------------------------------------------------------------- writers
def _add_vtu_field_data(path: Path, time: float, step: int) -> None:
    """Insert ``<FieldData>`` (``TimeValue``, ``step``) into a meshio-written ``.vtu``
    (meshio 5.3.5 drops field data when writing VTU)."""
    field = (
        "<FieldData>\n"
        f'<DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">'
        f"{float(time)!r}</DataArray>\n"
        f'<DataArray type="Int64" Name="step" NumberOfTuples="1" format="ascii">'
        f"{int(step)}</DataArray>\n"
        "</FieldData>\n"
    )
    text = path.read_bytes()
    at = re.search(rb"<UnstructuredGrid[^>]*>", text).end()
    path.write_bytes(text[:at] + b"\n" + field.encode() + text[at:].lstrip(b"\n"))


def write_pvd(path, entries) -> Path:
    """A ParaView collection ``path`` listing ``entries``, pairs ``(time, file)``
    (files are written relative to the ``.pvd``'s folder)."""
    path = Path(path)
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for time, file in entries:
        rel = os.path.relpath(Path(file), path.parent)
        lines.append(f'    <DataSet timestep="{float(time)!r}" group="" part="0" '
                     f"file={quoteattr(Path(rel).as_posix())}/>")
    lines += ["  </Collection>", "</VTKFile>", ""]
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


class _MovingMeshWriter(meshio.xdmf.TimeSeriesWriter):
    """meshio's XDMF time-series writer for a mesh that changes at every step.

    meshio 5.3.5 writes one mesh that all steps share (``xi:include``) and creates the
    ``.h5`` file in the working directory.  Here every step is a ``Uniform`` grid of
    the temporal collection with its own Geometry and Topology, and the ``.h5`` lies
    next to the ``.xdmf`` (the ``.xdmf`` names it relative to itself), its arrays
    compressed.
    """

    def __enter__(self):
        self.h5_filename = str(self.filename.with_suffix(".h5"))
        self.h5_file = h5py.File(self.h5_filename, "w")
        return self

    def numpy_to_xml_string(self, data):
        """Every array goes to the ``.h5`` compressed (gzip, which every HDF5 reader and
        ParaView decode): triangulated cells repeat much, so this sidecar is otherwise
        larger than the trajectory."""
        name = f"data{self.data_counter}"
        self.data_counter += 1
        self.h5_file.create_dataset(name, data=data, compression="gzip", compression_opts=4,
                                    shuffle=True)
        return os.path.basename(self.h5_filename) + ":/" + name

    def write_step(self, name: str, time: float, points, cells, point_data, cell_data):
        grid = ET.SubElement(self.collection, "Grid", Name=name, GridType="Uniform")
        ET.SubElement(grid, "Time", Value=repr(float(time)))
        self.points(grid, points)
        self.cells(cells, grid)
        self.point_data(point_data, grid)
        self.cell_data(cell_data, grid)


def read_xdmf(path) -> list:
    """Read an XDMF export back with meshio: a list of ``(time, meshio.Mesh)``, each step
    with its own mesh (meshio's ``TimeSeriesReader`` alone reads the first mesh only)."""
    out = []
    with meshio.xdmf.TimeSeriesReader(os.fspath(path)) as reader:
        for k in range(reader.num_steps):
            reader.mesh_grid = reader.collection[k]
            points, cells = reader.read_points_cells()
            time, point_data, cell_data = reader.read_data(k)
            out.append((time, meshio.Mesh(points, cells, point_data=point_data,
                                          cell_data=cell_data)))
    return out


# --------------------------------------------------------------------------- entry point
def _select_frames(n_frames: int, frames, stride, source: str) -> list[int]:
    stride = require_integer("stride", stride, 1)
    if frames is None:
        chosen = list(range(n_frames))
    else:
        if isinstance(frames, numbers.Integral) and not isinstance(frames, bool):
            frames = [frames]
        try:
            frames = list(frames)
        except TypeError:
            raise ParameterError(
                f"frames = {frames!r}; expected a list of frame indices (or None for all)"
            ) from None
        chosen = []
        for i in frames:
            if isinstance(i, bool) or not isinstance(i, numbers.Integral):
                raise ParameterError(
                    f"frames contains {i!r}; frame indices are integers 0..{n_frames - 1} "
                    "(negative ones count from the end)"
                )
            if not -n_frames <= i < n_frames:
                raise ParameterError(
                    f"frame {int(i)} out of range: {source} has {n_frames} frames; valid "
                    f"indices are 0..{n_frames - 1} (or -{n_frames}..-1 from the end)"
                )
            chosen.append(int(i) % n_frames)
        if len(set(chosen)) != len(chosen):
            twice = sorted({i for i in chosen if chosen.count(i) > 1})
            raise ParameterError(
                f"frames lists frame(s) {twice} twice (negative indices count from the end); "
                "give each frame once"
            )
        chosen.sort()
        if not chosen:
            raise ParameterError("frames = []; give at least one frame index (or None for all)")
    return chosen[::stride]


def _output_prefix(out, format: str) -> Path:
    out = Path(out)
    strip = {"vtk": (".pvd", ".vtu"), "xdmf": (".xdmf", ".xmf")}[format]
    if out.suffix.lower() in strip:
        out = out.with_suffix("")
    if out.is_dir() or out.name in ("", ".", ".."):
        raise ParameterError(
            f"out = {str(out)!r} is a folder; give a path prefix inside it, e.g. "
            f"{str(out / 'run')!r}"
        )
    parent = out.parent
    if not parent.is_dir():
        raise ParameterError(
            f"the folder {str(parent)!r} of out = {str(out)!r} does not exist; create it first "
            f"(mkdir -p {str(parent)!r}) or choose another out"
        )
    return out


def _may_be_trajectory(path: Path) -> bool:
    """Whether the existing HDF5 file ``path`` is (or, unreadable, might be) a trajectory."""
    try:
        with h5py.File(path, "r") as f:
            return f.attrs.get("format") == TRAJECTORY_FORMAT
    except OSError:  # locked by a running simulation, or not HDF5: do not touch it
        return True


def export_trajectory(path, out, format: str = "vtk", stride: int = 1, frames=None,
                      progress: bool = False) -> list[Path]:
    """Write frames of a trajectory as polygon meshes that ParaView opens directly.

    Parameters
    ----------
    path : str, os.PathLike or Trajectory
        The trajectory file (or an open :class:`Trajectory`, left open).
    out : str or os.PathLike
        Output path prefix, e.g. ``"results/run"``; its folder must exist.  A trailing
        ``.pvd`` (vtk) or ``.xdmf`` (xdmf) is dropped.
    format : {"vtk", "xdmf"}
        ``"vtk"``: ``{out}_{index:05d}.vtu`` per frame (``index`` = frame index in the
        trajectory) plus the collection ``{out}.pvd`` (open this one in ParaView);
        ``"xdmf"``: ``{out}.xdmf`` plus ``{out}.h5``.
    stride : int >= 1
        Export every ``stride``-th of the selected frames.
    frames : sequence of int or None
        Frame indices to export (negative ones count from the end; sorted, each at most
        once); ``None``: all frames.  ``stride`` applies to this selection.
    progress : bool
        Show a progress bar (tqdm).

    Returns
    -------
    list of pathlib.Path
        The files written: the ``.vtu`` files then the ``.pvd``, or the ``.xdmf`` and
        its ``.h5``.

    The layout (per-cell unwrapped polygons, ``cell_id``, ``sides``, ``area`` in A0,
    ``perimeter`` in sqrt(A0), ``q``, ``Q`` and ``stress`` (K_A A0) as 9-component 3x3
    tensors, times in gamma/(K_A A0)) is described in the module docstring.  Existing
    output files are replaced, except a vertexflow trajectory, which is never
    overwritten.

    Example
    -------
    >>> export_trajectory("run.h5", "paraview/run", format="vtk", stride=10)  # doctest: +SKIP
    """
    if format not in FORMATS:
        choices = "; ".join(f"{name!r} ({what})" for name, what in FORMATS.items())
        raise ParameterError(f"format = {format!r}; valid formats are {choices}")
    require_integer("stride", stride, 1)
    prefix = _output_prefix(out, format)

    own = not isinstance(path, Trajectory)
    traj = open_trajectory(path) if own else path
    try:
        n = traj.n_frames
        if n == 0:
            raise TrajectoryError(f"{traj.path!r} holds no frames yet; nothing to export")
        chosen = _select_frames(n, frames, stride, repr(traj.path))
        source = Path(traj.path).resolve()
        if format == "vtk":
            targets = [Path(f"{prefix}_{i:05d}.vtu") for i in chosen] + [Path(f"{prefix}.pvd")]
        else:
            targets = [Path(f"{prefix}.xdmf"), Path(f"{prefix}.h5")]
        for target in targets:
            if target.resolve() == source or (target.suffix == ".h5" and target.exists()
                                              and _may_be_trajectory(target)):
                raise ParameterError(
                    f"exporting to out = {str(out)!r} would overwrite {str(target)!r}, a "
                    "trajectory (or a file that cannot be checked); choose another out"
                )
        steps, times = traj.frame_steps, traj.frame_times
        bar = progress_bar(len(chosen), progress, desc=f"export {format}", unit="frame")
        if format == "vtk":
            entries = []
            for i, target in zip(chosen, targets):
                mesh = frame_mesh(traj.frame(i), traj.model_at(steps[i]))
                cells, cell_data = mesh.polygon_blocks()
                meshio.Mesh(mesh.points, cells, point_data={"vertex_id": mesh.vertex_id},
                            cell_data=cell_data).write(target, file_format="vtu")
                _add_vtu_field_data(target, times[i], steps[i])
                entries.append((times[i], target))
                bar.update(1)
            write_pvd(targets[-1], entries)
        else:
            with _MovingMeshWriter(targets[0]) as writer:
                for i in chosen:
                    mesh = frame_mesh(traj.frame(i), traj.model_at(steps[i]))
                    cells, cell_data = mesh.triangle_blocks()
                    writer.write_step(f"frame_{i:05d}", times[i], mesh.points, cells,
                                      {"vertex_id": mesh.vertex_id}, cell_data)
                    bar.update(1)
        bar.close()
    finally:
        if own:
            traj.close()
    return targets
