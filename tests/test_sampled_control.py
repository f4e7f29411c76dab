"""Sampled controllers: simulated with a zero-order hold and a computation delay, analysed
with the plant as they see it, never read as continuous."""

import dataclasses
import itertools
import math

import control as ct
import numpy as np
import pytest

from compressor_control import ParameterError, piecewise_linear
from compressor_control import surge_control as sc
from compressor_control.config import RunSettings, load_config, same_rig, save_rig
from compressor_control.surge_control.sampled_loop import discretize

SPEED = 15723.0
#: The geometric middle of the continuous P window [5.41e-5, 2.17e-4] per Pa at this point.
MIDDLE = 1.0836e-4
PULSE = piecewise_linear([0.0, 0.1, 0.11, 0.2, 0.21], [0.30, 0.30, 0.301, 0.301, 0.30])


@pytest.fixture(scope="session")
def rig(bleed_rig):
    return bleed_rig


@pytest.fixture(scope="session")
def op(bleed_op):
    return bleed_op


def sampled_p(gain, op, dt, delay=0.0):
    return sc.proportional(gain, measurement="p_2", actuator="bleed_opening", setpoint=op.p_2,
                           bias=0.1, dt=dt, computation_delay=delay)


def p_2(response, op):
    return response.outputs[response.output_labels.index("p_2")] - op.p_2


def test_commands_are_the_sampled_law_held_from_the_computation_delay(rig, op):
    """A Tustin PI at 20 ms, 7 ms of computation delay: the kernel's command between
    t_k + d and t_k+1 + d is u[k] = bias + C x[k] + D e[k] of p_2 sampled at t_k, its state
    advanced by x[k+1] = A x[k] + B e[k], computed here by hand from the record's p_2."""
    T, d, n = 0.02, 0.007, 100
    ctrl = sc.pi_controller(2e-5, 4e-5, measurement="p_2", actuator="bleed_opening",
                            setpoint=op.p_2, bias=0.1, dt=T, computation_delay=d)
    K = ctrl.system
    assert K.dt == T and np.allclose(K.A, 1.0)  # the integrator at z = 1, not s = +1
    samples = np.arange(n) * T
    holds = samples + d + 0.5 * T
    times = np.sort(np.concatenate([samples, holds]))
    res = rig.simulate(times, SPEED, PULSE, bleed_opening=0.1, controller=ctrl,
                       initial_state=op)
    e = p_2(res, op)[np.isin(times, samples)]
    command = res.outputs[res.output_labels.index("bleed_command")]
    x, expected = np.zeros(K.nstates), []
    for e_k in e:
        expected.append(0.1 + (K.C @ x + K.D[:, 0] * e_k)[0])
        x = K.A @ x + K.B[:, 0] * e_k
    held = command[np.isin(times, holds)]
    # p_2 at a sample is the kernel's own sample (a step ends there): rounding only.
    np.testing.assert_allclose(held, expected, rtol=0, atol=1e-12)
    assert np.ptp(expected) > 1e-4  # the pulse moved the command


def test_a_1_khz_loop_follows_the_continuous_loop(rig, op):
    continuous = sc.proportional(MIDDLE, measurement="p_2", actuator="bleed_opening",
                                 setpoint=op.p_2, bias=0.1)
    ref = p_2(rig.simulate(6.0, SPEED, PULSE, bleed_opening=0.1, controller=continuous,
                           initial_state=op), op)
    fast = p_2(rig.simulate(6.0, SPEED, PULSE, bleed_opening=0.1,
                            controller=sampled_p(MIDDLE, op, 0.001), initial_state=op), op)
    rms = math.sqrt(np.mean((fast - ref) ** 2)) / math.sqrt(np.mean(ref**2))
    # The requirement is 2 %; the hold's mean lag T/2 = 0.5 ms against the loop's ~1 s decay
    # and 0.18 s line period: measured 0.32 %.
    assert rms < 0.02


def test_sampled_runs_keep_fourth_order_under_step_halving(rig, op):
    """The sample and command instants are steps' ends, echoed along the line: halving the
    step divides the error by at least 16 (RK4), read at the sample instants. Measured
    (τ/16 to τ/128): 34 and 113, faster than 16 while the coarse steps' stencils are cut
    short by kinks this dense (one each 10 ms and another 2.5 ms after it)."""
    ctrl = sampled_p(MIDDLE, op, 0.01, 0.0025)
    times = np.arange(151) * 0.01
    runs = [p_2(rig.simulate(times, SPEED, PULSE, bleed_opening=0.1, controller=ctrl,
                             initial_state=op, max_step=rig.pipeline.tau / n), op)
            for n in (16, 32, 64, 128)]
    errors = [np.max(np.abs(a - b)) for a, b in itertools.pairwise(runs)]
    assert errors[0] / errors[1] > 14.0 and errors[1] / errors[2] > 14.0


