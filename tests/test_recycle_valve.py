"""The recycle valve: an anti-surge line from the plenum back to the compressor's suction
volume, through every analysis."""

import dataclasses

import numpy as np
import pytest
from conftest import DRAWS, central_jacobian
from hypothesis import given
from hypothesis import strategies as st

from compressor_control import (
    ConfigError,
    IECValve,
    ParameterError,
    SquareRootThrottle,
    delays,
)
from compressor_control import surge_control as sc
from compressor_control.components import interconnect, piping
from compressor_control.components.actuators import Actuator
from compressor_control.components.delay import Delay
from compressor_control.components.piping import Volume
from compressor_control.config import load_config, save_rig
from compressor_control.config.check import check_report
from compressor_control.config.load import RunSettings
from compressor_control.model import chains, nonlinear
from compressor_control.rigs import van_helvoirt_2007
from compressor_control.simulation.probe import derivatives

N0 = 15723.0
#: Past the paper rig's surge line at N0 (with this suction chain, at 0.332 there).
SURGING = 0.3


def suction(rig):
    """A 5 m suction line (its resistance pro rata) into a 0.4 m³ volume at the inlet."""
    line = rig.pipeline
    piece = dataclasses.replace(line, length=5.0, density=1.2,
                                resistance=line.resistance * 5.0 / line.length)
    return [dataclasses.replace(piece, omega_l=2.0 / piece.tau), Volume(0.4, 343.0)]


@pytest.fixture(scope="module")
def plain():
    """The paper's rig with a suction chain that ends in a volume, no recycle valve."""
    rig = van_helvoirt_2007()
    return dataclasses.replace(rig, suction_line=suction(rig))


@pytest.fixture(scope="module")
def recycling(plain):
    return dataclasses.replace(plain, recycle_valve=SquareRootThrottle(gain=0.02))


def outputs(response):
    return {name: response.outputs[k] for k, name in enumerate(response.output_labels)}


def test_the_equilibrium_balances_the_flows_at_every_node(recycling):
    """ṁ_c = ṁ_t + ṁ_r; the recycle valve's law at (p_2, p_s) with p_s the reservoir less the
    suction line's drop at ṁ_c - ṁ_r; the compressor's rise across p_c - p_s (rounding,
    1e-12). A simulation from it stays there, every element carrying its flow (1e-9)."""
    op = recycling.equilibrium(N0, SURGING, recycle_opening=0.5)
    assert op.m_recycle > 0.3 * op.m_dot  # the valve passes a real share
    assert op.m_dot == pytest.approx(op.m_dot - op.m_recycle + op.m_recycle, rel=1e-15)
    m_t = float(recycling.throttle.mass_flow(op.p_2, op.p_1, SURGING))
    assert op.m_dot == pytest.approx(m_t + op.m_recycle, rel=1e-12)
    line = recycling.suction[0]
    p_s = op.p_1 - line.resistance * (op.m_dot - op.m_recycle) / line.density
    assert op.m_recycle == pytest.approx(
        float(recycling.recycle_valve.mass_flow(op.p_2, p_s, 0.5)), rel=1e-12)
    rise = float(recycling.compressor.pressure_rise(op.m_dot, N0))
    assert rise == pytest.approx(op.p_c - p_s, rel=1e-12)

    out = outputs(recycling.simulate(1.0, N0, SURGING, recycle_opening=0.5))
    np.testing.assert_allclose(out["m_r"], op.m_recycle, rtol=1e-9)
    np.testing.assert_allclose(out["m_t"], m_t, rtol=1e-9)
    np.testing.assert_allclose(out["suction0_m_j"], op.m_dot - op.m_recycle, rtol=1e-9)
    np.testing.assert_allclose(out["line_m_i"], op.m_dot, rtol=1e-9)
    np.testing.assert_allclose(out["suction1_p"], p_s, rtol=1e-12)


