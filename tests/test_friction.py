"""Frequency-dependent friction in the Krus line: the fitted
lead-lags against the exact F(s) response and against the method of characteristics with
unsteady friction, in the frequency and the time domain; the line alone in time with exact
delays; the coupled rig against the MOC rig; bad input refused by name."""

import dataclasses
import math

import control as ct
import numpy as np
import pytest

from compressor_control import ParameterError, TransmissionLine, piecewise_linear
from compressor_control.analysis import ring_down, surge_features
from compressor_control.components.friction import (
    BlasiusFriction,
    LinearFriction,
    VardyBrownFriction,
    ZielkeFriction,
)
from compressor_control.moc import Boundary, simulate_line
from compressor_control.rigs import van_helvoirt_2007

WATER_AREA = math.pi * 0.1**2 / 4  # the water line: L = 600 m, D = 0.1 m


def water(friction):
    return TransmissionLine(length=600.0, area=WATER_AREA, density=998.0,
                            speed_of_sound=1200.0, omega_l=math.inf, friction=friction)


def gas(friction):
    """Table 2's line (L = 15.4 m, A = 0.0707 m², ρ = 1.6 kg/m³, c = 348 m/s)."""
    return TransmissionLine(length=15.4, area=0.0707, density=1.6, speed_of_sound=348.0,
                            omega_l=math.inf, friction=friction)


#: (line, mean Reynolds number): laminar water (Re 2000), turbulent water (5e4) and the
#: paper's gas line in turbulent flow (Re 1.5e5, about its flow in surge).
CASES = {
    "water laminar": (water(ZielkeFriction(1.0e-3)), 2000.0),
    "water turbulent": (water(VardyBrownFriction(1.0e-3, 5.0e4)), 5.0e4),
    "gas turbulent": (gas(VardyBrownFriction(1.81e-5, 1.5e5)), 1.5e5),
}


@pytest.mark.parametrize("case", CASES)
def test_friction_lead_lags_give_the_exact_response_peaks(case):
    line = CASES[case][0]
    krus, exact = line.resonances(5), line.resonances(5, model="exact")
    heights = np.abs(line.input_impedance(krus)) / np.abs(line.input_impedance(exact, "exact"))
    # The targets are 1 % in frequency and 10 % in height; measured at most 0.03 %
    # and 1.5 % (the fit's 2.3 % error in the unsteady resistance over its band): the bounds
    # are about three times those.
    np.testing.assert_allclose(krus, exact, rtol=1e-3)
    np.testing.assert_allclose(heights, 1.0, atol=0.05)
    # Without the lead-lags (the same steady resistance) the peaks are far too high: the
    # unsteady friction is most of the damping.
    steady = dataclasses.replace(line, friction=None)
    assert np.abs(steady.input_impedance(steady.resonances(1))[0]) > 1.4 * np.abs(
        line.input_impedance(exact, "exact")[0])


def test_friction_line_two_port_keeps_its_dc_gain_and_pade_converges():
    line = dataclasses.replace(CASES["gas turbulent"][0], omega_l=2.0 / 0.04425)
    R = line.resistance
    # Every lead-lag has a DC gain of one: the steady two-port is [[R, 1], [-1, 0]].
    np.testing.assert_allclose(line.two_port(8).dcgain(), [[R, 1], [-1, 0]], atol=1e-9 * R)
    # Padé-16 against the exact-delay FRD of the same blocks below half its bandwidth:
    # measured 1e-10; bound 1e-7.
    omega = np.linspace(1.0, 0.5 * 20.0 / line.tau, 50)
    pade = line.two_port(16).frequency_response(omega).frdata
    exact = line.frequency_response(omega).frdata
    np.testing.assert_allclose(pade, exact, rtol=1e-7, atol=1e-7 * R)
    assert line.two_port(8).nstates == 2 * (3 + line.friction_count) + 16


def flow_step(line, reynolds):
    """The inflow and its final value: stopped from laminar flow, down 1 % from turbulent
    flow (small signals about the mean flow Vardy–Brown's weighting function assumes)."""
    friction = line.friction
    mean = friction.reynolds if isinstance(friction, VardyBrownFriction) else reynolds
    q0 = mean * friction.viscosity / (line.density * math.sqrt(4 * line.area / math.pi)) \
        * line.area
    q1 = 0.99 * q0 if isinstance(friction, VardyBrownFriction) else 0.0
    return (lambda t: q0 if t <= 0 else q1), q1