def test_discretisation_with_a_fractional_computation_delay_is_the_closed_form():
    """G = b/(s + a), T, d = m T + δ: x[k+1] = e^{-aT} x[k] + b (1 - e^{-a(T-δ)})/a u[k-m] +
    b e^{-a(T-δ)} (1 - e^{-aδ})/a u[k-m-1]; the response to a unit pulse shows it."""
    a, b, T = 3.0, 2.0, 0.1
    for m, frac in ((0, 0.0), (0, 0.03), (1, 0.0), (2, 0.07)):
        Gd = discretize(ct.ss([[-a]], [[b]], [[1.0]], [[0.0]]), T, m * T + frac)
        phi = math.exp(-a * T)
        late = b * (1 - math.exp(-a * (T - frac))) / a
        early = b * math.exp(-a * (T - frac)) * (1 - math.exp(-a * frac)) / a
        u = np.zeros(8)
        u[0] = 1.0
        h = ct.forced_response(Gd, np.arange(8) * T, u).outputs
        expected = np.zeros(8)  # y[k] = x[k] after u = (1, 0, 0, ...)
        for k in range(1, 8):
            expected[k] = phi * expected[k - 1] + late * (k - 1 == m) + early * (k - 1 == m + 1)
        np.testing.assert_allclose(h, expected, rtol=1e-12, atol=1e-15)


def test_the_sampled_plant_is_the_exact_lines_aliasing_sum(rig, op):
    """The discretised Padé-16 plant against the exact-delay plant's sampled frequency
    response G_d(e^{jωT}) = (1 - e^{-jωT})/T Σ_k G(jω_k) e^{-jω_k d}/(jω_k), ω_k = ω + 2πk/T
    (exact delays, no Padé). G falls as 1/ω² (actuator lag, plenum), so the sum's tail beyond
    |k| = K is O(1/K²): the sums to K = 2000 and 4000 differ by < 1e-6 of the value."""
    T, d = 0.03, 0.03
    exact = sc.plant(rig, op, actuator="bleed_opening", measurement="p_2", delay="exact")
    omega = np.array([0.5, 5.0, 30.0, 80.0])

    def aliased(K):
        k = np.arange(-K, K + 1)
        w = omega[:, None] + 2 * np.pi * k[None, :] / T
        G = exact(1j * w.ravel())[0, 0].reshape(w.shape)  # the delays exact
        return (1 - np.exp(-1j * omega * T)) / T * np.sum(G * np.exp(-1j * w * d) / (1j * w),
                                                          axis=1)

    reference = aliased(4000)
    assert np.max(np.abs(aliased(2000) - reference) / np.abs(reference)) < 1e-6
    errors = {}
    for order in (8, 16):
        Gd = discretize(sc.plant(rig, op, actuator="bleed_opening", measurement="p_2",
                                 pade_order=order), T, d)
        errors[order] = np.abs(Gd(np.exp(1j * omega * T)) - reference) / np.abs(reference)
    # Padé-16 against the exact line, measured: 1e-7, 5e-7, 3e-6 up to 30 rad/s; 1.5e-4 at
    # 80 rad/s, near the Nyquist frequency 105 rad/s, where the aliases (|ω_k| > 100 rad/s)
    # are where a Padé form departs from e^{-sτ}; it falls with the order.
    assert np.all(errors[16][:3] < 1e-5) and errors[16][3] < 5e-4
    assert np.all(errors[16] < errors[8])


