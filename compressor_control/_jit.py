"""The numba options of the package's compiled code, in one place.

* ``LAW``: a law compiled once and cached, without the GIL. numpy's error model: a division
  by zero gives inf or nan (which the callers check), not a test and an exception path at
  every division.
* ``INLINE``: a law that reads arrays, inlined into its compiled callers by LLVM
  (``forceinline``: LLVM's ``alwaysinline``). numba links separately compiled functions by
  pointer, so without it every call passes its arguments — named tuples of arrays,
  flattened — through the stack. numba's own IR inlining (``inline="always"``) gives the
  same machine code but re-types every inlined body in each caller: it was most of the
  kernel's compile (114 s against 46 s, ``docs/performance.md``).
* ``KERNEL``: the simulator's entry point, compiled without numba's reference counting
  (``_nrt=False``). The kernel allocates nothing; with reference counting, every array
  reached through a named tuple inside a branch costs two atomic operations per evaluation,
  which numba's pruning does not remove (numba#2345, numba#2350): the kernel ran 20-60
  times slower. ``_nrt`` is a long-standing but private numba option: where a numba version
  no longer offers it, the kernel compiles with reference counting (correct, slower).
* ``KERNEL_STEP`` (``KERNEL_INLINE`` inlined): the kernel's helpers, called only from
  compiled code. They get no Python or C entry point: numba would build one per function,
  unboxing their arguments (the model alone is a named tuple of ~650 machine words), and
  those wrappers took as long to compile as the helpers themselves.

numba caches compiled code per source file and checks it against that file only: a kernel
cached before a law it inlines was edited (in another file) would load with the old law, and
an index naming a type that moved fails to load. The package's caches are therefore kept in a
folder named by a fingerprint of all its sources (:class:`PackageCacheLocator`, in front of
numba's own locators): any change of any source file compiles afresh, and folders of
earlier sources are removed when a new one is made.
"""

import functools
import hashlib
import os
import shutil
from pathlib import Path

from numba.core import caching, cpu

#: The package's folder: functions defined below it are cached by PackageCacheLocator.
PACKAGE_DIR = Path(__file__).resolve().parent
_PREFIX = "sources-"


#: What compiled code can reach: the layers it lives in and the modules below them (the
#: layers' import rule, docs/architecture.rst, keeps the rest of the package out of it).
COMPILED_LAYERS = ("components", "simulation")
BASE_MODULES = ("errors.py", "_checks.py", "_atomic.py", "_figures.py", "_jit.py", "_blas.py",
                "signals.py")


@functools.cache
def source_fingerprint() -> str:
    """12 hex digits of a SHA-1 over the Python files compiled code can reach (path and
    content): :data:`COMPILED_LAYERS` and :data:`BASE_MODULES`."""
    files = [PACKAGE_DIR / name for name in BASE_MODULES]
    files += [path for layer in COMPILED_LAYERS for path in (PACKAGE_DIR / layer).rglob("*.py")]
    digest = hashlib.sha1()
    for path in sorted(files):
        digest.update(path.relative_to(PACKAGE_DIR).as_posix().encode() + b"\0")
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


class PackageCacheLocator(caching._CacheLocator):
    """The cache locator numba would choose for a file of the package (its own folder, a
    ``NUMBA_CACHE_DIR`` or the user's cache folder), with a subfolder named by
    :func:`source_fingerprint`; other files are left to numba."""

    def __init__(self, inner):
        self._inner = inner
        self._cache_path = os.path.join(inner.get_cache_path(), _PREFIX + source_fingerprint())

    def get_cache_path(self):
        return self._cache_path

    def get_source_stamp(self):
        return self._inner.get_source_stamp()

    def get_disambiguator(self):
        return self._inner.get_disambiguator()

    @classmethod
    def from_function(cls, py_func, py_file):
        if PACKAGE_DIR not in Path(py_file).resolve().parents:
            return None
        for numba_locator in _NUMBA_LOCATORS:
            inner = numba_locator.from_function(py_func, py_file)
            if inner is None:
                continue
            locator = cls(inner)
            fresh = not os.path.isdir(locator.get_cache_path())
            try:
                locator.ensure_cache_path()
            except OSError:  # as numba's own: try the next place
                continue
            if fresh:
                _remove_earlier(inner.get_cache_path(), locator.get_cache_path())
            return locator
        return None


def _remove_earlier(parent, kept):
    """Remove the caches of earlier sources beside ``kept`` (best effort): their folders,
    and the files numba wrote there itself before this locator (``parent`` holds only this
    package's folder's caches: numba's own path for it)."""
    for path in Path(parent).iterdir():
        if path.is_dir() and path.name.startswith(_PREFIX) and str(path) != kept:
            shutil.rmtree(path, ignore_errors=True)
        elif path.suffix in (".nbi", ".nbc"):
            path.unlink(missing_ok=True)


_NUMBA_LOCATORS = tuple(c for c in caching.CacheImpl._locator_classes
                        if c is not PackageCacheLocator)
if PackageCacheLocator.__name__ not in {c.__name__ for c in caching.CacheImpl._locator_classes}:
    caching.CacheImpl._locator_classes.insert(0, PackageCacheLocator)

LAW = {"cache": True, "nogil": True, "error_model": "numpy"}
INLINE = {**LAW, "forceinline": True}
KERNEL = dict(LAW)
if "_nrt" in dir(cpu.CPUTargetOptions):
    KERNEL["_nrt"] = False
KERNEL_STEP = {**KERNEL, "no_cpython_wrapper": True, "no_cfunc_wrapper": True}
KERNEL_INLINE = {**KERNEL_STEP, "forceinline": True}
