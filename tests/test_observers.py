"""The circle-criterion mass-flow observer: its convergence result, its error over deep
surge cycles, a controller on its estimate, and what it refuses."""

import dataclasses

import control as ct
import numpy as np
import pytest

from compressor_control import (
    Actuator,
    ApproximationWarning,
    ConvergenceError,
    ParameterError,
    Volume,
)
from compressor_control import surge_control as sc
from compressor_control.analysis import flow_reversals
from compressor_control.rigs import van_helvoirt_2007 as van_helvoirt_2007_rig
from compressor_control.surge_control.observers import MEASURED

SPEED = 15723.0
SURGE = 0.251  # the paper's deep-surge throttle at 15,723 rev/min


def _record(rig, op, T, t_final, throttle=SURGE):
    """Samples every T of an open-loop run from ``op`` into deep surge, as the loop hands
    them (by name), and the true m_c."""
    t = np.arange(round(t_final / T) + 1) * T
    res = rig.simulate(t, SPEED, throttle, initial_state=op)
    y = {name: np.asarray(res.outputs[k]) for k, name in enumerate(res.output_labels)}
    samples = [{name: y[name][k] for name in y} | {"speed": SPEED, "throttle_position": throttle}
               for k in range(t.size)]
    return t, samples, y["m_c"]


def _estimates(observer, samples, start):
    state = observer.loop_state(start, samples[0])
    m_hat = [observer.loop_estimates(state)["m_c"]]
    for sample in samples[1:]:
        state = observer.loop_step(state, sample)
        m_hat.append(observer.loop_estimates(state)["m_c"])
    return np.array(m_hat)


@pytest.fixture(scope="module")
def surge_op(coupled):
    return coupled.equilibrium(SPEED, 0.30)


def test_without_a_line_the_error_decays_at_least_at_the_guaranteed_rate(greitzer):
    """Greitzer's model, p_2 measured: |e(t)| <= |e(0)| exp(-slowest t) through deep surge
    cycles (the reduced-order observer's error equation is scalar, its chord slopes in the
    sector), up to the sampling's floor: the measurements are interpolated linearly
    between samples, an error of O(T²) (ratio 4.0 at T halved, measured)."""
    op = greitzer.equilibrium(SPEED, 0.30)
    observer = sc.mass_flow_observer(greitzer, op, dt=1e-3, p_2_rate_noise=1e4)
    assert 20.0 < observer.slowest < 22.0  # sqrt(a² + (c²/V)² q/r) = 20.95/s
    t, samples, m_c = _record(greitzer, op, 1e-3, 3.0)
    error = np.abs(_estimates(observer, samples, op.m_dot + 1.0) - m_c)
    assert np.ptp(m_c) > 7.0 and m_c.min() < -1.5  # deep surge: the flow reverses
    floor = 3e-5 * np.ptp(m_c)  # measured 1.7e-5 of it at 1 ms
    assert np.all(error <= 1.0 * np.exp(-observer.slowest * t) + floor)
    assert np.max(error[t > 1.0]) > 0.1 * floor  # the floor is the sampling's, not zero
    half = sc.mass_flow_observer(greitzer, op, dt=5e-4, p_2_rate_noise=1e4)
    t2, samples2, m_c2 = _record(greitzer, op, 5e-4, 3.0)
    late = np.max(np.abs(_estimates(half, samples2, op.m_dot + 1.0) - m_c2)[t2 > 1.0])
    assert 3.0 < np.max(error[t > 1.0]) / late < 5.0


def test_with_the_line_the_error_stays_small_over_deep_surge_cycles(coupled, surge_op):
    """The coupled rig (exact delays) in deep surge, p_c and p_2 measured at 1 kHz, the
    observer (Padé-8 line) started 1 kg/s off: after 0.2 s within 2e-5 of m_c's
    peak-to-peak over three cycles (measured 3.5e-6: the Padé line's error); the Kalman
    estimator of the same point, linear, is off by 63 % of it (asserted: a fifth)."""
    observer = sc.mass_flow_observer(coupled, surge_op, dt=1e-3)
    assert observer.slowest > 10.0  # the model line's own pole, 18.1/s
    t, samples, m_c = _record(coupled, surge_op, 1e-3, 6.0)
    error = np.abs(_estimates(observer, samples, surge_op.m_dot + 1.0) - m_c)
    assert flow_reversals_in(m_c) >= 3
    assert np.max(error[t > 0.2]) < 2e-5 * np.ptp(m_c)
    kalman = sc.kalman_estimator(coupled, surge_op, measurements=["p_c", "p_2"], dt=1e-3,
                                 process_noise={"throttle_opening": 1e-6},
                                 sensor_noise={"p_c": 1.0, "p_2": 1.0})
    x, linear = np.zeros(kalman.model.nstates), []
    for sample in samples:
        linear.append(kalman.estimate(x)[0])
        x = kalman.advance(x, [sample["p_c"], sample["p_2"]], [SPEED, SURGE])
    assert np.max(np.abs(np.array(linear) - m_c)[t > 0.2]) > 0.2 * np.ptp(m_c)