@pytest.mark.parametrize("case", CASES)
def test_friction_line_rings_down_as_the_moc_line_with_unsteady_friction(case):
    line, reynolds = CASES[case]
    inflow, q1 = flow_step(line, reynolds)
    t_final = 7 * 4 * line.tau
    # The MOC at 128 reaches: its period moves 5e-6 and its decrements 2 % to 256 reaches.
    moc = simulate_line(line, t_final, reaches=128, inlet=Boundary("flow", inflow),
                        outlet=Boundary("pressure", 0.0))
    steady_law = line.friction.secant(q1, line.density, line.area) * line.length * q1
    reference = ring_down(moc, "p_i", final=float(steady_law))
    krus = ring_down(line.simulate(t_final, q_i=inflow), "p_i",
                     final=line.resistance * q1)
    # The targets: period within 1 %, decrements over the first and the first five
    # cycles within 10 %; measured 0.05 % and 2.6 %.
    assert krus.period == pytest.approx(reference.period, rel=0.01)
    for cycles in (1, 5):
        assert krus.decrement(cycles) == pytest.approx(reference.decrement(cycles), rel=0.10)
    # The paper's low-pass at ω_l = 2/τ in its place lengthens the period by 47 % and damps
    # many times too much.
    paper = dataclasses.replace(line, friction=None, omega_l=2.0 / line.tau)
    lagged = ring_down(paper.simulate(t_final, q_i=inflow), "p_i", final=line.resistance * q1,
                       cycles=2)
    assert lagged.period > 1.4 * reference.period
    assert lagged.decrement(1) > 3.0 * reference.decrement(1)


def test_ring_down_of_a_damped_cosine_is_exact():
    # y = e^{-σt} cos(ωt): equally spaced crossings, and each cycle a scaled copy of the last,
    # so period 2π/ω and decrement σ 2π/ω exactly (to the sampling: 1e-6).
    sigma, omega = 0.3, 2 * math.pi * 1.7
    t = np.linspace(0.0, 6.0, 600001)
    res = ct.TimeResponseData(t, np.exp(-sigma * t) * np.cos(omega * t)[None, :],
                              output_labels=["y"], issiso=True)
    ring = ring_down(res, "y", final=0.0, cycles=8)
    assert ring.period == pytest.approx(2 * math.pi / omega, rel=1e-6)
    for cycles in (1, 5, 7):
        assert ring.decrement(cycles) == pytest.approx(sigma * 2 * math.pi / omega, rel=1e-6)
    with pytest.raises(Exception, match="^cycles: only 8"):
        ring.decrement(8)
    with pytest.raises(Exception, match="^cycles: only"):
        ring_down(res, "y", final=0.0, cycles=20)