@pytest.mark.parametrize("T", [0.001, 0.01, 0.03, 0.06])
def test_sampled_verdicts_are_what_the_nonlinear_loop_does(rig, op, T):
    """P at 0.3, 0.7, 1 and 3 x the continuous window's middle, sampled every T with a
    computation delay of one sample: the analysis's growth rate ln max abs(z) / T against the
    nonlinear loop's after a small throttle pulse (its peak p_2 over 8-9 s against 1-2 s).
    Measured at 30 and 60 ms: 3 x is stable (the hold and the delay move the line mode's
    edge up to the static one, 3.8 x), at 1 and 10 ms it is not."""
    for factor in (0.3, 0.7, 1.0, 3.0):
        ctrl = sampled_p(factor * MIDDLE, op, T, T)
        analysis = sc.analyse_loop(rig, op, ctrl)
        assert not analysis.disagreeing
        rate = math.log(analysis.spectral_radius) / T
        y = p_2(rig.simulate(10.0, SPEED, PULSE, bleed_opening=0.1, controller=ctrl,
                             initial_state=op), op)
        t = np.linspace(0.0, 10.0, y.size)
        grown = np.max(np.abs(y[(t > 8) & (t < 9)])) / np.max(np.abs(y[(t > 1) & (t < 2)]))
        assert (grown < 1.0) == analysis.stable
        if rate < 0.3:  # linear (a faster growing loop's valve saturates): the rate to
            assert abs(math.log(grown) / 7.0 - rate) < 0.05  # 0.05/s, measured <= 0.03


def test_sampled_gain_window_and_locus(rig, op):
    lo, hi = sc.stable_gain_range(rig, op, actuator="bleed_opening", measurement="p_2",
                                  sample_time=0.03, computation_delay=0.03)
    same = sc.stable_gain_range(rig, op, controller=sampled_p(MIDDLE, op, 0.03, 0.03))
    np.testing.assert_allclose(np.array(same) * MIDDLE, (lo, hi), rtol=1e-8)  # Brent's xtol
    for k, stable in ((0.95 * lo, False), (1.05 * lo, True), (0.95 * hi, True),
                      (1.05 * hi, False)):
        assert sc.analyse_loop(rig, op, sampled_p(k, op, 0.03, 0.03)).stable == stable
    continuous = sc.stable_gain_range(rig, op, actuator="bleed_opening", measurement="p_2")
    assert hi > 1.5 * continuous[1]  # measured 3.8 x MIDDLE against 2.0 x
    locus = sc.root_locus(rig, op, actuator="bleed_opening", measurement="p_2",
                          sample_time=0.03, computation_delay=0.03,
                          gains=[0.0, 0.5 * (lo + hi), 2.0 * hi])
    radius = np.max(np.abs(locus.loci), axis=1)
    assert radius[1] < 1.0 < radius[2]


def test_io_system_of_a_sampled_controller_is_discrete(op):
    T = 0.01
    ctrl = sc.pi_controller(2e-5, 4e-5, measurement="p_2", actuator="bleed_opening",
                            setpoint=op.p_2, bias=0.1, dt=T, computation_delay=2 * T)
    io = ctrl.io_system()
    assert io.dt == T and io.nstates == 1 + 2  # the PI's state and two commands on the way
    e = np.sin(np.arange(30) * 0.7) * 100.0
    out = ct.input_output_response(io, np.arange(30) * T, op.p_2 + e).outputs
    K, x, expected = ctrl.system, np.zeros(1), []
    for e_k in e:
        expected.append(0.1 + (K.C @ x + K.D[:, 0] * e_k)[0])
        x = K.A @ x + K.B[:, 0] * e_k
    np.testing.assert_allclose(out[2:], expected[:-2], rtol=0, atol=1e-14)
    np.testing.assert_allclose(out[:2], 0.1)
    with pytest.raises(ParameterError, match="^computation_delay: .* whole number"):
        sampled_p(1e-4, op, T, 0.5 * T).io_system()


def test_a_sampled_controller_round_trips_through_a_rig_file(rig, op, tmp_path):
    ctrl = sampled_p(MIDDLE, op, 0.02, 0.005)
    run = RunSettings(1.0, SPEED, 0.3, {"bleed_opening": 0.1, "controller": ctrl})
    again = load_config(save_rig(tmp_path / "sampled.toml", rig, run))[1]
    again = again.options["controller"]
    assert again.sample_time == 0.02 and again.computation_delay == 0.005
    np.testing.assert_array_equal(again.system.D, ctrl.system.D)
    text = (tmp_path / "sampled.toml").read_text()
    broken = text.replace("sample_time = 0.02", "sample_time = -1.0")
    (tmp_path / "broken.toml").write_text(broken)
    with pytest.raises(ParameterError, match="controller.sample_time"):
        load_config(tmp_path / "broken.toml")


