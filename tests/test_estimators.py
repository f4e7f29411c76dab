"""Controllers computed in Python at their samples, the Kalman estimator of the mass flow
from p_2, and LQG control on it."""

import dataclasses
import math

import control as ct
import numpy as np
import pytest

from compressor_control import ParameterError, piecewise_linear
from compressor_control import surge_control as sc
from compressor_control.analysis import flow_reversals
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0
PULSE = piecewise_linear([0.0, 0.1, 0.11, 0.2, 0.21], [0.30, 0.30, 0.301, 0.301, 0.30])


@pytest.fixture(scope="session")
def rig(bleed_rig):
    return bleed_rig


@pytest.fixture(scope="session")
def op(bleed_op):
    return bleed_op


@pytest.fixture(scope="module")
def estimator(rig, op):
    return sc.kalman_estimator(rig, op, measurements=["p_2"], dt=0.01,
                               process_noise={"throttle_opening": 1e-6},
                               sensor_noise={"p_2": 1.0})


class Schedule(sc.SampledController):
    """Returns 0.1 + 1e-3 k at sample k and logs what it was handed."""

    def reset(self):
        self.log = []

    def update(self, t, outputs):
        self.log.append((t, outputs["p_2"], outputs["bleed_command"]))
        return 0.1 + 1e-3 * (len(self.log) - 1)


def test_a_python_controller_gets_each_sample_and_its_command_is_held(rig, op):
    T, d = 0.02, 0.005
    ctrl = Schedule(actuator="bleed_opening", sample_time=T, computation_delay=d)
    k = np.arange(50)
    times = np.sort(np.concatenate([k * T, k * T + d + 0.5 * T]))
    res = rig.simulate(times, SPEED, PULSE, bleed_opening=0.1, controller=ctrl,
                       initial_state=op)
    log = np.array(ctrl.log)
    np.testing.assert_array_equal(log[:50, 0], k * T)  # every sample, at its instant
    p_2 = res.outputs[res.output_labels.index("p_2")]
    np.testing.assert_allclose(log[:50, 1], p_2[np.isin(times, k * T)], rtol=1e-14)
    command = res.outputs[res.output_labels.index("bleed_command")]
    np.testing.assert_allclose(command[np.isin(times, k * T + d + 0.5 * T)], 0.1 + 1e-3 * k,
                               rtol=0, atol=1e-15)
    # Handed the command held so far: the previous sample's once the delay has passed.
    np.testing.assert_allclose(log[1:50, 2], 0.1 + 1e-3 * k[:-1], atol=1e-15)
    again = rig.simulate(times, SPEED, PULSE, bleed_opening=0.1, controller=ctrl,
                         initial_state=op)  # reset() before each run: the same run
    np.testing.assert_array_equal(again.outputs, res.outputs)


def test_the_kalman_estimate_of_the_mass_flow_from_p_2_converges(rig, op, estimator):
    """A closed-loop record (P on p_2) that starts at the equilibrium of throttle 0.31,
    estimated from p_2 and the plant inputs by the estimator of the point at 0.30 started
    there: within 3 % of the mass-flow excursion after 2 s (measured 1.6 %)."""
    start = rig.equilibrium(SPEED, 0.31, bleed_opening=0.1)
    ctrl = sc.proportional(1.0836e-4, measurement="p_2", actuator="bleed_opening",
                           setpoint=op.p_2, bias=0.1)
    times = np.arange(601) * 0.01
    res = rig.simulate(times, SPEED, PULSE, bleed_opening=0.1, controller=ctrl,
                       initial_state=start)
    y = {name: np.asarray(res.outputs[k]) for k, name in enumerate(res.output_labels)}
    x, m_hat = np.zeros(estimator.model.nstates), []
    for k in range(times.size):
        m_hat.append(estimator.estimate(x)[estimator.estimates.index("m_c")])
        inputs = [SPEED, y["throttle_command"][k], y["bleed_command"][k]]
        x = estimator.advance(x, [y["p_2"][k]], inputs)
    error = np.abs(np.array(m_hat) - y["m_c"])
    excursion = np.max(np.abs(y["m_c"] - op.m_dot))
    assert error[0] > 0.5 * excursion  # it starts wrong
    assert np.max(error[times >= 2.0]) < 0.03 * excursion
    # The python-control system is the same filter.
    u = np.vstack([y["p_2"], np.full(times.size, SPEED), y["throttle_command"],
                   y["bleed_command"]])
    sys_out = ct.input_output_response(estimator.system, times, u).outputs
    np.testing.assert_allclose(sys_out[estimator.estimates.index("m_c")], m_hat, rtol=1e-12)


