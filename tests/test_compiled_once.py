"""One compiled kernel serves every configuration: the arguments the simulator hands the
kernel have the same numba type whatever the rig holds (valve kinds and trims, chains of up
to MAX_LINES lines, a rotor, controllers, actuators, friction lead-lags, a line ending in the
throttle, the §4 variants, dense inputs, a rig file, a rig unpickled in a worker process), so
numba compiles it once per install and every
new configuration runs at once. Recorded by wrapping the kernel, so the test holds whatever
ran before it and whatever the cache holds."""

import dataclasses
import math
import pickle
from pathlib import Path

import numba
import numpy as np

import compressor_control as cc
from compressor_control import surge_control as sc
from compressor_control.components.friction import VardyBrownFriction
from compressor_control.components.piping import Volume
from compressor_control.config import load_config
from compressor_control.simulation import kernel, probe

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
