"""The compiled laws' numba options (compressor_control._jit): one compiled version of each
law, the same whoever calls it first, and none with reference counting in the kernel."""

import inspect
import pkgutil
from importlib import import_module

import numba
import numpy as np
from numba.core.registry import CPUDispatcher

import compressor_control
from compressor_control import _jit
from compressor_control.components import map_law
from compressor_control.rigs import van_helvoirt_2007
from compressor_control.simulation import history, pack

SPEED = 15723.0


def compiled_functions():
    """Every compiled function defined in the package, by dotted name."""
    found = {}
    for info in pkgutil.walk_packages(compressor_control.__path__, "compressor_control."):
        module = import_module(info.name)
        for name, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value.py_func.__module__ == module.__name__:
                found[f"{module.__name__}.{name}"] = value
    return found


def test_only_the_allocating_functions_are_reference_counted():
    """numba gives a callee its first caller's reference counting unless the callee's own
    options set it: each function sets it, off unless it allocates its own arrays."""
    functions = compiled_functions()
    counted = {name for name, f in functions.items() if f.targetoptions.get("_nrt", True)}
    allocating = {name for name, f in functions.items()
                  if "np.zeros(" in inspect.getsource(f.py_func)
                  or "np.empty(" in inspect.getsource(f.py_func)}
    assert len(functions) > 80  # (all of them found)
    assert counted == allocating and len(allocating) == 3


def test_a_law_compiled_from_python_first_has_no_reference_counts_for_the_kernel_to_inline():
    rig = van_helvoirt_2007(pipeline=True)
    table = rig.compressor.law()
    weights = np.empty((2, len(rig.compressor.lines)))

    def increfs(options):
        law = numba.njit(**{**options, "cache": False})(map_law.map_weights.py_func)
        law(table, SPEED, weights[0], weights[1])
        return next(iter(law.inspect_llvm().values())).count("NRT_incref")

    assert increfs(_jit.LAW) == 0
    assert increfs(_jit.ALLOCATING) > 0  # (the same law, reference counted: the count sees)


def test_the_python_model_and_the_kernel_give_the_map_laws_one_type_to_compile_for():
    """The map's table has the simulator's types (writable arrays): the characteristic, the
    Python model's equilibria and linearisations and the kernel share its laws' compiled
    code, not one copy each."""
    rig = van_helvoirt_2007(pipeline=True)
    kernel_side = pack.canonical(rig.law())  # what the simulator hands the kernel
    assert numba.typeof(rig.law()) == numba.typeof(kernel_side)
    assert numba.typeof(rig.compressor.law()) == numba.typeof(kernel_side.compressor)
    assert not rig.compressor.table.coeffs.flags.writeable  # (what users see stays frozen)


def test_an_inlined_law_is_compiled_once_for_constant_and_variable_arguments():
    """numba compiles a callee once per argument types, and a constant passed from compiled
    code is its own type (Literal[int](0)): the package's inlined functions are typed
    without literals, so one copy serves every call site (LLVM folds the constants)."""
    locate = numba.njit(**{**_jit.INNER_INLINE, "cache": False})(history.locate.py_func)

    @numba.njit
    def both_calls(times, q):  # the first slot as a constant, then as a variable
        middle = times.size // 2
        return (locate(times, 0, times.size - 1, q, 0)
                + locate(times, middle, times.size - 1, q, middle))

    times = np.linspace(0.0, 1.0, 11)
    assert both_calls(times, 0.75) == 2 * 7  # the sample at or left of 0.75, twice
    assert len(locate.overloads) == 1