def test_line_simulate_converges_at_fourth_order_to_the_pade_two_port():
    # A Gaussian pulse of inflow (width τ/2: within Padé-16's bandwidth) into the friction
    # line with ω_l = ∞. Step halving: measured errors 1.1e-4, 4.3e-6, 2.2e-7 of the
    # peak-to-peak against 512 steps per delay, falling about 20-fold (fourth order).
    line = CASES["gas turbulent"][0]
    width = line.tau / 2

    def pulse(t):
        return 1e-2 * math.exp(-((t - 4 * width) / width) ** 2)

    runs = {n: line.simulate(12 * line.tau, q_i=pulse, steps_per_delay=n)
            for n in (32, 64, 128, 512)}
    fine = runs[512].outputs[0]
    errors = [np.max(np.abs(runs[n].outputs[0] - fine[::512 // n])) / np.ptp(fine)
              for n in (32, 64, 128)]
    assert errors[2] < 1e-6
    assert errors[0] / errors[1] > 12 and errors[1] / errors[2] > 12
    # The Padé-16 two-port by python-control (inputs linear between the samples): measured
    # 1.3e-6 of the peak-to-peak, the same for orders 12 to 20 (the input's interpolation).
    inputs = np.vstack([[pulse(t) for t in runs[512].time], np.zeros(fine.size)])
    pade = ct.forced_response(line.two_port(16), runs[512].time, inputs).outputs[0]
    assert np.max(np.abs(pade - fine)) < 1e-5 * np.ptp(fine)


def test_line_simulate_has_the_frequency_response_in_steady_oscillation():
    # A damped line (friction and ω_l = 2/τ) driven at 1.3 times its first resonance, fitted
    # after 100 τ: the time domain against the FRD of the same blocks. Measured 8e-6 (the
    # transient left): bound 1e-4.
    line = dataclasses.replace(CASES["gas turbulent"][0], omega_l=2.0 / 0.04425)
    omega = 1.3 * math.pi / (2 * line.tau)
    res = line.simulate(120 * line.tau, q_i=lambda t: 1e-3 * math.sin(omega * t))
    keep = res.time > 100 * line.tau
    t, p = res.time[keep], res.outputs[0][keep]
    (a, b), *_ = np.linalg.lstsq(np.column_stack([np.sin(omega * t), np.cos(omega * t)]), p,
                                 rcond=None)
    assert abs((a + 1j * b) / 1e-3 / line.input_impedance([omega])[0] - 1) < 1e-4


def test_coupled_friction_rig_surges_as_the_moc_rig():
    rig = van_helvoirt_2007()
    line = dataclasses.replace(rig.pipeline, friction=VardyBrownFriction(1.81e-5, 1.5e5),
                               resistance=None, omega_l=math.inf)
    rig = dataclasses.replace(rig, pipeline=line)
    closing = piecewise_linear([0.0, 2.0], [0.6, 0.25])
    krus = surge_features(rig.simulate(20.0, 15723.0, closing), t_start=5.0)
    moc = surge_features(rig.simulate(20.0, 15723.0, closing, line_model="moc", reaches=32),
                         t_start=5.0)
    # Measured: surge frequency 0.6245 vs 0.6260 Hz (0.24 %), p_c peak-to-peak 1.9 %; the MOC
    # at 32 reaches is converged to 0.16 % in frequency (test_moc.py).
    assert krus.frequency == pytest.approx(moc.frequency, rel=0.01)
    assert krus.peak_to_peak == pytest.approx(moc.peak_to_peak, rel=0.05)


def test_resistance_defaults_to_the_laws_tangent():
    zielke, vardy = CASES["water laminar"][0], CASES["water turbulent"][0]
    # Poiseuille: 128 μ L/(π D⁴).
    assert zielke.resistance == pytest.approx(128e-3 * 600.0 / (math.pi * 0.1**4), rel=1e-12)
    mean = 5e4 * 1e-3 / (998.0 * 0.1) * WATER_AREA
    secant = float(BlasiusFriction(1e-3).secant(mean, 998.0, WATER_AREA)) * 600.0
    assert vardy.resistance == pytest.approx(1.75 * secant, rel=1e-12)
    assert LinearFriction(5.0).steady_resistance(length=1, area=1, density=1) == 5.0
    # A given resistance is kept (as dataclasses.replace of another field keeps it).
    assert dataclasses.replace(vardy, resistance=10.0).resistance == 10.0
    # LinearFriction is the steady model: stored as its resistance.
    line = dataclasses.replace(vardy, friction=LinearFriction(7.0), resistance=None)
    assert (line.friction, line.resistance, line.friction_count) == (None, 7.0, 0)


def test_bad_friction_input_is_refused_by_name():
    line = CASES["water turbulent"][0]
    with pytest.raises(ParameterError, match="^friction: must be"):
        dataclasses.replace(line, friction="zielke")
    with pytest.raises(ParameterError, match="^friction: must be"):
        dataclasses.replace(line, friction=BlasiusFriction(1e-3))
    with pytest.raises(ParameterError, match="^resistance: is required"):
        TransmissionLine(length=1.0, area=1.0, density=1.0, speed_of_sound=1.0)
    with pytest.raises(ParameterError, match="^resistance: 3.0 disagrees"):
        dataclasses.replace(line, friction=LinearFriction(7.0), resistance=3.0)
    with pytest.raises(ParameterError, match="^viscosity:"):
        ZielkeFriction(-1.0)
    with pytest.raises(ParameterError, match="^diameter:"):
        VardyBrownFriction(1e-3, 5e4, diameter=0.0)
    with pytest.raises(ParameterError, match="^steps_per_delay: 4 steps"):
        line.simulate(1.0, steps_per_delay=4)
    with pytest.raises(ParameterError, match="^q_i: samples need their times: give T"):
        line.simulate(1.0, q_i=[0.0, 1.0])
    with pytest.raises(ParameterError, match="^q_i: has 2 samples for 3 times"):
        line.simulate([0.0, 0.5, 1.0], q_i=[0.0, 1.0])
    with pytest.raises(ParameterError, match="^t_final: as times T"):
        line.simulate([0.0, 1.0, 0.5], q_i=[0.0, 1.0, 1.0])
    with pytest.warns(DeprecationWarning, match="timepts is deprecated"), \
            pytest.raises(ParameterError, match="^timepts: give the times T as t_final"):
        line.simulate([0.0, 1.0], q_i=[0.0, 1.0], timepts=[0.0, 1.0])
    with pytest.warns(DeprecationWarning, match="timepts is deprecated"), \
            pytest.raises(ParameterError, match="^timepts: end at"):
        line.simulate(1.0, q_i=[0.0, 1.0], timepts=[0.0, 0.5])
    rig = dataclasses.replace(van_helvoirt_2007(), pipeline=gas(ZielkeFriction(1.81e-5)))
    with pytest.raises(ParameterError, match="^pressure_dependent: a line with"):
        rig.simulate(1.0, 15723.0, 0.5, pressure_dependent=True)


def test_wide_gas_pipe_has_a_finite_laminar_response():
    # |α| = √(ω r²/ν) reaches 2e3 here: J0 and J1 overflow, their scaled ratio does not.
    line = gas(ZielkeFriction(1.81e-5))
    omega = np.linspace(0.0, 40.0 / line.tau, 101)
    assert np.all(np.isfinite(line.frequency_response(omega, "exact").frdata))


def test_array_inputs_are_piecewise_linear_in_time_at_the_times_T():
    """Samples at T are read linearly between them, the outputs reported at T are the
    steps' read linearly (to rounding, 1e-12: the same steps), T on the step grid reports
    the steps themselves (to the bit), and the deprecated timepts gives the steps' outputs of
    the same ramp (to the bit)."""
    line = CASES["gas turbulent"][0]
    times = np.array([0.0, 0.1, 0.3])
    samples = [0.0, 0.01, 0.01]
    same = line.simulate(0.3, q_i=lambda t: float(np.interp(t, times, samples)))
    ramp = line.simulate(times, q_i=samples)
    assert ramp.time.tolist() == times.tolist()
    np.testing.assert_array_equal(ramp.inputs[0], samples)
    at_T = [np.interp(times, same.time, row) for row in same.outputs]
    np.testing.assert_allclose(ramp.outputs, at_T, rtol=1e-12, atol=0.0)
    on_steps = line.simulate(same.time, q_i=lambda t: float(np.interp(t, times, samples)))
    np.testing.assert_array_equal(on_steps.outputs, same.outputs)
    with pytest.warns(DeprecationWarning, match="give the times"):
        old = line.simulate(0.3, q_i=samples, timepts=times)
    np.testing.assert_array_equal(old.outputs, same.outputs)


def test_small_signals_see_the_tangent_of_the_steady_law():
    # Blasius: Δp ∝ q^1.75, so ∂Δp/∂q = 1.75 Δp/q; the paper's Eq. 15 R is the secant.
    kwargs = dict(length=15.4, area=0.0707, density=1.6, speed_of_sound=348.0,
                  resistance_per_length=0.674)
    secant = TransmissionLine.from_blasius(**kwargs)
    tangent = TransmissionLine.from_blasius(**kwargs, tangent=True)
    assert tangent.resistance == pytest.approx(1.75 * secant.resistance, rel=1e-15)
    # at_flow: Vardy–Brown at the flow's Reynolds number, with the tangent of its steady law
    # there, against a central difference of that law (1e-6: the difference's truncation).
    line = CASES["water turbulent"][0]
    q = 2.0 * line.friction.mean_flow(line.density, line.area)
    about = line.at_flow(-q)
    assert about.friction.reynolds == pytest.approx(1e5, rel=1e-12)
    law = BlasiusFriction(1e-3)

    def drop(flow):
        return float(law.secant(flow, line.density, line.area)) * flow * line.length

    difference = (drop(q * (1 + 1e-4)) - drop(q * (1 - 1e-4))) / (2e-4 * q)
    assert about.resistance == pytest.approx(difference, rel=1e-6)
    assert CASES["water laminar"][0].at_flow(1e-4) is CASES["water laminar"][0]
    with pytest.raises(ParameterError, match="^friction: a steady resistance"):
        secant.at_flow(1.0)
    with pytest.raises(ParameterError, match="^q: must be non-zero"):
        line.at_flow(0.0)


def test_a_friction_line_runs_on_the_same_compiled_kernel():
    # The lead-lags are arrays in the line's law: a steady and a friction line must give the
    # kernel the same types, or every new install compiles it twice (~25 s each).
    steady = van_helvoirt_2007()
    frictional = dataclasses.replace(steady, pipeline=dataclasses.replace(
        steady.pipeline, friction=VardyBrownFriction(1.81e-5, 1.5e5), resistance=None))
    laws = [numba_type(rig.pipeline.law()) for rig in (steady, frictional)]
    assert laws[0] == laws[1]


def numba_type(value):
    from numba import typeof

    return typeof(value)


def test_laminar_friction_beyond_re_2300_warns():
    from compressor_control import ApproximationWarning

    rig = dataclasses.replace(van_helvoirt_2007(), pipeline=gas(ZielkeFriction(1.81e-5)))
    with pytest.warns(ApproximationWarning, match=r"^friction: simulate reached Re = "):
        rig.simulate(0.2, 15723.0, 0.5)
    line = CASES["water laminar"][0]
    with pytest.warns(ApproximationWarning, match=r"^friction: at_flow reached Re = 1\.27e\+04"):
        line.at_flow(1e-3)
    with pytest.warns(ApproximationWarning, match=r"^friction: simulate_line reached"):
        simulate_line(line, 0.1, reaches=8, inlet=Boundary("flow", 1e-2),
                      outlet=Boundary("pressure", 0.0))
    with pytest.warns(ApproximationWarning, match="^reynolds: 2000 is laminar"):
        VardyBrownFriction(1e-3, 2000.0)