def test_lqg_on_p_2_holds_the_point_beyond_the_surge_line(rig, op):
    """LQG from p_2 alone at 10 ms: the throttle ramped from 0.40 to 0.30 (3 % of flow
    beyond the surge line) in 3 s; it surges without control. Measured: no reversal,
    p_c on the equilibrium to 4e-7 Pa after 20 s, m_c_hat = m_c to 2e-10 kg/s."""
    ctrl = sc.lqg_controller(rig, op, actuator="bleed_opening", measurements=["p_2"],
                             dt=0.01, process_noise={"throttle_opening": 1e-6},
                             sensor_noise={"p_2": 1.0}, weights={"m_c": 1.0})
    M = ctrl.estimator.model
    b = np.asarray(M.B)[:, [M.input_labels.index("bleed_opening")]]
    closed = np.asarray(M.A) + b @ ctrl.gain[None, :]
    assert np.max(np.abs(np.linalg.eigvals(closed))) < 1.0
    ramp = piecewise_linear([0.0, 3.0], [0.40, 0.30])
    start = rig.equilibrium(SPEED, 0.40, bleed_opening=0.1)
    res = rig.simulate(20.0, SPEED, ramp, bleed_opening=0.1, controller=ctrl,
                       initial_state=start)
    assert flow_reversals(res).to_reverse.size == 0
    assert abs(res.outputs[1][-1] - op.p_c) < 1.0
    assert abs(ctrl.current_estimates()["m_c"] - res.outputs[0][-1]) < 1e-6
    uncontrolled = rig.simulate(20.0, SPEED, ramp, bleed_opening=0.1, initial_state=start)
    assert flow_reversals(uncontrolled).to_reverse.size > 5


def test_observer_controller_on_named_estimates(op, estimator):
    ctrl = sc.ObserverController(estimator, {"m_c": -5.0}, actuator="bleed_opening", bias=0.1,
                                 setpoint={"m_c": op.m_dot + 0.1})
    # At the operating point the command is bias - 5 (m_c - setpoint) = 0.1 + 0.5.
    assert math.isclose(ctrl.update(0.0, {"p_2": op.p_2, "throttle_command": 0.3,
                                          "speed": SPEED}), 0.6)


@pytest.mark.parametrize(("build", "name"), [
    (lambda est: sc.ObserverController(est, {"q": 1.0}, actuator="bleed_opening", bias=0.1),
     "gains"),
    (lambda est: sc.ObserverController(est, np.ones(3), actuator="bleed_opening", bias=0.1),
     "gains"),
    (lambda est: sc.ObserverController(est, {"m_c": 1.0}, actuator="ccv_opening", bias=0.1),
     "actuator"),
    (lambda est: Schedule(actuator="bleed_opening", sample_time=0.0), "sample_time"),
])
def test_bad_estimator_controllers_are_refused_by_name(estimator, build, name):
    with pytest.raises(ParameterError, match=f"^{name}"):
        build(estimator)


@pytest.mark.parametrize(("options", "name"), [
    ({"measurements": ["q"]}, "measurements"),
    ({"process_noise": {"throttle_opening": -1.0}}, r"process_noise\['throttle_opening'\]"),
    ({"sensor_noise": {"p_c": 1.0}}, "sensor_noise"),
    ({"dt": -0.1}, "dt"),
])
def test_bad_estimators_are_refused_by_name(rig, op, options, name):
    given = {"measurements": ["p_2"], "process_noise": {"throttle_opening": 1e-6},
             "sensor_noise": {"p_2": 1.0}, "dt": 0.01, **options}
    with pytest.raises(ParameterError, match=f"^{name}"):
        sc.kalman_estimator(rig, op, **given)