def test_a_shut_recycle_valve_is_the_system_without_one(plain, recycling):
    """At opening 0 the valve passes nothing and its slopes vanish: the same equilibrium,
    poles (rounding of the eigenvalue solver, 1e-12 of the largest) and simulation (the
    same floating-point operations: equal)."""
    a, b = plain.equilibrium(N0, 0.5), recycling.equilibrium(N0, 0.5)
    assert (a.m_dot, a.p_2, a.p_c) == (b.m_dot, b.p_2, b.p_c) and b.m_recycle == 0.0
    poles_a, poles_b = plain.poles(a, pade_order=4), recycling.poles(b, pade_order=4)
    np.testing.assert_allclose(poles_b, poles_a, atol=1e-12 * np.abs(poles_a).max())
    ra = outputs(plain.simulate(0.5, N0, lambda t: 0.5 - 0.2 * (t > 0.1)))
    rb = outputs(recycling.simulate(0.5, N0, lambda t: 0.5 - 0.2 * (t > 0.1)))
    for name, values in ra.items():
        np.testing.assert_array_equal(rb[name], values, err_msg=name)
    np.testing.assert_array_equal(rb["m_r"], 0.0)


def test_opening_the_recycle_valve_stabilises_the_surging_rig(recycling):
    """Past the surge line the rig's linearisation is unstable; half open, the recycle
    valve lets the compressor pass more flow and loads the plenum: stable. The surge line
    with it held half open lies at a smaller throttle opening."""
    shut = recycling.equilibrium(N0, SURGING)
    half = recycling.equilibrium(N0, SURGING, recycle_opening=0.5)
    assert recycling.poles(shut)[0].real > 0.5
    assert recycling.poles(half)[0].real < -0.5
    closed = recycling.surge_line([N0])
    opened = recycling.surge_line([N0], recycle_opening=0.5)
    assert opened.throttle_opening[0] < closed.throttle_opening[0] - 0.05
    assert SURGING < closed.throttle_opening[0]


@DRAWS
@given(m_c=st.floats(-2.0, 8.0), p_2=st.floats(1.2e5, 2.2e5), opening=st.floats(0.0, 1.0),
       wave=st.lists(st.floats(-0.05, 0.05), min_size=17, max_size=17))
def test_kernel_matches_the_model_blocks_at_random_states(recycling, m_c, p_2, opening, wave):
    """The kernel's right-hand side with the recycle valve against the python-control
    models' blocks (the piping with its delays cut, the delayed waves as inputs, and the
    Greitzer block) at random states, in either flow direction through the valve: the same
    compiled laws joined the same way (1e-12 of the scale)."""
    system = recycling
    lines = piping.nodes(system.suction, system.discharge)[0]
    steady = piping.steady_flow(system.suction, system.discharge, m_c=m_c, m_bleed=0.0,
                                p_1=system.p_ambient, p_2=p_2)
    x, waves = [m_c, p_2], []
    for k, ((_, line), (q_i, p_j)) in enumerate(zip(lines, steady.lines, strict=True)):
        states, c_i, c_j, _ = line.steady_state(q_i, p_j)
        scale = abs(c_i) + abs(c_j)
        x += [s + w * scale for s, w in zip(states, wave[8 * k:8 * k + 6], strict=True)]
        waves.append((c_i + wave[8 * k + 6] * scale, c_j + wave[8 * k + 7] * scale))
    x.append(steady.volumes["suction1"] * (1.0 + 2.0 * wave[-1]))  # flow either way
    x = np.array(x)
    dx, out, _, names = derivatives(system, x, speed=N0, throttle_opening=0.4,
                                    recycle_opening=opening, delayed_waves=waves)
    m_r = out["m_r"]  # the kernel's, into the suction volume's balance
    ends = [b for b in chains.chain_blocks(system, reservoir=True) if not isinstance(b, Delay)]
    delayed = [f"{name}_c_{end}_delayed" for name, _ in lines for end in ("i", "j")]
    model = interconnect.state_space(ends, ["m_in", "p_2", "m_c", "p_1", "m_r", *delayed],
                                     ["p_c", "m_p", "p_s"], pade_order=1)
    chain = [names.index(name) for name in model.state_labels]
    u = np.array([m_c, p_2, m_c, system.p_ambient, m_r, *(c for w in waves for c in w)])
    p_c, m_p, p_s = model.C @ x[chain] + model.D @ u
    k = model.D[0, 0]  # the line's instantaneous Z0/ρ at the outlet, moved into the block
    block = nonlinear._greitzer(system, k, "m_in", 1.0)
    given_ = {"speed": N0, "throttle_opening_actual": 0.4, "recycle_opening_actual": opening,
              "psi_i": p_c - k * m_c, "m_p": m_p, "p_s": p_s}
    inputs = np.array([given_[name] for name in block.input_labels])
    flows = dict(zip(block.output_labels, block._out(0.0, x[:2], inputs), strict=True))
    assert m_r == pytest.approx(flows["m_r"], rel=1e-12, abs=1e-12)
    assert m_r == pytest.approx(float(system.recycle_valve.mass_flow(p_2, p_s, opening)),
                                rel=1e-12, abs=1e-12)
    greitzer = block._rhs(0.0, x[:2], inputs)
    np.testing.assert_allclose(dx[:2], greitzer, rtol=1e-12, atol=1e-12 * np.abs(dx[:2]).max())
    rates = model.A @ x[chain] + model.B @ u
    scale = np.abs(model.A) @ np.abs(x[chain]) + np.abs(model.B) @ np.abs(u)
    np.testing.assert_allclose(dx[chain], rates, rtol=1e-12, atol=1e-12 * scale.max())