@pytest.mark.parametrize(("build", "name"), [
    (lambda: sc.FeedbackController(ct.ss([], [], [], [[1.0]], True, inputs=["p_2"],
                                          outputs=["bleed_opening"]), {"p_2": 1e5}),
     "system"),
    (lambda: sc.proportional(1.0, measurement="p_2", actuator="bleed_opening", setpoint=1e5,
                             bias=0.1, computation_delay=0.01), "computation_delay"),
    (lambda: sc.proportional(1.0, measurement="p_2", actuator="bleed_opening", setpoint=1e5,
                             bias=0.1, dt=0.01, computation_delay=-0.01), "computation_delay"),
    (lambda: sc.proportional(1.0, measurement="p_2", actuator="bleed_opening", setpoint=1e5,
                             bias=0.1, dt=0.0), "dt"),
])
def test_bad_sampling_is_refused_by_name(build, name):
    with pytest.raises(ParameterError, match=f"^{name}: "):
        build()


def test_check_reports_the_loop_and_where_integral_action_flips(rig, op):
    """A PI on p_2 designed at throttle 0.30 (beyond the surge line), run while the throttle
    closes from 0.5: check says its loop is stable at 0.5 and unstable at 0.30, and that the
    static gain changes sign on the way (between 0.325 and 0.30), where integral action
    winds up; a sampled P gets its period and delay and no integral warning."""
    from compressor_control.config import RunSettings
    from compressor_control.config.check import check_report

    closing = piecewise_linear([0.0, 5.0], [0.5, 0.30])
    pi = sc.pi_controller(MIDDLE, 1e-6, measurement="p_2", actuator="bleed_opening",
                          setpoint=op.p_2, bias=0.1)
    lines = check_report(rig, RunSettings(30.0, SPEED, closing,
                                          {"bleed_opening": 0.1, "controller": pi}))
    assert "controller loop at throttle 0.5 (bleed_opening 0.1): stable" in lines
    assert "controller loop at throttle 0.3 (bleed_opening 0.1): UNSTABLE" in lines
    flip = [line for line in lines if line.startswith("the static gain")]
    assert len(flip) == 1 and "between throttle 0.325 and 0.3" in flip[0]
    assert "winds up" in flip[0]
    sampled = check_report(rig, RunSettings(30.0, SPEED, closing, {
        "bleed_opening": 0.1, "controller": sampled_p(MIDDLE, op, 0.03, 0.03)}))
    assert any("sampled every 30 ms with 30 ms of computation delay" in s for s in sampled)
    assert "controller loop at throttle 0.3 (bleed_opening 0.1): stable" in sampled
    assert not any("winds up" in s for s in sampled)


def test_quantised_and_noisy_samples_are_what_the_law_sees(rig, op):
    """P at 20 ms on p_2 rounded to 50 Pa, with 20 Pa of seeded white noise: the held command
    is bias + k (Q(p_2(t_k) + n_k) - setpoint), n_k = controller.noise(...)[k]; the same
    seed gives the same run, another seed another."""
    T, k = 0.02, MIDDLE
    ctrl = sc.proportional(k, measurement="p_2", actuator="bleed_opening", setpoint=op.p_2,
                           bias=0.1, dt=T, quantization={"p_2": 50.0},
                           sensor_noise={"p_2": 20.0}, seed=3)
    n = np.arange(60)
    times = np.sort(np.concatenate([n * T, n * T + 0.5 * T]))
    res = rig.simulate(times, SPEED, PULSE, bleed_opening=0.1, controller=ctrl,
                       initial_state=op)
    p = res.outputs[res.output_labels.index("p_2")][np.isin(times, n * T)]
    noise = ctrl.noise(math.floor(times[-1] / T) + 2)[:60, 0]
    seen = np.floor((p + noise) / 50.0 + 0.5) * 50.0
    command = res.outputs[res.output_labels.index("bleed_command")][np.isin(times,
                                                                             n * T + 0.5 * T)]
    np.testing.assert_allclose(command, 0.1 + k * (seen - op.p_2), rtol=0, atol=1e-12)
    assert np.ptp(noise) > 40.0
    again = rig.simulate(times, SPEED, PULSE, bleed_opening=0.1, controller=ctrl,
                         initial_state=op)
    np.testing.assert_array_equal(again.outputs, res.outputs)
    other = dataclasses.replace(ctrl, seed=4)
    assert not np.array_equal(rig.simulate(times, SPEED, PULSE, bleed_opening=0.1,
                                           controller=other, initial_state=op).outputs,
                              res.outputs)


