"""The numba decorator for kernel code.

``kernel_function`` compiles with the on-disk cache and without numba's reference counting
(NRT). Functions compiled this way must not allocate (no ``np.empty`` inside): they receive
every buffer from their caller. Why: numba inserts an atomic incref/decref call per array
argument in functions whose control flow its refcount pruning cannot see through (a branch on
a switching sign was enough); on the backlash right-hand side that made one evaluation cost
73 ns instead of 7 ns. Without NRT there is nothing to prune. Allocating entry points use plain
``numba.njit(cache=True)`` and call these.
"""

from numba import njit

kernel_function = njit(cache=True, _nrt=False)
kernel_inline = njit(cache=True, _nrt=False, inline="always")