def test_linearisation_matches_differences_of_the_nonlinear_model(recycling):
    """``linearize`` (the compiled laws' partials, joined by name) against central
    differences of ``nonlinear_system`` with the valve half open: A and the recycle input's
    column of B (smooth laws, rounding of the 1e5 Pa states: 1e-5 relative, 1e-7 of the
    largest entry)."""
    op = recycling.equilibrium(N0, SURGING, recycle_opening=0.5)
    lin = recycling.linearize(op, pade_order=4)
    sys = recycling.nonlinear_system(pade_order=4)
    assert list(sys.state_labels) == list(lin.state_labels) == recycling.states(4)
    assert list(lin.input_labels) == ["speed", "throttle_opening", "recycle_opening"]
    x0, u0 = recycling.steady_state(op, pade_order=4), np.array([N0, SURGING, 0.5])
    assert np.abs(sys._rhs(0.0, x0, u0)).max() < 1e-7  # the steady state (rounding of 1e5 Pa)
    np.testing.assert_allclose(lin.A, central_jacobian(sys, x0, u0), rtol=1e-5,
                               atol=1e-7 * np.abs(lin.A).max())
    du = np.array([0.0, 0.0, 1e-6])
    column = (sys._rhs(0.0, x0, u0 + du) - sys._rhs(0.0, x0, u0 - du)) / (2 * du[2])
    np.testing.assert_allclose(lin.B[:, 2], column, rtol=1e-5,
                               atol=1e-7 * np.abs(lin.B[:, 2]).max())


def test_exact_delay_frequency_response_is_the_pade_one_below_the_pade_bandwidth(recycling):
    """From the recycle opening: the exact-delay FRD against the Padé-8 model's, below 4/τ
    of the longest line where Padé-8 is within 1e-9 of e^(-jωτ) (1e-7 of each channel's
    largest gain: the delays' error, amplified near the lightly damped modes)."""
    op = recycling.equilibrium(N0, SURGING, recycle_opening=0.5)
    omega = np.linspace(0.1, 4.0 / max(recycling.delays), 300)
    exact = recycling.frequency_response(op, omega)
    pade = recycling.frequency_response(op, omega, delay="pade", pade_order=8)
    k = recycling.inputs.index("recycle_opening")
    for name in ("m_c", "p_2", "m_r", "suction1_p"):
        j = recycling.outputs.index(name)
        a, b = exact.frdata[j, k], pade.frdata[j, k]
        assert np.abs(a - b).max() < 1e-7 * np.abs(a).max(), name