def flow_reversals_in(m_c):
    return int(np.sum((m_c[:-1] > 0) & (m_c[1:] <= 0)))


def test_the_python_control_system_is_the_same_observer(coupled, surge_op):
    """ct.input_output_response of :attr:`system` (RK45 at rtol 1e-10, inputs linearly
    interpolated as the sampled form does) against the sampled form's RK4 at 1 ms: within
    1e-6 of m_c's peak-to-peak (RK4's error at two steps per ms, measured 1.0e-7)."""
    observer = sc.mass_flow_observer(coupled, surge_op, dt=1e-3)
    t, samples, m_c = _record(coupled, surge_op, 1e-3, 1.0)
    sampled = _estimates(observer, samples, surge_op.m_dot)
    u = np.array([observer.measured(s) for s in samples]).T
    w0 = observer.initial_state(surge_op.m_dot, u[:, 0])
    res = ct.input_output_response(observer.system, t, u, w0, solve_ivp_method="RK45",
                                   solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-10})
    assert list(observer.system.input_labels) == list(MEASURED)
    np.testing.assert_allclose(res.outputs[0], sampled, rtol=0, atol=1e-6 * np.ptp(m_c))


class Logged(sc.ObserverController):
    """Logs (t, m_c_hat, m_c) at each sample."""

    def reset(self):
        super().reset()
        self.log = []

    def update(self, t, outputs):
        command = super().update(t, outputs)
        self.log.append((t, self.current_estimates()["m_c"], outputs["m_c"]))
        return command


def test_a_controller_on_the_estimate_recovers_from_deep_surge_as_on_a_measured_flow(
        bleed_rig, bleed_op):
    """The bleed rig with a valve fast both ways (5/s, an active-surge valve): P on
    m_c_hat (-10 per kg/s, 1 kHz) switched on in deep surge at 6 s. No reversal after 7 s,
    the estimate within 1e-3 kg/s of the flow from 7 s (measured 2.4e-4), and the rig's
    m_c within 1e-2 kg/s of the same law on a measured m_c (compiled in the kernel) at every
    output (measured 5.0e-3: the estimate starts at the point's flow, ~1 kg/s off), its
    swing shrinking (the loop's linear decay is slow, -0.26/s). With the anti-surge valve
    (closing at 0.1/s) the same law ends in a limit cycle without reversal: the closing
    rate limit takes hold once the command is 0.002 (rate x lag) below the position, far
    inside what the linear analysis assumes."""
    fast = dataclasses.replace(bleed_rig, actuators={"bleed_opening": Actuator(
        time_constant=0.02, opening_rate=5.0, closing_rate=5.0)})
    start = bleed_rig.equilibrium(SPEED, 0.31, bleed_opening=0.1)
    ctrl = Logged(sc.mass_flow_observer(fast, bleed_op, dt=1e-3), {"m_c": -10.0},
                  actuator="bleed_opening", bias=0.1, start_time=6.0)
    res = fast.simulate(18.0, SPEED, 0.30, bleed_opening=0.1, controller=ctrl,
                        initial_state=start)
    reversals = flow_reversals(res).to_reverse
    assert np.sum(reversals < 6.0) >= 1 and np.sum(reversals > 7.0) == 0
    t, m_hat, m_c = np.array(ctrl.log).T
    assert np.max(np.abs(m_hat - m_c)[t > 7.0]) < 1e-3
    measured = sc.proportional(-10.0, measurement="m_c", actuator="bleed_opening",
                               setpoint=bleed_op.m_dot, bias=0.1, dt=1e-3, start_time=6.0)
    same = fast.simulate(18.0, SPEED, 0.30, bleed_opening=0.1, controller=measured,
                         initial_state=start)
    assert np.max(np.abs(res.outputs[0] - same.outputs[0])) < 1e-2
    swing = [np.ptp(res.outputs[0][(res.time >= a) & (res.time < a + 2.0)]) for a in (10, 16)]
    assert swing[1] < 0.25 * swing[0]
    with pytest.warns(ApproximationWarning, match="beyond the largest measured flow"):
        slow = bleed_rig.simulate(30.0, SPEED, 0.30, bleed_opening=0.1, controller=measured,
                                  initial_state=start)  # its recovery overshoots the map
    late = slow.time > 25.0
    assert np.sum(flow_reversals(slow).to_reverse > 7.0) == 0
    assert np.ptp(slow.outputs[0][late]) > 0.3  # measured 0.47 kg/s


def test_a_gain_failing_the_circle_criterion_is_refused(coupled, surge_op):
    """Weights that trust the plenum's rate and the line little give an injection whose
    P(jω) has a negative real part (measured -6.7e-8 near the line's resonance): no
    convergence result, refused."""
    with pytest.raises(ConvergenceError, match="circle criterion"):
        sc.mass_flow_observer(coupled, surge_op, flow_noise=1e-4, line_noise=1e-2,
                              p_2_rate_noise=1e-2)


