import dataclasses
import math

import control as ct
import numpy as np
import pytest

from compressor_control import (
    Actuator,
    ConvergenceError,
    IECValve,
    ParameterError,
    SquareRootThrottle,
)
from compressor_control import surge_control as sc
from compressor_control.analysis import flow_reversals
from compressor_control.rigs import MEASURED_SPEEDS, van_helvoirt_2007

SPEED = 15723.0
BLEED = IECValve(kv=300.0, x_t=0.7, temperature=302.6)
VALVE = Actuator(time_constant=0.02, opening_rate=5.0, closing_rate=0.1)


def with_bleed(pipeline, actuator=VALVE):
    actuators = {} if actuator is None else {"bleed_opening": actuator}
    return dataclasses.replace(van_helvoirt_2007(pipeline=pipeline), bleed_valve=BLEED,
                               actuators=actuators)


@pytest.fixture(scope="module")
def rigs():
    return {"greitzer": with_bleed(False), "coupled": with_bleed(True)}


def closing(t):
    """Throttle 0.5 to 0.30 in 5 s: 3 % of compressor flow beyond the natural surge line."""
    return np.where(t < 5.0, 0.5 - 0.04 * t, 0.30)


def frd_of(sys, omega):
    return ct.frd(sys(1j * omega, squeeze=False), omega)


@pytest.mark.parametrize(("k", "expected"), [(-2.0, 1), (-0.5, 0)])
def test_nyquist_count_of_an_unstable_first_order_loop(k, expected):
    # G = 1/(s - 1), u = k y: closed-loop pole 1 + k. L = -k G is a circle about -k/2.
    omega = np.concatenate([[0.0], np.logspace(-3, 4, 4000)])
    loop = frd_of(ct.tf([-k], [1.0, -1.0]), omega)
    assert sc.nyquist_encirclements(loop) == expected
    assert (1 - sc.nyquist_encirclements(loop) == 0) == (1 + k < 0)


def test_nyquist_count_with_a_delay_matches_pade_poles():
    # L = 2 e^{-sT}/(s - 1) crosses -1 where |jω - 1| = 2 (ω = √3) and ∠L = -ωT - 2π/3 = -π:
    # stable for T < T* = π/(3√3) = 0.6046 s. Exact-delay Nyquist against Padé-12 poles.
    omega = np.concatenate([[0.0], np.logspace(-3, 3, 20000)])
    for delay, stable in ((0.4, True), (0.58, True), (0.63, False), (1.0, False)):
        loop = ct.frd(2 * np.exp(-1j * omega * delay) / (1j * omega - 1), omega)
        assert (1 - sc.nyquist_encirclements(loop) == 0) == stable
        pade = ct.tf(*ct.pade(delay, 12))
        closed = ct.feedback(ct.tf([2.0], [1.0, -1.0]) * pade, 1)
        assert (np.max(np.real(closed.poles())) < 0) == stable


def test_nyquist_count_refuses_a_coarse_or_short_grid():
    coarse = frd_of(ct.tf([2.0], [1.0, -1.0]), np.array([0.0, 1.0, 1e3]))
    with pytest.raises(ConvergenceError, match="too coarse"):
        sc.nyquist_encirclements(coarse)
    short = frd_of(ct.tf([2.0], [1.0, -1.0]), np.linspace(0.0, 0.5, 100))
    with pytest.raises(ConvergenceError, match="extend omega"):
        sc.nyquist_encirclements(short)


