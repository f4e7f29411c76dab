"""Every path of the compiled kernel against the python-control model, at random states.

The simulator's kernel and the model evaluate the same compiled laws; these tests check that
the kernel joins them as the model does (:func:`compressor_control.simulation.probe
.derivatives` evaluates the kernel once): each valve kind and trim, reverse flow, the bleed
junction with and without a line, the close-coupled valve, actuator lags, rate limits and
saturation, the PI controller with anti-windup, the line that follows the pressure, the
switched cut-off and a free spool (rotor). States are drawn by hypothesis (derandomised: the
same draws every run).
"""

import dataclasses
import math

import numpy as np
import pytest
from conftest import DRAWS
from hypothesis import given
from hypothesis import strategies as st

from compressor_control import (
    Actuator,
    CompressorMap,
    IECValve,
    Rotor,
    SquareRootThrottle,
    SwitchedCutoff,
)
from compressor_control import surge_control as sc
from compressor_control.components.friction import VardyBrownFriction
from compressor_control.rigs import van_helvoirt_2007
from compressor_control.simulation.probe import derivatives

SPEED = 15723.0
THROTTLES = {
    "square root": SquareRootThrottle(gain=0.04),
    "IEC linear": IECValve(kv=1500.0, x_t=0.4, temperature=302.6),
    "IEC equal-percentage": IECValve(kv=3000.0, x_t=0.4, temperature=302.6,
                                     characteristic="equal_percentage", rangeability=30.0),
}
BLEEDS = {"none": None, "IEC": IECValve(kv=300.0, x_t=0.7, temperature=302.6),
          "square root": SquareRootThrottle(gain=0.005)}
MG_MAP = CompressorMap.moore_greitzer(speed=SPEED, shutoff_pressure=45600.0, semi_height=7587.0,
                                      semi_width=1.62)


def rig(*, pipeline=False, throttle="IEC linear", bleed="none", ccv=False, actuators=None,
        mg_map=False):
    base = van_helvoirt_2007(pipeline=pipeline)
    return dataclasses.replace(
        base, throttle=THROTTLES[throttle], bleed_valve=BLEEDS[bleed],
        close_coupled_valve=SquareRootThrottle(gain=0.2) if ccv else None,
        actuators=actuators or {}, compressor=MG_MAP if mg_map else base.compressor)


def close(a, b, scale):
    """Equal to rounding: both sides call the same compiled laws (1e-12 of the scale)."""
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * scale)


GREITZER_CASES = [
    {"throttle": "square root"},
    {"throttle": "IEC linear", "mg_map": True},
    {"throttle": "IEC equal-percentage"},
    {"bleed": "IEC"},
    {"throttle": "square root", "bleed": "square root", "ccv": True},
    {"bleed": "IEC", "actuators": {"bleed_opening": Actuator(time_constant=0.02)}},
    {"bleed": "IEC", "ccv": True, "actuators": {
        "throttle_opening": Actuator(time_constant=0.05, opening_rate=2.0, closing_rate=0.5),
        "bleed_opening": Actuator(time_constant=0.02, opening_rate=5.0, closing_rate=0.1),
        "ccv_opening": Actuator(time_constant=0.1)}},
]


@pytest.mark.parametrize("case", GREITZER_CASES, ids=lambda c: ", ".join(
    f"{k}={v if k != 'actuators' else sorted(v)}" for k, v in c.items()))
@DRAWS
@given(m_c=st.floats(-3.0, 9.0), p_2=st.floats(0.8e5, 2.6e5), speed=st.floats(13783.0, 20855.0),
       commands=st.lists(st.floats(-0.3, 1.3), min_size=3, max_size=3),
       positions=st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3))