@pytest.mark.parametrize(("options", "name"), [
    ({"dt": 0.0}, "dt"), ({"flow_noise": -1.0}, "flow_noise"),
    ({"p_2_rate_noise": 0.0}, "p_2_rate_noise"), ({"speeds": [-1.0]}, "speeds"),
    ({"pade_order": 0}, "pade_order"),
])
def test_bad_observer_options_are_refused_by_name(coupled, surge_op, options, name):
    with pytest.raises(ParameterError, match=f"^{name}"):
        sc.mass_flow_observer(coupled, surge_op, **options)


def test_rigs_it_cannot_observe_and_bad_controllers_are_refused(coupled, surge_op):
    line = coupled.pipeline
    chain = dataclasses.replace(coupled, pipeline=[line, Volume(2.0, coupled.sound_speed),
                                                   line])
    with pytest.raises(ParameterError, match="^system"):
        sc.mass_flow_observer(chain, surge_op)
    with pytest.raises(ParameterError, match="^op"):
        sc.mass_flow_observer(coupled, 0.3)
    continuous = sc.mass_flow_observer(coupled, surge_op)
    with pytest.raises(ParameterError, match="^estimator"):
        sc.ObserverController(continuous, {"m_c": -1.0}, actuator="bleed_opening", bias=0.1)
    sampled = sc.mass_flow_observer(coupled, surge_op, dt=1e-3)
    with pytest.raises(ParameterError, match=r"^outputs: .*\['throttle_position or "
                                             r"throttle_command'\]"):
        sampled.measured({"p_c": 1.6e5, "p_2": 1.6e5, "speed": SPEED})
    with pytest.raises(ParameterError, match="^gains"):
        sc.ObserverController(sampled, np.ones(3), actuator="bleed_opening", bias=0.1)
    with pytest.raises(ParameterError, match="^gains"):
        sc.ObserverController(sampled, {"p_2": 1.0}, actuator="bleed_opening", bias=0.1)


def test_the_drive_torque_on_the_estimate_decays_as_the_analysis_of_the_measured_law():
    """A free rotor at throttle 0.30, P from m_c_hat to the drive torque at 1 kHz (the
    gain in the middle of the measured law's sampled window): after a
    small throttle pulse p_2 decays at the rate the analysis gives the law on a measured
    m_c (-0.254/s; within 0.03/s): the estimate is the flow to 1e-5."""
    from compressor_control import Rotor, piecewise_linear

    rig = dataclasses.replace(van_helvoirt_2007_rig(), rotor=Rotor(0.5, tip_radius=0.15))
    op = rig.equilibrium(SPEED, 0.30)
    gain = -17245.0
    law = ct.ss([], [], [], [[gain]], 1e-3, inputs=["m_c"], outputs=["drive_torque"])
    measured = sc.FeedbackController(law, {"m_c": op.m_dot}, op.drive_torque,
                                     anti_windup=False)
    rate = np.log(sc.analyse_loop(rig, op, measured).spectral_radius) / 1e-3
    ctrl = Logged(sc.mass_flow_observer(rig, op, dt=1e-3), {"m_c": gain},
                  actuator="drive_torque", bias=op.drive_torque)
    pulse = piecewise_linear([0.0, 0.1, 0.11, 0.2, 0.21], [0.30, 0.30, 0.301, 0.301, 0.30])
    res = rig.simulate(6.0, SPEED, pulse, controller=ctrl, initial_state=op,
                       drive_torque=op.drive_torque)
    _, m_hat, m_c = np.array(ctrl.log).T
    assert np.max(np.abs(m_hat - m_c)) < 1e-5  # 2.8e-6 at the pulse's corners
    y, t = np.abs(res.outputs[res.output_labels.index("p_2")] - op.p_2), res.time
    decay = np.log(np.max(y[(t > 4) & (t < 5)]) / np.max(y[(t > 1) & (t < 2)])) / 3.0
    assert rate < 0 and abs(decay - rate) < 0.03


def test_a_torque_on_the_estimate_is_not_clamped_like_an_opening(coupled):
    """The command is bias + g (m_c_hat - m_c at the point), as it is: a torque may be
    negative or far above 1 N·m (a valve's opening is clamped to [0, 1])."""
    from compressor_control import Rotor

    rig = dataclasses.replace(coupled, rotor=Rotor(0.5, tip_radius=0.15))
    op = rig.equilibrium(SPEED, 0.30)
    outputs = {"p_c": op.p_c, "p_2": op.p_2, "speed": SPEED, "throttle_command": 0.30}
    ctrl = sc.ObserverController(sc.mass_flow_observer(rig, op, dt=1e-3), {"m_c": -1e4},
                                 actuator="drive_torque", bias=op.drive_torque,
                                 setpoint={"m_c": op.m_dot + 0.5})
    assert ctrl.update(0.0, outputs) == pytest.approx(op.drive_torque + 5e3, rel=1e-9)
    ctrl = sc.ObserverController(sc.mass_flow_observer(rig, op, dt=1e-3), {"m_c": 1e4},
                                 actuator="drive_torque", bias=op.drive_torque,
                                 setpoint={"m_c": op.m_dot + 0.5})
    assert ctrl.update(0.0, outputs) == pytest.approx(op.drive_torque - 5e3, rel=1e-9)
