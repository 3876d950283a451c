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

import os

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array


def _faster_ir_inlining() -> bool:
    """Make numba's IR-level inlining copy a callee's blocks once, in one ``deepcopy``.

    numba's ``InlineWorker.inline_ir`` deep-copies the callee IR block by block; every block
    refers to the function's one ``Scope`` (all its variables), so each block copy copies the
    whole scope again: the cost grows with blocks × variables, and the kernels (whose RK4
    stages and model functions are inlined at IR level) spent two thirds of their compile time
    in it (57 of 90 s for a two-state model). Copying the blocks together, with one memo,
    gives the same IR (one scope, shared as in the original) in a fraction of the time. It
    also makes a second copy of every callee, "an unmutated copy of the callee_ir to return",
    that both of numba's callers discard; that copy is left out (sbg_mesh's kernel: 37.0 s to
    34.6 s of compile time, the same numbers).

    The method's source is patched at those two statements only when it reads exactly as in
    the numba version it was written against (0.68); otherwise nothing changes (compiles
    are just slower). Returns whether the patch is in place. The compiled code is the same
    either way (the kernel tests run with it). ``GEARSWEEP_FAST_INLINE=0`` leaves numba as it
    is (benchmarks/bench_size.py measures both).
    """
    import inspect
    import textwrap

    from numba.core import inline_closurecall as ic

    if getattr(ic.InlineWorker.inline_ir, "_gearsweep_patched", False):
        return True
    if os.environ.get("GEARSWEEP_FAST_INLINE", "1") == "0":  # the switch to measure without it
        return False
    old = (
        "        kernel_copy.blocks = {}\n"
        "        for block_label, block in the_ir.blocks.items():\n"
        "            new_block = copy.deepcopy(the_ir.blocks[block_label])\n"
        "            kernel_copy.blocks[block_label] = new_block\n"
    )
    new = "        kernel_copy.blocks = copy.deepcopy(the_ir.blocks)\n"
    # the second copy, "an unmutated copy of the callee_ir to return", is discarded by both of
    # numba's callers (untyped_passes.InlineInlinables, typed_passes.InlineOverloads)
    unused = "    callee_ir_original = copy_ir(callee_ir)\n"
    try:
        source = textwrap.dedent(inspect.getsource(ic.InlineWorker.inline_ir))
    except (OSError, TypeError):  # pragma: no cover - no source available
        return False
    if source.count(old) != 1 or source.count(unused) != 1:
        return False
    source = source.replace(old, new).replace(unused, "    callee_ir_original = None\n")
    namespace: dict = {}
    code = compile(source, ic.__file__, "exec")
    exec(code, ic.__dict__, namespace)  # noqa: S102 - numba's own source, two statements changed
    patched = namespace["inline_ir"]
    patched._gearsweep_patched = True
    ic.InlineWorker.inline_ir = patched
    return True


FASTER_INLINING = _faster_ir_inlining()

#: numba's ``Cache.load_overload`` as written in the version the patch below was made for
_CACHE_LOAD_SOURCE = '''\
def load_overload(self, sig, target_context):
    """
    Load and recreate the cached object for the given signature,
    using the *target_context*.
    """
    # Refresh the context to ensure it is initialized
    target_context.refresh()
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)
    # None returned if the `with` block swallows an exception
'''


def _cache_loads_without_refresh() -> bool:
    """Load cached kernels without numba's ``target_context.refresh()`` first.

    Before every load from the on-disk cache numba refreshes the target context: it imports
    all of its lowering registries (arrays, linear algebra with scipy.linalg, random,
    typed containers, ...) and initializes its runtime. A cached function needs only the
    runtime (NRT: its allocation functions must be linked); the registries are needed to
    compile, and every compile refreshes the context itself (``CompilerBase.__init__``), as
    does a lowering lookup that misses. Measured: the refresh took 0.36-0.64 s of a run's
    1.0-1.2 s start-up (benchmarks/README.md, "Start-up").

    Patched only when numba's method reads exactly as :data:`_CACHE_LOAD_SOURCE`; otherwise
    numba is left as it is. ``GEARSWEEP_LAZY_REFRESH=0`` leaves it too. Returns whether the
    patch is in place. The loaded code is the same either way.
    """
    import inspect
    import textwrap

    from numba.core import caching
    from numba.core.runtime import rtsys

    if getattr(caching.Cache.load_overload, "_gearsweep_patched", False):
        return True
    if os.environ.get("GEARSWEEP_LAZY_REFRESH", "1") == "0":
        return False
    try:
        source = textwrap.dedent(inspect.getsource(caching.Cache.load_overload))
    except (OSError, TypeError):  # pragma: no cover - no source available
        return False
    if source != _CACHE_LOAD_SOURCE:
        return False

    def load_overload(self, sig, target_context):
        rtsys.initialize(target_context)  # what the loaded code calls (idempotent)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)

    load_overload._gearsweep_patched = True
    caching.Cache.load_overload = load_overload
    return True


LAZY_REFRESH = _cache_loads_without_refresh()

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
