"""Memory access helpers of the hot kernels: row-length guards and a software prefetch.

:func:`require_columns` checks the number of columns of a 2-D array at the top of a
kernel.  numba indexes ``a[i, j]`` as ``i * a.shape[1] + j`` with the row length loaded
from the array at run time, an integer multiplication per access; past the check LLVM
knows the row length and indexes by shifts and addressing modes instead, which takes 11-40 %
off the cell pass, the stress coefficients and the force pass (about 58 instructions an edge
in the force pass, 70 without the guard).  The edge pass and the Euler loop, which got
slower with one, have none.

:func:`prefetch` asks the processor to bring the cache line of ``array[i]`` (of
``array[i, 0]`` for a 2-D array) into its caches, without waiting for it and without any
effect on the results: LLVM's ``llvm.prefetch`` intrinsic, which targets without such an
instruction drop.  The edge pass stores to the twin of every edge and the T1 trials gather
their inputs from it, which lies in another cell's stretch of the half-edge arrays, and the
edge pass reads the target vertex; in a tissue too large for the caches each such access
waits for memory, and asking for it some edges ahead lets those waits overlap
(:data:`PREFETCH_MIN_EDGES`).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from . import inner_kernel

#: How many short edges ahead the trial gathers prefetch (the 64 edges of the fifth
#: session's scan over all edges: a sixth of them are short in the rhombile and fluid
#: regimes).
TRIAL_PREFETCH_DISTANCE = 12

#: How many edges ahead the edge pass prefetches the twin's entries and the target vertex
#: (its stores to the twin and its gather of the target are the passes' far accesses).
EDGE_PREFETCH_DISTANCE = 32

#: The edge pass prefetches in meshes of at least this many edges (about 3 * 10^4 cells):
#: the one-thread step at 10^5 cells ran 1-5 % faster with it, at 10^4 cells 6 % slower.
EDGE_PREFETCH_MIN_EDGES = 100_000

#: Meshes of fewer edges (3 * 10^4: about 10^4 cells) fit the caches the trials read from:
#: prefetching gains nothing there and costs 8 % of the trials at 1000 cells; at 10^5
#: cells it saves 10-20 % of them (measured on a 2.6 GHz Xeon with 4 MB of L2 per core).
PREFETCH_MIN_EDGES = 30_000

#: Tissues of at least this many cells (3 * 10^4, as for the edge pass's prefetches), whose
#: arrays do not fit the caches, compute the stress coefficients of every cell in the cell
#: pass of the one-thread step that runs of the lengthening and energy rules switch to
#: (``advance_vectorized``), one pass less over the cells
#: (:func:`~vertexflow._kernels.geometry.edge_geometry_loads_kernel`): the one-thread solid
#: step at 10^5 cells 3-5 % faster (no change measurable where the T1 trials dominate); at
#: 10^4 cells it gained nothing (1.00-1.02 against the separate pass), and at 1000 cells,
#: where that pass costs about 1 µs, it cost 3-4 %.
CELL_LOADS_MIN_CELLS = 30_000


@inner_kernel
def require_columns(array, n):
    """Raise ``ValueError`` unless the 2-D ``array`` has ``n`` columns (the module's
    docstring says why the hot kernels call it first)."""
    if array.shape[1] != n:
        raise ValueError("a kernel array has the wrong number of columns")


@intrinsic
def prefetch(typingctx, array, i):
    """Prefetch the cache line of ``array[i]`` (``array[i, 0]`` if 2-D) for reading."""
    if not isinstance(array, types.Array) or array.ndim > 2 or not isinstance(i, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        array_type, index_type = signature.args
        data = context.make_array(array_type)(context, builder, args[0])
        index = context.cast(builder, args[1], index_type, types.intp)
        indices = [index] + [context.get_constant(types.intp, 0)] * (array_type.ndim - 1)
        pointer = cgutils.get_item_pointer(context, builder, array_type, data, indices,
                                           wraparound=False)
        byte_pointer = ir.PointerType(ir.IntType(8))
        i32 = ir.IntType(32)
        function = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [byte_pointer, i32, i32, i32]),
            "llvm.prefetch.p0")
        # read (0), keep in all cache levels (3), data cache (1)
        builder.call(function, [builder.bitcast(pointer, byte_pointer), ir.Constant(i32, 0),
                                ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return types.void(array, i), codegen