def test_greitzer_kernel_matches_the_nonlinear_system(case, m_c, p_2, speed, commands,
                                                      positions):
    system = rig(**case)
    valves = system.valve_inputs
    dynamic = [name for name in valves if system.actuator(name).is_dynamic]
    # A valve without an actuator follows its command, which must lie in the travel; the
    # commands of dynamic actuators may leave it (saturation). The close-coupled valve needs
    # an opening above zero.
    u = {name: (c if name in dynamic else min(max(c, 0.05), 1.0))
         for name, c in zip(valves, commands, strict=False)}
    x = np.array([m_c, p_2, *(positions[k] for k, _ in enumerate(dynamic))])
    if "ccv_opening" in dynamic:
        x[2 + dynamic.index("ccv_opening")] = max(x[2 + dynamic.index("ccv_opening")], 0.05)
    dx, outputs, _, names = derivatives(
        system, x, speed=speed, **{name: u[name] for name in valves})
    model = system.nonlinear_system()
    inputs = np.array([speed, *(u[name] for name in valves)])
    assert list(model.state_labels) == names
    close(dx, model._rhs(0.0, x, inputs), scale=np.max(np.abs(dx)))
    close([outputs[name] for name in system.outputs], model._out(0.0, x, inputs), scale=p_2)


LINE_CASES = [{}, {"bleed": "IEC"}, {"throttle": "square root", "bleed": "square root"},
              {"omega_l_tau": math.inf}, {"bleed": "IEC", "omega_l_tau": math.inf},
              {"friction": True}, {"friction": True, "omega_l_tau": math.inf, "bleed": "IEC"}]


def coupled(omega_l_tau=2.0, friction=False, **case):
    system = rig(pipeline=True, **case)
    # Frequency-dependent friction: Vardy–Brown about Re = 1.5e5 (its lead-lags in G).
    law = {"friction": VardyBrownFriction(1.81e-5, 1.5e5), "resistance": None} if friction \
        else {}
    line = dataclasses.replace(system.pipeline, omega_l=omega_l_tau / system.pipeline.tau,
                               **law)
    return dataclasses.replace(system, pipeline=line)


def model_with_line(system, line, x, waves, speed, u):
    """The model's (dx, p_c, m_b, m_t, c_i, c_j): the Greitzer block of nonlinear_system and
    the line's law-built blocks, with the delayed waves given."""
    body = line.blocks()[0]
    lowpass = math.isfinite(line.omega_l)
    n = 3 + line.friction_count  # filter states per end
    active = [k for k in range(2 * n) if lowpass or k % n != 0]
    z = x[2:2 + 2 * n][active]
    c_i_delayed, c_j_delayed = waves
    # ψ_i is p_i less its instantaneous part Z0 q_i: the body's p_i row without the q_i column.
    psi_i = float(body.C[0] @ z + body.D[0, 2] * c_j_delayed + body.D[0, 3] * c_i_delayed)
    q_j = float(body.C[1] @ z + body.D[1] @ [0.0, x[1], c_j_delayed, c_i_delayed])
    block = system.greitzer_block(inlet_impedance=line.Z0)
    inputs = np.array([speed, *u, psi_i, -line.density * q_j])
    d_greitzer = block._rhs(0.0, x[:2], inputs)
    _, p_c, p_2, m_t, *rest = block._out(0.0, x[:2], inputs)
    q_i = rest[-1]
    m_b = rest[0] if system.bleed_valve is not None else 0.0
    u_line = np.array([q_i, p_2, c_j_delayed, c_i_delayed])
    d_line = body.A @ z + body.B @ u_line
    # The size of the terms summed in the line's rates: the scale of their rounding.
    line_scale = float(np.max(np.abs(body.A) @ np.abs(z) + np.abs(body.B) @ np.abs(u_line)))
    waves_out = body.C[2:4] @ z + body.D[2:4] @ u_line
    return d_greitzer, (d_line, line_scale), active, p_c, m_b, m_t, waves_out


@pytest.mark.parametrize("case", LINE_CASES, ids=str)
@DRAWS
@given(m_c=st.floats(-3.0, 9.0), p_2=st.floats(1.1e5, 2.4e5), bleed=st.floats(0.0, 1.0),
       opening=st.floats(0.05, 1.0), wave=st.lists(st.floats(-0.05, 0.05), min_size=40,
                                                    max_size=40))