def test_greitzer_gain_window_is_the_hand_derived_one():
    rig = with_bleed(False, actuator=None)  # instantaneous valve: the 2-state Jacobian
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    k_d = rig.duct_area / rig.duct_length
    k_p = rig.sound_speed**2 / rig.plenum_volume
    b_p, _, b_u = BLEED.flow_derivatives(op.p_2, rig.p_ambient, 0.1)
    g = op.throttle_slope + b_p
    a = op.compressor_slope
    # u = K δp_2 makes the load slope g + b_u K: trace < 0 needs g_eff > k_d a/k_p (K_min),
    # det > 0 needs g_eff < 1/a (K_max).
    expected = ((k_d * a / k_p - g) / b_u, (1 / a - g) / b_u)
    found = sc.stable_gain_range(rig, op, actuator="bleed_opening", measurement="p_2")
    np.testing.assert_allclose(found, expected, rtol=1e-6)


def test_nyquist_and_pade_poles_agree_across_the_gain_window(rigs):
    rig = rigs["coupled"]
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    lo, hi = sc.stable_gain_range(rig, op, actuator="bleed_opening", measurement="p_2")
    for gain, stable in ((0.7 * lo, False), (1.1 * lo, True), (np.sqrt(lo * hi), True),
                         (0.95 * hi, True), (1.05 * hi, False)):
        ctrl = sc.proportional(gain, measurement="p_2", actuator="bleed_opening",
                               setpoint=op.p_2, bias=0.1)
        result = sc.analyse_loop(rig, op, ctrl)
        assert result.open_loop_unstable == 2
        assert result.nyquist_stable == stable
        assert result.pole_stable == stable


def test_piping_shrinks_the_gain_window_of_plenum_pressure_feedback(rigs):
    ops = {k: rig.equilibrium(SPEED, 0.30, bleed_opening=0.1) for k, rig in rigs.items()}
    windows = {k: sc.stable_gain_range(rig, ops[k], actuator="bleed_opening",
                                       measurement="p_2") for k, rig in rigs.items()}
    # Measured: Greitzer [7.1e-5, 4.3e-4], coupled [5.4e-5, 2.2e-4] per Pa: the line's delay
    # between the valve (compressor outlet) and the sensor (plenum) halves the upper limit.
    assert windows["coupled"][1] < 0.6 * windows["greitzer"][1]
    aggressive = 3e-4  # inside the Greitzer window, above the coupled one
    for key, stable in (("greitzer", True), ("coupled", False)):
        ctrl = sc.proportional(aggressive, measurement="p_2", actuator="bleed_opening",
                               setpoint=ops[key].p_2, bias=0.1)
        assert sc.analyse_loop(rigs[key], ops[key], ctrl).stable == stable


def test_kernel_controller_matches_interconnected_python_control_model():
    rig = with_bleed(False, actuator=Actuator(time_constant=0.02))
    op0 = rig.equilibrium(SPEED, 0.5, bleed_opening=0.1)
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    ctrl = sc.proportional(1.5e-4, measurement="p_2", actuator="bleed_opening", setpoint=op.p_2,
                           bias=0.1)
    ours = rig.simulate(8.0, SPEED, closing, bleed_opening=0.1, controller=ctrl,
                        initial_state=op0)
    closed = ct.interconnect([rig.nonlinear_system(), ctrl.io_system(rig.p_ambient)],
                             inputs=["speed", "throttle_opening"], outputs=rig.outputs)
    u = np.vstack([np.full_like(ours.time, SPEED), closing(ours.time)])
    ref = ct.input_output_response(closed, ours.time, u, rig.steady_state(op0),
                                   solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-8})
    # Same model, two integrators (RK4 at 2 ms, RK45 at rtol 1e-8): 1e-5 of the range for the
    # states; the bleed flow kinks where the valve saturates shut, which a fixed step crosses
    # with O(h²) error: measured 1.9e-5, bound 5e-5.
    for name, tol in (("m_c", 1e-5), ("p_2", 1e-5), ("m_b", 5e-5)):
        a = ours.outputs[ours.output_labels.index(name)]
        b = ref.outputs[rig.outputs.index(name)]
        assert np.max(np.abs(a - b)) < tol * np.ptp(b)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["greitzer", "coupled"])