def test_a_small_recycle_step_is_the_exact_delay_linear_step(recycling):
    """Steps of the recycle opening (over the first output interval), simulated by the
    compiled kernel, against the exact-delay linearisation's response to the same input
    (both delays exact): they differ by the step's nonlinearity, second order in its size —
    below 1 % of the response's range at a 1 % step, and halving the step halves that
    share (ratio 2 within 10 %)."""
    op = recycling.equilibrium(N0, SURGING, recycle_opening=0.5)
    lin = recycling.linearize(op, delay="exact")
    t = np.linspace(0.0, 1.5, 769)
    errors = []
    for step in (0.01, 0.005):
        opening = np.where(t > 0.0, step, 0.0)
        response = outputs(recycling.simulate(t, N0, SURGING, recycle_opening=0.5 + opening))
        inputs = np.zeros((lin.ninputs, t.size))
        inputs[lin.input_labels.index("recycle_opening")] = opening
        linear = delays.forced_response(lin, t, inputs)
        share = []
        for name in ("m_c", "p_2", "m_r"):
            expected = linear.outputs[lin.output_labels.index(name)]
            got = response[name] - response[name][0]
            share.append(np.abs(got - expected).max() / np.ptp(expected))
        errors.append(np.array(share))
    assert np.all(errors[0] < 1e-2)
    np.testing.assert_allclose(errors[0] / errors[1], 2.0, rtol=0.1)


def test_a_pi_controller_on_the_recycle_valve_stops_the_surge(recycling):
    """A PI law from the plenum pressure to the recycle valve (through its actuator) holds
    the rig at a throttle opening where, open loop, it surges: the limit cycle's pressure
    swing of tens of kPa falls below 1 mPa, and the integral brings p_2 back to its
    set-point and the valve to the equilibrium's opening (1e-9; the loop's slowest mode has
    decayed by e^-20 over the 10 s it runs)."""
    system = dataclasses.replace(recycling, actuators={
        "recycle_opening": Actuator(time_constant=0.05)})
    op = system.equilibrium(N0, SURGING, recycle_opening=0.5)
    controller = sc.pi_controller(3e-5, 1e-4, measurement="p_2", actuator="recycle_opening",
                                  setpoint=op.p_2, bias=0.5, start_time=2.0)
    start = [op.m_dot, op.p_2]  # the recycle valve shut: the rig surges until t = 2 s
    surging = outputs(system.simulate(4.0, N0, SURGING, initial_state=start))
    held = outputs(system.simulate(12.0, N0, SURGING, initial_state=start,
                                   controller=controller))
    late = slice(-256, None)
    assert np.ptp(surging["p_2"][late]) > 2e4
    assert np.ptp(held["p_2"][late]) < 1e-3
    assert held["p_2"][-1] == pytest.approx(op.p_2, rel=1e-9)
    assert held["recycle_position"][-1] == pytest.approx(0.5, rel=1e-9)
    assert held["m_c"][-1] == pytest.approx(op.m_dot, rel=1e-9)


def test_the_loop_analysis_of_a_p_law_on_the_recycle_valve_is_what_the_rig_does(recycling):
    """A P law from p_2 to the recycle valve, biased at 0.02 (the rig still unstable there):
    ``analyse_loop`` (exact characteristic roots and Padé poles, agreeing) calls the gain
    5.7e-5 per Pa stable and 1.6e-5 unstable (the stable window, ``stable_gain_range``, is
    3.3e-5 to 9.8e-5); simulated from the equilibrium at a 1 % wider throttle, the first
    settles on the point (p_2's swing below 1e-3 Pa over the last 2 s) and the second
    surges (tens of kPa)."""
    system = dataclasses.replace(recycling, actuators={
        "recycle_opening": Actuator(time_constant=0.05)})
    op = system.equilibrium(N0, SURGING, recycle_opening=0.02)
    assert system.poles(op)[0].real > 0.5
    start = system.equilibrium(N0, SURGING + 0.01, recycle_opening=0.02)
    for gain, stable in ((5.7e-5, True), (1.6e-5, False)):
        law = sc.proportional(gain, measurement="p_2", actuator="recycle_opening",
                              setpoint=op.p_2, bias=0.02)
        loop = sc.analyse_loop(system, op, law)
        assert loop.stable is stable and not loop.disagreeing
        res = system.simulate(20.0, N0, SURGING, recycle_opening=0.02, controller=law,
                              initial_state=start)
        swing = np.ptp(outputs(res)["p_2"][-512:])
        assert (swing < 1e-3) if stable else (swing > 1e4), (gain, swing)


