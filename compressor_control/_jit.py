"""The numba options of the package's compiled code, in one place.

* ``LAW``: a law compiled once and cached, without the GIL and without numba's reference
  counting (``_nrt=False``; the laws allocate nothing, their callers pass the arrays they
  fill). numpy's error model: a division by zero gives inf or nan (which the callers
  check), not a test and an exception path at every division. Reference counting made the
  kernel 20-60 times slower: every array reached through a named tuple inside a branch
  costs two atomic operations per evaluation, which numba's pruning does not remove
  (numba#2345, numba#2350). It is off in each law's own options, not only in the kernel's:
  numba compiles a callee once per argument types and otherwise gives it its first
  caller's setting, so a law the Python model called first (reference counted) was what
  the kernel then inlined (the kernel ran 2.5x slower when the map's laws were shared so).
  ``_nrt`` is a long-standing but private numba option: where a numba version no longer
  offers it, the laws compile with reference counting (correct, slower). No C entry point
  (``no_cfunc_wrapper``): nothing takes the laws' addresses.
* ``ALLOCATING``: ``LAW`` with reference counting, for the few compiled functions that
  allocate their own arrays (called from Python only).
* ``INLINE``: a law that reads arrays, inlined into its compiled callers by LLVM
  (``forceinline``: LLVM's ``alwaysinline``). numba links separately compiled functions by
  pointer, so without it every call passes its arguments — named tuples of arrays,
  flattened — through the stack. numba's own IR inlining (``inline="always"``) gives the
  same machine code but re-types every inlined body in each caller: it was most of the
  kernel's compile (114 s against 46 s, ``docs/performance.md``).
* ``KERNEL``: the simulator's entry point (``LAW``'s options).
* ``INNER`` (``INNER_INLINE`` inlined): functions called only from compiled code (the
  kernel's helpers, the parts of laws). They get no Python entry point: numba would build
  one per function, unboxing its arguments (the model alone is a named tuple of ~650
  machine words), and those wrappers took as long to compile as the functions themselves.
  (Called from Python, such a function crashes the interpreter: one a test or the Python
  model calls is a ``LAW`` or ``INLINE``.)

A call from compiled code to one of the package's inlined functions (``forceinline``) is
typed with its arguments' plain types (``int64``, not ``Literal[int](0)``;
:func:`_call_template_without_literals`): numba would compile the callee once more for each
constant argument a call site passes, and the kernel passes many (a line's first slot 0, a
search direction -1 or +1): 1.3 s of the first ``paper`` went to such copies. Inlined, the
machine code is the same: LLVM folds the constants after inlining. Functions called out of
line keep numba's specialisation on constants: nothing would fold them there.

numba caches compiled code per source file and checks it against that file only: a kernel
cached before a law it inlines was edited (in another file) would load with the old law, and
an index naming a type that moved fails to load. The package's caches are therefore kept in a
folder named by a fingerprint of all its sources (:class:`PackageCacheLocator`, in front of
numba's own locators): any change of any source file compiles afresh, and folders of
earlier sources are removed when a new one is made.
"""

import functools
import hashlib
import inspect
import os
import shutil
from pathlib import Path

from numba.core import caching, cpu, registry, types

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


def _call_template_without_literals(self, args, kws):
    """numba's ``get_call_template`` (the typing of a call from compiled code), with the
    arguments' literal types replaced by their plain types for the package's inlined
    functions."""
    if (self.targetoptions.get("forceinline")
            and getattr(self.py_func, "__module__", "").startswith(__package__ + ".")):
        args = tuple(types.unliteral(a) for a in args)
        kws = {name: types.unliteral(a) for name, a in kws.items()}
    return _NUMBA_CALL_TEMPLATE(self, args, kws)


_NUMBA_CALL_TEMPLATE = getattr(registry.CPUDispatcher.get_call_template, "numba_original",
                               registry.CPUDispatcher.get_call_template)
_call_template_without_literals.numba_original = _NUMBA_CALL_TEMPLATE
# Only where numba's method is the one this wraps (numba 0.68's); elsewhere the literal
# copies are compiled, as numba does (a slower first compile, the same results).
if list(inspect.signature(_NUMBA_CALL_TEMPLATE).parameters) == ["self", "args", "kws"]:
    registry.CPUDispatcher.get_call_template = _call_template_without_literals

ALLOCATING = {"cache": True, "nogil": True, "error_model": "numpy", "no_cfunc_wrapper": True}
LAW = dict(ALLOCATING)
if "_nrt" in dir(cpu.CPUTargetOptions):
    LAW["_nrt"] = False
INLINE = {**LAW, "forceinline": True}
KERNEL = dict(LAW)
INNER = {**LAW, "no_cpython_wrapper": True}
INNER_INLINE = {**INNER, "forceinline": True}