def test_line_aware_controller_holds_the_point_beyond_the_surge_line(rigs, model):
    rig = rigs[model]
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    ctrl = sc.proportional(1.08e-4, measurement="p_2", actuator="bleed_opening",
                           setpoint=op.p_2, bias=0.1)
    res = rig.simulate(40.0, SPEED, closing, bleed_opening=0.1, controller=ctrl)
    assert res.outputs[0].min() > 0.9 * op.m_dot  # no flow reversal, no surge dip
    assert flow_reversals(res).to_reverse.size == 0
    # Settles on the equilibrium: the linear decay leaves < 1 Pa after 30 s.
    assert abs(res.outputs[1][-1] - op.p_c) < 1.0
    uncontrolled = rig.simulate(40.0, SPEED, closing, bleed_opening=0.1)
    assert flow_reversals(uncontrolled).to_reverse.size > 5  # it would surge


@pytest.mark.slow
@pytest.mark.parametrize("model", ["greitzer", "coupled"])
def test_surge_under_way_is_quenched(rigs, model):
    rig = rigs[model]
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    ctrl = sc.proportional(1.08e-4, measurement="p_2", actuator="bleed_opening",
                           setpoint=op.p_2, bias=0.1, start_time=20.0)
    res = rig.simulate(60.0, SPEED, closing, bleed_opening=0.1, controller=ctrl)
    reversals = flow_reversals(res).to_reverse
    assert np.sum(reversals < 20.0) >= 5  # deep surge before the switch-on
    assert np.sum(reversals > 22.0) == 0  # quenched within 2 s
    assert abs(res.outputs[1][-1] - op.p_c) < 1.0


@pytest.mark.slow
def test_greitzer_design_oscillates_on_the_coupled_model(rigs):
    rig = rigs["coupled"]
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    ctrl = sc.proportional(3e-4, measurement="p_2", actuator="bleed_opening", setpoint=op.p_2,
                           bias=0.1)
    res = rig.simulate(40.0, SPEED, closing, bleed_opening=0.1, controller=ctrl)
    # The linear instability grows into a limit cycle that the valve's slow closing rate bounds
    # (439 Pa peak-to-peak, steady from 20 s on); the line-aware gain settles to < 1 Pa.
    t, p = res.time, res.outputs[1]
    late, later = np.ptp(p[(t > 20) & (t < 30)]), np.ptp(p[t > 30])
    assert later > 100.0
    assert later == pytest.approx(late, rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["greitzer", "coupled"])
def test_anti_surge_pi_holds_the_compressor_on_the_control_line(model):
    rig = with_bleed(model == "coupled")
    surge_line = rig.surge_line(MEASURED_SPEEDS)
    control_line = sc.SurgeControlLine(surge_line, margin=0.1)
    ctrl = sc.anti_surge_controller(control_line, kp=1.0, ki=2.0)
    throttling = lambda t: np.where(t < 30.0, 0.6 - 0.4 * t / 30.0, 0.2)  # noqa: E731
    res = rig.simulate(60.0, SPEED, throttling, controller=ctrl)
    m, p = res.outputs[0], res.outputs[1]
    m_surge = np.interp(p - rig.p_ambient, surge_line.pressure_rise, surge_line.m_dot)
    margin = (m - m_surge) / m_surge
    assert flow_reversals(res).to_reverse.size == 0
    # Measured: 9.1 % at worst while the throttle closes, 10.0 % at the end (the PI's set-point).
    assert margin[res.time > 5.0].min() > 0.05
    assert margin[-1] == pytest.approx(0.10, abs=5e-3)


def test_surge_control_line_shifts_the_surge_line_and_follows_the_fan_laws(rigs):
    line = rigs["greitzer"].surge_line([15723.0, 19512.0])
    scl = sc.SurgeControlLine(line, margin=0.1)
    np.testing.assert_allclose(scl.flow(line.pressure_rise), 1.1 * line.m_dot, rtol=1e-12)
    # Beyond the ends ṁ ∝ √Δp, as fan-law-similar operating points.
    top = line.pressure_rise[-1]
    assert scl.flow(2.25 * top) == pytest.approx(1.1 * line.m_dot[-1] * 1.5, rel=1e-3)


