"""The numba decorators and stack work arrays for kernel code.

``kernel_function`` compiles with the on-disk cache and without numba's reference counting
(NRT). Functions compiled this way must not allocate (no ``np.empty`` inside): they receive
every buffer from their caller. Why: numba inserts an atomic incref/decref call per array
argument in functions whose control flow its refcount pruning cannot see through (a branch on
a switching sign was enough); on the backlash right-hand side that made one evaluation cost
73 ns instead of 7 ns. Without NRT there is nothing to prune. Allocating entry points use plain
``numba.njit(cache=True)`` and call these. ``kernel_inline`` also inlines the function into
its caller at numba's IR level (model functions and the RK4 stage), so LLVM sees one function.
"""

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

kernel_function = njit(cache=True, _nrt=False)
kernel_inline = njit(cache=True, _nrt=False, inline="always")


# --- stack-allocated work arrays -------------------------------------------------------------


def _stack_array_codegen(context, builder, signature, args):
    arrty = signature.return_type
    # the sizes are compile-time constants (literal ints), so the alloca can sit in the entry
    # block with a constant size
    sizes = [t.literal_value for t in signature.args]
    dims = [context.get_constant(types.intp, v) for v in sizes]
    data = cgutils.alloca_once(
        builder,
        context.get_value_type(types.float64),
        size=context.get_constant(types.intp, int(np.prod(sizes))),
    )
    ary = make_array(arrty)(context, builder)
    itemsize = context.get_constant(types.intp, 8)
    strides, acc = [], itemsize
    for d in reversed(dims):
        strides.insert(0, acc)
        acc = builder.mul(acc, d)
    populate_array(
        ary,
        data=data,
        shape=cgutils.pack_array(builder, dims),
        strides=cgutils.pack_array(builder, strides),
        itemsize=itemsize,
        meminfo=None,
    )
    return ary._getvalue()


@intrinsic(prefer_literal=True)
def stack_array_1d(typingctx, n):
    """(n,) float64 work array in the stack frame of the calling kernel function; ``n`` must be a
    compile-time constant (a module-level int such as DIM).

    Distinct stack allocations cannot alias each other or any argument, so LLVM may forward
    stores to loads and keep small arrays in registers; no heap allocation, no reference
    counting. Only for arrays that do not outlive the function that creates them.
    """
    if not all(isinstance(t, types.IntegerLiteral) for t in (n,)):
        return None
    return types.Array(types.float64, 1, "C")(n), _stack_array_codegen


@intrinsic(prefer_literal=True)
def stack_array_2d(typingctx, n, m):
    """(n, m) float64 work array on the stack (see :func:`stack_array_1d`)."""
    if not all(
        isinstance(t, types.IntegerLiteral)
        for t in (
            n,
            m,
        )
    ):
        return None
    return types.Array(types.float64, 2, "C")(n, m), _stack_array_codegen


@intrinsic(prefer_literal=True)
def stack_array_3d(typingctx, n, m, q):
    """(n, m, q) float64 work array on the stack (see :func:`stack_array_1d`)."""
    if not all(
        isinstance(t, types.IntegerLiteral)
        for t in (
            n,
            m,
            q,
        )
    ):
        return None
    return types.Array(types.float64, 3, "C")(n, m, q), _stack_array_codegen
