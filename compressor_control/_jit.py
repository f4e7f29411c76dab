"""The numba options of the package's compiled code, in one place.

* ``LAW``: a law compiled once and cached, without the GIL. numpy's error model: a division
  by zero gives inf or nan (which the callers check), not a test and an exception path at
  every division.
* ``INLINE``: a law that reads arrays, inlined into its compiled callers by numba (IR
  inlining). numba links separately compiled functions by pointer, so without it every call
  passes its arguments — named tuples of arrays, flattened — through the stack.
* ``KERNEL`` (``KERNEL_INLINE`` for the kernel's helpers, inlined): the simulator's stepping
  functions, compiled without numba's reference counting (``_nrt=False``). They allocate
  nothing; with reference counting, every array reached through a named tuple inside a
  branch costs two atomic operations per evaluation, which numba's pruning does not remove
  (numba#2345, numba#2350): the kernel ran 20-60 times slower (``docs/performance.md``).
  ``_nrt`` is a long-standing but private numba option: where a numba version no longer
  offers it, the kernel compiles with reference counting (correct, slower).

numba caches compiled code per source file: after editing a law, clear the ``__pycache__``
folders of the package, or a kernel compiled with the old law may be loaded.
"""

from numba.core import cpu

LAW = {"cache": True, "nogil": True, "error_model": "numpy"}
INLINE = {**LAW, "inline": "always"}
KERNEL = dict(LAW)
if "_nrt" in dir(cpu.CPUTargetOptions):
    KERNEL["_nrt"] = False
KERNEL_INLINE = {**KERNEL, "inline": "always"}