def test_controller_extends_the_stable_range_beyond_the_surge_line(rigs):
    rig = rigs["coupled"]
    natural = rig.surge_line([SPEED])
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    ctrl = sc.proportional(1.08e-4, measurement="p_2", actuator="bleed_opening",
                           setpoint=op.p_2, bias=0.1)
    opening, m, found = sc.closed_loop_surge_opening(rig, SPEED, ctrl)
    assert found
    assert opening < natural.throttle_opening[0]
    assert m < natural.m_dot[0]  # stable at lower flow than the natural surge line


def test_close_coupled_valve_loss_enters_equilibrium_and_jacobian():
    ccv = SquareRootThrottle(gain=0.111)
    rig = dataclasses.replace(van_helvoirt_2007(pipeline=False), close_coupled_valve=ccv)
    op = rig.equilibrium(SPEED, 0.4, ccv_opening=0.7)
    dp = rig.compressor.pressure_rise(op.m_dot, SPEED) - ccv.pressure_drop(op.m_dot, 0.7)
    assert op.p_c - op.p_1 == pytest.approx(dp, rel=1e-10)
    c_m, _ = ccv.pressure_drop_derivatives(op.m_dot, 0.7)
    k_d = rig.duct_area / rig.duct_length
    lin = rig.linearize(op)
    assert lin.A[0, 0] == pytest.approx(k_d * (op.compressor_slope - c_m), rel=1e-12)
    assert lin.input_labels == ["speed", "throttle_opening", "ccv_opening"]


def test_actuator_saturates_and_rate_limits():
    act = Actuator(time_constant=0.1, opening_rate=2.0, closing_rate=0.5)
    assert act.derivative(5.0, 0.0) == pytest.approx(2.0)      # (1 - 0)/0.1 = 10 -> rate 2
    assert act.derivative(-1.0, 0.9) == pytest.approx(-0.5)    # saturated command 0, slow close
    assert act.derivative(0.55, 0.5) == pytest.approx(0.5)     # linear region: (0.05)/0.1
    with pytest.raises(ParameterError, match="^time_constant:"):
        Actuator(opening_rate=1.0)


@pytest.mark.parametrize(("build", "name"), [
    (lambda op: sc.proportional(1e-4, measurement="p_x", actuator="bleed_opening",
                                setpoint=1.0, bias=0.0), "system"),
    (lambda op: sc.FeedbackController(ct.ss([], [], [], [[1.0]], inputs="p_2",
                                             outputs="bleed_opening")), "setpoint"),
    (lambda op: sc.FeedbackController(ct.ss([], [], [], [[1.0]], inputs="scl_deviation",
                                             outputs="bleed_opening")), "control_line"),
])
def test_invalid_controllers_name_the_argument(rigs, build, name):
    op = rigs["greitzer"].equilibrium(SPEED, 0.4)
    with pytest.raises(ParameterError, match=f"^{name}:"):
        build(op)


def test_controller_needs_a_dynamic_actuator_and_an_existing_valve():
    rig = with_bleed(False, actuator=None)
    ctrl = sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=1.5e5,
                           bias=0.1)
    with pytest.raises(ParameterError, match="^controller:.*time_constant"):
        rig.simulate(1.0, SPEED, 0.4, bleed_opening=0.1, controller=ctrl)
    plain = van_helvoirt_2007(pipeline=False)
    with pytest.raises(ParameterError, match="^bleed_opening:"):
        plain.simulate(1.0, SPEED, 0.4, bleed_opening=0.1)
    with pytest.raises(ParameterError, match="^actuator:"):
        sc.plant(plain, plain.equilibrium(SPEED, 0.4), actuator="bleed_opening",
                 measurement="p_c")