def test_the_antialias_low_pass_is_sampled_and_analysed(rig, op):
    """A 20 ms first-order anti-alias filter before a 10 ms P: its state (controller_x0)
    starts at p_2 and follows the filter of the recorded p_2 (an independent first-order
    recursion on a 0.1 ms record, exact for p_2 linear between its points: measured 3.8e-5
    of p_2's peak-to-peak, the record's interpolation); the commands are the law on it; and
    the analysis, with the filter in the loop, gives the nonlinear loop's decay rate after
    the pulse (-0.622 against -0.618 per s)."""
    ctrl = sc.proportional(MIDDLE, measurement="p_2", actuator="bleed_opening",
                           setpoint=op.p_2, bias=0.1, dt=0.01, antialias=0.02)
    times = np.arange(0, 100001) * 1e-4
    res = rig.simulate(times, SPEED, PULSE, bleed_opening=0.1, controller=ctrl,
                       initial_state=op)
    p = np.asarray(res.outputs[res.output_labels.index("p_2")])
    y_f = np.asarray(res.states[res.state_labels.index("controller_x0")])
    assert y_f[0] == p[0]
    a = math.exp(-1e-4 / 0.02)  # exact for p_2 linear over each 0.1 ms
    ref = np.empty_like(p)
    ref[0] = p[0]
    for i in range(1, p.size):
        ramp = (p[i] - p[i - 1]) / 1e-4
        ref[i] = p[i] - ramp * 0.02 + (ref[i - 1] - p[i - 1] + ramp * 0.02) * a
    assert np.max(np.abs(y_f - ref)) < 1e-4 * np.ptp(p)
    k = np.arange(100) * 100  # the samples, every 10 ms
    command = np.asarray(res.outputs[res.output_labels.index("bleed_command")])
    np.testing.assert_allclose(command[k + 50], 0.1 + MIDDLE * (y_f[k] - op.p_2), atol=1e-12)
    analysis = sc.analyse_loop(rig, op, ctrl)
    rate = math.log(analysis.spectral_radius) / 0.01
    t = times
    grown = np.max(np.abs(p[(t > 8) & (t < 9)] - op.p_2)) / np.max(
        np.abs(p[(t > 1) & (t < 2)] - op.p_2))
    assert analysis.stable and abs(math.log(grown) / 7.0 - rate) < 0.05


@pytest.mark.parametrize(("options", "name"), [
    ({"antialias": 0.01}, "antialias"),
    ({"quantization": {"p_2": 10.0}}, "quantization"),
    ({"sensor_noise": {"p_2": 1.0}}, "sensor_noise"),
    ({"dt": 0.01, "quantization": {"p_c": 10.0}}, "quantization"),
    ({"dt": 0.01, "quantization": {"p_2": 0.0}}, r"quantization\['p_2'\]"),
    ({"dt": 0.01, "antialias": -1.0}, "antialias"),
])
def test_the_measurement_chain_is_refused_where_it_does_not_apply(options, name):
    with pytest.raises(ParameterError, match=f"^{name}"):
        sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=1e5,
                        bias=0.1, **options)


def test_the_measurement_chain_round_trips_and_a_python_controller_is_refused(rig, op,
                                                                               tmp_path):
    chain = sc.proportional(MIDDLE, measurement="p_2", actuator="bleed_opening",
                            setpoint=op.p_2, bias=0.1, dt=0.01, antialias=0.02,
                            quantization={"p_2": 10.0}, sensor_noise={"p_2": 5.0}, seed=3)
    run = RunSettings(1.0, SPEED, 0.3, {"bleed_opening": 0.1, "controller": chain})
    again = load_config(save_rig(tmp_path / "chain.toml", rig, run))[1]
    assert same_rig(again.options["controller"], chain)

    class Fixed(sc.SampledController):
        def update(self, t, outputs):
            return 0.1

    with pytest.raises(ParameterError, match="^controller: a Fixed built in Python has no "
                                             "rig-file form"):
        save_rig(tmp_path / "x.toml", rig, RunSettings(1.0, SPEED, 0.3, {
            "bleed_opening": 0.1, "controller": Fixed(actuator="bleed_opening",
                                                      sample_time=0.01)}))
    assert not (tmp_path / "x.toml").exists()


def test_io_system_refuses_the_measurement_chain(op):
    with pytest.raises(ParameterError, match="^antialias: is simulated"):
        sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=op.p_2,
                        bias=0.1, dt=0.01, antialias=0.02).io_system()