def test_rig_file_with_a_recycle_valve_round_trips(tmp_path, recycling):
    system = dataclasses.replace(recycling, recycle_valve=IECValve(kv=400.0, x_t=0.6),
                                 actuators={"recycle_opening": Actuator(time_constant=0.1)})
    path = tmp_path / "rig.toml"
    save_rig(path, system, RunSettings(t_final=1.0, speed=N0, throttle_opening=0.5,
                                       options={"recycle_opening": 0.25}))
    text = path.read_text()
    assert "[recycle_valve]" in text and "recycle_opening = 0.25" in text
    loaded, run = load_config(path)
    assert loaded.recycle_valve == system.recycle_valve
    assert loaded.actuators == system.actuators and run.options["recycle_opening"] == 0.25
    report = "\n".join(check_report(loaded, run))  # what `compressor-control check` prints
    op = system.equilibrium(N0, 0.5, recycle_opening=0.25)
    assert "valve inputs ['throttle_opening', 'recycle_opening']" in report
    assert (f"operating point at the start (throttle_opening 0.5, recycle_opening 0.25): "
            f"ṁ_c = {op.m_dot:.4g} kg/s") in report


# -- refused -------------------------------------------------------------------------------
def test_a_recycle_valve_needs_a_suction_volume_and_a_plenum(plain):
    valve = SquareRootThrottle(gain=0.02)
    line = plain.suction[0]
    for chain, got in ((None, "no suction_line"), ([line], "TransmissionLine")):
        with pytest.raises(ParameterError, match=rf"recycle_valve.*end suction_line in a "
                                                  rf"Volume \(got {got}\)"):
            dataclasses.replace(plain, suction_line=chain, recycle_valve=valve)
    with pytest.raises(ParameterError, match="recycle_valve.*plenum"):
        dataclasses.replace(plain, plenum_volume=None, recycle_valve=valve)
    with pytest.raises(ParameterError, match=r"recycle_valve: must be one of the valve laws "
                                              r"\['IECValve', 'SquareRootThrottle'\], got float"):
        dataclasses.replace(plain, recycle_valve=0.02)


def test_recycle_commands_without_a_recycle_valve_are_refused_by_name(plain):
    with pytest.raises(ParameterError, match="recycle_opening.*no recycle valve"):
        plain.equilibrium(N0, 0.5, recycle_opening=0.3)
    with pytest.raises(ParameterError, match="recycle_opening.*no recycle valve"):
        plain.simulate(1.0, N0, 0.5, recycle_opening=lambda t: 0.1)
    with pytest.raises(ParameterError, match="recycle_opening.*no recycle valve"):
        plain.surge_line([N0], recycle_opening=0.3)
    with pytest.raises(ParameterError, match="recycle_opening"):
        plain.equilibrium(N0, 0.5, recycle_opening=1.5)


def test_rig_file_recycle_valve_errors_name_the_key(tmp_path, plain):
    path = tmp_path / "rig.toml"
    save_rig(path, dataclasses.replace(plain, suction_line=None),
             RunSettings(t_final=1.0, speed=N0, throttle_opening=0.5, options={}))
    text = path.read_text()
    path.write_text(text + '\n[recycle_valve]\ntype = "square_root"\ngain = 0.02\n')
    with pytest.raises(ConfigError, match="recycle_valve"):
        load_config(path)
    path.write_text(text.replace("[run]", "[run]\nrecycle_opening = 0.2"))
    with pytest.raises(ConfigError, match="run.recycle_opening.*no \\[recycle_valve\\]"):
        load_config(path)