def test_lead_lag_has_its_dc_and_high_frequency_gains():
    ctrl = sc.lead_lag(2e-4, zero=5.0, pole=50.0, measurement="p_2", actuator="bleed_opening",
                       setpoint=1.6e5, bias=0.1)
    k = ctrl.system
    assert k(0.0) == pytest.approx(2e-4, rel=1e-12)
    assert abs(k(1j * 1e7)) == pytest.approx(2e-4 * 50.0 / 5.0, rel=1e-5)


@pytest.mark.slow
def test_pi_removes_the_offset_that_p_control_leaves(rigs):
    # On the stable side of the map (throttle 0.5) closing the bleed raises p_2. (Left of
    # the surge line the static gain changes sign: less bleed, less compressor flow, less
    # pressure on the positive-slope branch; the plant has a right-half-plane zero there,
    # and integral action on p_2 would drift the wrong way.)
    rig = rigs["greitzer"]
    op = rig.equilibrium(SPEED, 0.5, bleed_opening=0.1)
    target = op.p_2 + 300.0
    p_only = sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=target,
                             bias=0.1)
    with_i = sc.pi_controller(1e-4, 1e-4, measurement="p_2", actuator="bleed_opening",
                              setpoint=target, bias=0.1)
    ends = [rig.simulate(60.0, SPEED, 0.5, bleed_opening=0.1, controller=c).outputs[2][-1]
            for c in (p_only, with_i)]
    # P settles where bias + K e balances the load: measured 139 Pa short of the target; the
    # integrator drives the error to zero (< 1e-6 Pa after 60 s).
    assert abs(ends[0] - target) > 100.0
    assert abs(ends[1] - target) < 1e-3


def test_the_gain_range_is_finite_and_says_where_the_scan_ended(rigs):
    """It returned inf where the loop was still stable at the largest scanned gain (and
    analyse_loop then refused the geometric middle): open loop stable, the range starts at
    k = 0; a scan that ends inside the range returns its end, with a warning."""
    from compressor_control import ApproximationWarning

    rig = rigs["coupled"]
    stable_op = rig.equilibrium(SPEED, 0.5, bleed_opening=0.1)  # right of the surge line
    lo, hi = sc.stable_gain_range(rig, stable_op, actuator="bleed_opening", measurement="p_2")
    assert lo == 0.0 and 0 < hi < math.inf
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    full = sc.stable_gain_range(rig, op, actuator="bleed_opening", measurement="p_2")
    inside = np.geomspace(1.1 * full[0], 0.9 * full[1], 20)
    with pytest.warns(ApproximationWarning, match="still stable at the scan's end"):
        short = sc.stable_gain_range(rig, op, actuator="bleed_opening", measurement="p_2",
                                     gains=inside)
    assert short == (inside[0], inside[-1])


@pytest.mark.parametrize("form", ["tf", "ss"])
def test_a_sampled_controller_is_never_read_as_continuous(form):
    """A ct.c2d PI as a TransferFunction was converted to a continuous StateSpace (its pole at
    z = 1 became s = +1); as a StateSpace it was refused. Both are sampled controllers now:
    the law the kernel steps has the sample period and the discrete matrices."""
    pi = ct.tf([1e-4, 1e-6], [1.0, 0.0], inputs="p_2", outputs="bleed_opening")
    sampled = ct.c2d(pi, 0.01, method="tustin")
    sampled = ct.ss(sampled) if form == "ss" else sampled
    ctrl = sc.FeedbackController(sampled, setpoint={"p_2": 1e5}, bias=0.1)
    law = ctrl._law()
    assert ctrl.sample_time == law.sample_time == 0.01
    np.testing.assert_allclose(np.linalg.eigvals(law.A), 1.0)  # the integrator at z = 1