def test_coupled_kernel_matches_the_greitzer_block_and_the_line_blocks(case, m_c, p_2, bleed,
                                                                      opening, wave):
    system = coupled(**case)
    line = system.pipeline
    steady = line.steady_state(m_c / line.density, p_2)
    # Filter states and delayed waves near the line's steady state, each off by up to 5 %.
    scale = abs(steady[1]) + abs(steady[2])
    n_line = steady[0].size
    x = np.array([m_c, p_2, *(s + w * scale for s, w in zip(steady[0], wave[:n_line],
                                                             strict=True))])
    waves = (steady[1] + wave[-2] * scale, steady[2] + wave[-1] * scale)
    u = [opening, *([bleed] if system.bleed_valve is not None else [])]
    dx, outputs, _, _ = derivatives(system, x, speed=SPEED, throttle_opening=opening,
                                    delayed_waves=waves,
                                    **({"bleed_opening": bleed} if len(u) > 1 else {}))
    d_greitzer, d_line, active, p_c, m_b, m_t, waves_out = model_with_line(
        system, line, x, waves, SPEED, u)
    close(dx[:2], d_greitzer, scale=np.max(np.abs(dx[:2])))
    close(dx[2:2 + n_line][active], d_line[0], scale=d_line[1])
    close([outputs["p_c"], outputs["m_b"], outputs["m_t"]], [p_c, m_b, m_t], scale=p_2)
    close([outputs["c_i"], outputs["c_j"]], waves_out, scale=p_2)


@DRAWS
@given(p_2=st.floats(1.2e5, 2.2e5), m_c=st.floats(0.5, 8.0), guess=st.floats(0.9, 1.1))
def test_pressure_following_line_is_the_line_at_its_pressure(p_2, m_c, guess):
    system = coupled()
    line = system.pipeline
    steady = line.steady_state(m_c / line.density, p_2)
    x = np.array([m_c, p_2, *steady[0]])
    dx, outputs, _, _ = derivatives(system, x, speed=SPEED, throttle_opening=0.4,
                                    delayed_waves=steady[1:3], pressure_dependent=True,
                                    p_c_guess=guess * steady[3])
    # The kernel iterates the line's parameters at p_c to a fixed point (1e-12): the Python
    # line frozen at that p_c (TransmissionLine.at_pressure, the same law) gives the same
    # derivatives. The fixed point's tolerance (1e-12 of p_c), times the rates' sensitivity
    # to the line's parameters, bounds the difference: 1e-10 of the rates' terms.
    frozen = dataclasses.replace(system, pipeline=line.at_pressure(outputs["p_c"],
                                                                   gamma=system.gas.gamma))
    d_greitzer, d_line, _, p_c, _, _, _ = model_with_line(
        frozen, frozen.pipeline, x, steady[1:3], SPEED, [0.4])
    np.testing.assert_allclose(outputs["p_c"], p_c, rtol=1e-11)
    np.testing.assert_allclose(dx[:2], d_greitzer, rtol=1e-10,
                               atol=1e-10 * np.max(np.abs(dx[:2])))
    np.testing.assert_allclose(dx[2:8], d_line[0], rtol=1e-10, atol=1e-10 * d_line[1])
    assert outputs["omega_l"] == pytest.approx(frozen.pipeline.omega_l, rel=1e-11)