def test_a_python_controller_returning_nan_is_named(rig, op):
    class Broken(sc.SampledController):
        def update(self, t, outputs):
            return math.nan

    with pytest.raises(ParameterError, match="^controller: update.. returned nan"):
        rig.simulate(0.1, SPEED, 0.3, bleed_opening=0.1, initial_state=op,
                     controller=Broken(actuator="bleed_opening", sample_time=0.01))


def test_a_sampled_controller_on_the_drive_torque_is_what_its_analysis_says():
    """A free rotor (J = 0.5 kg m²) at throttle 0.30, beyond the surge line: a P law from
    m_c to the drive torque sampled at 1 ms. Inside its sampled window (measured -12,290 to
    -24,199 N·m per kg/s) the analysis's decay rate ln max abs(z) / T is the nonlinear
    loop's after a small throttle pulse (measured -0.254 against -0.252 per s), with the
    torque held within 3 % of the operating torque; below the window the loop grows."""
    from compressor_control import Rotor

    rig = dataclasses.replace(van_helvoirt_2007(pipeline=True),
                              rotor=Rotor(0.5, tip_radius=0.15))
    op = rig.equilibrium(SPEED, 0.30)
    lo, hi = sc.stable_gain_range(rig, op, actuator="drive_torque", measurement="m_c",
                                  sample_time=0.001, gains=-np.geomspace(10.0, 1e6, 300))
    assert -2e4 < lo < -1e4 and -3e4 < hi < -2e4
    for gain, seconds in ((-17245.0, 10.0), (-8000.0, 8.0)):
        K = ct.ss([], [], [], [[gain]], 0.001, inputs=["m_c"], outputs=["drive_torque"])
        ctrl = sc.FeedbackController(K, {"m_c": op.m_dot}, op.drive_torque, anti_windup=False)
        analysis = sc.analyse_loop(rig, op, ctrl)
        res = rig.simulate(seconds, SPEED, PULSE, controller=ctrl, initial_state=op,
                           drive_torque=op.drive_torque)
        y = res.outputs[res.output_labels.index("p_2")] - op.p_2
        t = res.time
        late = (t > seconds - 2.0) & (t < seconds - 1.0)
        grown = np.max(np.abs(y[late])) / np.max(np.abs(y[(t > 1) & (t < 2)]))
        assert (grown < 1.0) == analysis.stable
        if analysis.stable:
            rate = math.log(analysis.spectral_radius) / 0.001
            assert abs(math.log(grown) / (seconds - 3.0) - rate) < 0.02
            torque = res.outputs[res.output_labels.index("torque_command")]
            assert np.max(np.abs(torque - op.drive_torque)) < 0.03 * op.drive_torque


def test_the_drive_torque_needs_a_sampled_controller_and_a_rotor(rig, op):
    K = ct.ss([], [], [], [[-1e4]], inputs=["m_c"], outputs=["drive_torque"])
    with pytest.raises(ParameterError, match="^actuator: drive_torque is commanded by a "
                                             "sampled"):
        sc.FeedbackController(K, {"m_c": 3.0}, 100.0, anti_windup=False)
    sampled = ct.ss([], [], [], [[-1e4]], 0.001, inputs=["m_c"], outputs=["drive_torque"])
    with pytest.raises(ParameterError, match="^anti_windup: "):
        sc.FeedbackController(sampled, {"m_c": 3.0}, 100.0)
    ctrl = sc.FeedbackController(sampled, {"m_c": 3.0}, 100.0, anti_windup=False)
    with pytest.raises(ParameterError, match="^controller: drives drive_torque, but the "
                                             "system has no Rotor"):
        rig.simulate(0.1, SPEED, 0.3, bleed_opening=0.1, controller=ctrl, initial_state=op)
