"""Compiled once. One kernel serves every configuration: the arguments the simulator hands
the kernel have the same numba type whatever the rig holds (valve kinds and trims, chains of
up to MAX_LINES lines, a rotor, controllers, actuators, friction lead-lags, a line ending in
the throttle, the §4 variants, dense inputs, a rig file, a rig unpickled in a worker
process), so numba compiles it once per install and every new configuration runs at once
(recorded by wrapping the kernel, so the test holds whatever ran before it and whatever the
cache holds). And each law has one compiled version, the same whoever calls it first, with
no reference counting for the kernel to inline (the options of compressor_control._jit)."""

import dataclasses
import inspect
import math
import pickle
import pkgutil
from importlib import import_module
from pathlib import Path

import numba
import numpy as np
from numba.core.registry import CPUDispatcher

import compressor_control as cc
from compressor_control import _jit
from compressor_control import surge_control as sc
from compressor_control.components import map_law
from compressor_control.components.friction import VardyBrownFriction
from compressor_control.components.piping import Volume
from compressor_control.config import load_config
from compressor_control.rigs import van_helvoirt_2007
from compressor_control.simulation import history, kernel, pack, probe

SPEED = 15723.0
EXAMPLES = Path(__file__).parent.parent / "examples"
BLEED = cc.IECValve(kv=300.0, x_t=0.7, temperature=302.6)


def rig_file(name):
    system, run = load_config(EXAMPLES / name)
    return system.simulate(0.3, run.speed, run.throttle_opening, **run.options)


def configurations(greitzer, coupled):
    """(name, run) of 0.3 s simulations across what the kernel supports."""
    lag = {"bleed_opening": cc.Actuator(time_constant=0.02)}
    bleed = dataclasses.replace(coupled, bleed_valve=BLEED, actuators=lag)
    op = bleed.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    p_control = sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening",
                                setpoint=op.p_2, bias=0.1)
    rated = dataclasses.replace(bleed, actuators={"bleed_opening": cc.Actuator(
        time_constant=0.02, opening_rate=5.0, closing_rate=0.1)})
    line = coupled.pipeline
    chain = dataclasses.replace(coupled, pipeline=[
        line, Volume(2.0, coupled.sound_speed), dataclasses.replace(line, length=10.0)],
        suction_line=dataclasses.replace(line, length=6.0))
    eight = dataclasses.replace(coupled, pipeline=[dataclasses.replace(line, length=2.0)] * 8)
    friction = dataclasses.replace(coupled, pipeline=dataclasses.replace(
        line, omega_l=math.inf, resistance=None,
        friction=VardyBrownFriction(viscosity=1.86e-5, reynolds=7e5)))
    mg = cc.CompressorMap.moore_greitzer(speed=SPEED, shutoff_pressure=45600.0,
                                         semi_height=7587.0, semi_width=1.62)
    t = np.linspace(0.0, 0.3, 600)
    return {
        "greitzer": lambda: greitzer.simulate(0.3, SPEED, 0.5),
        "coupled": lambda: coupled.simulate(0.3, SPEED, 0.5),
        "pressure dependent": lambda: coupled.simulate(0.3, SPEED, 0.5,
                                                       pressure_dependent=True),
        "switched cut-off": lambda: coupled.simulate(0.3, SPEED, 0.5, switched_cutoff=cc.
                                                     SwitchedCutoff(positive=1.4, negative=4.0)),
        "IEC bleed, lag, P control": lambda: bleed.simulate(
            0.3, SPEED, 0.3, bleed_opening=0.1, controller=p_control),
        "rate-limited actuator": lambda: rated.simulate(0.3, SPEED, 0.3, bleed_opening=0.1,
                                                        controller=p_control),
        "close-coupled valve": lambda: dataclasses.replace(
            coupled, close_coupled_valve=cc.SquareRootThrottle(gain=0.2)).simulate(
            0.3, SPEED, 0.5, ccv_opening=0.9),
        "equal-percentage throttle": lambda: dataclasses.replace(coupled, throttle=cc.IECValve(
            kv=3000.0, x_t=0.4, temperature=302.6, characteristic="equal_percentage",
            rangeability=30.0)).simulate(0.3, SPEED, 0.6),
        "Moore-Greitzer map, square-root throttle": lambda: dataclasses.replace(
            greitzer, compressor=mg, throttle=cc.SquareRootThrottle(gain=0.04)).simulate(
            0.3, SPEED, 0.5),
        "chains and a suction line": lambda: chain.simulate(0.3, SPEED, 0.3),
        "eight lines": lambda: eight.simulate(0.3, SPEED, 0.5),
        "Vardy-Brown friction": lambda: friction.simulate(0.3, SPEED, 0.5),
        "line ending in the throttle": lambda: dataclasses.replace(
            coupled, plenum_volume=None).simulate(0.3, SPEED, 0.5),
        "free rotor": lambda: dataclasses.replace(coupled, rotor=cc.Rotor(inertia=1.0))
        .simulate(0.3, SPEED, 0.5),
        "dense corners, kinked start": lambda: coupled.simulate(
            0.3, SPEED, cc.piecewise_linear(t, 0.5 + 0.01 * np.sin(40 * t)),
            initial_state=[4.0, 1.55e5]),
        "rig file (ints where floats are meant)": lambda: rig_file("anti_surge.toml"),
        "unpickled, as a worker process receives it": lambda: pickle.loads(
            pickle.dumps(coupled)).simulate(0.3, SPEED, 0.5),
        "probe": lambda: probe.derivatives(
            coupled, np.asarray(coupled.simulate(0.05, SPEED, 0.5).states)[:, -1],
            speed=SPEED, throttle_opening=0.5),
    }


def test_every_configuration_runs_one_kernel(greitzer, coupled, monkeypatch):
    types, running = {}, []
    run = kernel.run

    def recording(*args):
        types.setdefault(running[-1], tuple(numba.typeof(a) for a in args))
        return run(*args)

    monkeypatch.setattr(kernel, "run", recording)
    for name, simulate in configurations(greitzer, coupled).items():
        running.append(name)
        simulate()
    assert len(types) == 18
    reference = types["coupled"]
    for name, signature in types.items():
        for k, (a, b) in enumerate(zip(signature, reference, strict=True)):
            assert a == b, f"{name}: argument {k} of the kernel has another type"


def compiled_functions():
    """Every compiled function defined in the package, by dotted name."""
    found = {}
    for info in pkgutil.walk_packages(cc.__path__, "compressor_control."):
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
    assert allocating and counted == allocating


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