@pytest.mark.parametrize("reverse", [False, True])
def test_switched_cutoff_is_the_line_with_that_cutoff(reverse):
    system = coupled()
    line = system.pipeline
    switch = SwitchedCutoff(positive=1.4, negative=4.0, hysteresis=0.05)
    rng = np.random.default_rng(3)
    steady = line.steady_state(4.0 / line.density, 1.5e5)
    x = np.array([4.0, 1.5e5, *(steady[0] * (1 + 0.01 * rng.standard_normal(6)))])
    dx, outputs, events, _ = derivatives(system, x, speed=SPEED, throttle_opening=0.4,
                                         switched_cutoff=switch, reverse_mode=reverse)
    omega_l_tau = switch.negative if reverse else switch.positive
    switched = dataclasses.replace(system, pipeline=dataclasses.replace(
        line, omega_l=omega_l_tau / line.tau))
    d_greitzer, d_line, _, _, _, _, _ = model_with_line(
        switched, switched.pipeline, x, steady[1:3], SPEED, [0.4])
    close(dx[2:8], d_line[0], scale=d_line[1])
    close(dx[:2], d_greitzer, scale=np.max(np.abs(dx[:2])))
    assert outputs["omega_l"] == pytest.approx(omega_l_tau / line.tau, rel=1e-14)
    # The relay's switching function: ṁ_c + hysteresis forward, ṁ_c - hysteresis in reverse.
    assert events[0] == pytest.approx(4.0 - 0.05 if reverse else 4.0 + 0.05, rel=1e-14)


@DRAWS
@given(integral=st.floats(-5.0, 5.0), p_2=st.floats(1.2e5, 1.9e5),
       position=st.floats(0.0, 1.0), time=st.floats(0.0, 2.0))
def test_pi_controller_with_anti_windup_matches_its_io_system(integral, p_2, position, time):
    system = rig(bleed="IEC", actuators={"bleed_opening": Actuator(
        time_constant=0.02, opening_rate=5.0, closing_rate=0.1)})
    op = system.equilibrium(SPEED, 0.5, bleed_opening=0.1)
    ctrl = sc.pi_controller(2e-5, 1e-4, measurement="p_2", actuator="bleed_opening",
                            setpoint=op.p_2, bias=0.1, start_time=1.0)
    x = np.array([op.m_dot, p_2, position, integral])
    dx, _, _, names = derivatives(system, x, speed=SPEED, throttle_opening=0.5,
                                  bleed_opening=0.1, controller=ctrl, time=time)
    assert names[-1] == "controller_x0"
    io = ctrl.io_system(system.p_ambient)
    d_integral = io._rhs(time, x[3:], np.array([p_2]))
    command = io._out(time, x[3:], np.array([p_2]))[0]
    # Before its start the valve follows the open-loop command, not the controller's bias.
    command = command if time >= 1.0 else 0.1
    close(dx[3], d_integral[0], scale=1.0)
    actuator = system.actuator("bleed_opening")
    close(dx[2], actuator.derivative(command, position), scale=1.0)
    # Anti-windup: saturated and pushing further, the integral stops.
    u = 0.1 + 2e-5 * (p_2 - op.p_2) + 1e-4 * integral
    pushing = 1e-4 * (p_2 - op.p_2)
    if time >= 1.0 and ((u > 1 and pushing > 0) or (u < 0 and pushing < 0)):
        assert dx[3] == 0.0


@pytest.mark.parametrize("reverse_torque_ratio", [1.0, 4.0])
@DRAWS
@given(m_c=st.floats(-3.0, 9.0), p_2=st.floats(0.8e5, 2.6e5), speed=st.floats(13783.0, 20855.0),
       drive=st.floats(0.0, 300.0), opening=st.floats(0.05, 1.0))
def test_rotor_kernel_matches_the_nonlinear_system(reverse_torque_ratio, m_c, p_2, speed,
                                                   drive, opening):
    """A free spool: the speed is the kernel's state, the drive torque its first input."""
    system = dataclasses.replace(rig(), rotor=Rotor(1.3,
                                                    reverse_torque_ratio=reverse_torque_ratio))
    x = np.array([m_c, p_2, speed])
    dx, outputs, _, names = derivatives(system, x, speed=0.0, throttle_opening=opening,
                                        drive_torque=drive)
    model = system.nonlinear_system()
    inputs = np.array([drive, opening])
    assert list(model.state_labels) == names
    close(dx, model._rhs(0.0, x, inputs), scale=np.max(np.abs(dx)))
    close([outputs[name] for name in system.outputs], model._out(0.0, x, inputs), scale=p_2)
    assert outputs["compressor_torque"] == pytest.approx(
        system.compressor_torque(m_c, speed), rel=1e-14)
