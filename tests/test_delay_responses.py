"""Time responses of DelayStateSpace with the delays exact: against closed
forms and the method of steps by hand, fourth order under step halving, neutral loops as their
staircases, the impulse through the delays, the past, the rig's exact linearisation against
the nonlinear simulator, python-control's data layout, and misuse refused by name."""

import dataclasses
from math import factorial

import control as ct
import matplotlib.pyplot as plt
import numpy as np
import pytest

from compressor_control import ParameterError, TransmissionLine
from compressor_control.delays import (
    DelayStateSpace,
    delay,
    feedback,
    forced_response,
    impulse_response,
    initial_response,
    step_response,
)
from compressor_control.rigs import van_helvoirt_2007

TAU, LAG = 0.5, 1.0


def lag():
    return ct.tf([1.0], [LAG, 1.0], inputs="v", outputs="y", name="lag")


def mixed_feedback():
    """y' = r(t - 1) - y(t - 1): the delay on the error of a unit integrator's loop."""
    P = ct.ss([[0.0]], [[0.0, 1.0]], [[1.0], [-1.0]], [[0.0, 0.0], [1.0, 0.0]],
              inputs=["r", "w[0]"], outputs=["y", "z[0]"], name="delayed_error")
    return DelayStateSpace(P, [1.0])


def two_delays():
    """x' = u - 0.5 x(t - 1) - 0.25 x(t - sqrt 2): two incommensurate delays (stable)."""
    P = ct.ss([[0.0]], [[1.0, -0.5, -0.25]], [[1.0], [1.0], [1.0]], np.zeros((3, 3)),
              inputs=["u", "w[0]", "w[1]"], outputs=["y", "z[0]", "z[1]"])
    return DelayStateSpace(P, [1.0, np.sqrt(2.0)])


def method_of_steps(t):
    """y of :func:`mixed_feedback` after a unit step of r, by hand: on [k, k + 1],
    y = sum_{j <= k} (-1)^(j-1) (t - j)^j / j! (each interval integrates the previous one)."""
    return sum(np.where(t >= j, (-1.0) ** (j - 1) * (t - j) ** j / factorial(j), 0.0)
               for j in range(1, int(t.max()) + 1))


@pytest.mark.parametrize("where", ["input", "output"])
def test_a_first_order_plus_delay_step_is_its_closed_form(where):
    G = lag() * delay(TAU, outputs="v") if where == "input" else delay(
        TAU, inputs="y", outputs="y_late") * lag()
    t = np.linspace(0.0, 5.0, 501)
    r = step_response(G, t)
    exact = np.where(t >= TAU, 1.0 - np.exp(-(t - TAU) / LAG), 0.0)
    # RK4 at h = 0.01 (the output spacing): 3.1e-11 measured; the issue asks 1e-8.
    assert np.max(np.abs(r.outputs - exact)) <= 1e-8


def test_the_method_of_steps_by_hand():
    t = np.linspace(0.0, 10.0, 1001)
    r = step_response(mixed_feedback(), t)
    # 1.7e-11 measured at h = 0.01 over ten delays; the issue asks 1e-8.
    assert np.max(np.abs(r.outputs - method_of_steps(t))) <= 1e-8


@pytest.mark.parametrize("system", ["one delay", "two incommensurate delays"])
def test_fourth_order_under_step_halving(system):
    if system == "one delay":
        G, t = mixed_feedback(), np.linspace(0.0, 10.0, 11)
        reference = method_of_steps(t)
    else:  # echoes at k + l sqrt 2, all stepped on
        G, t = two_delays(), np.linspace(0.0, 20.0, 21)
        reference = step_response(G, t, max_step=0.00625).outputs
    errors = [np.max(np.abs(step_response(G, t, max_step=h).outputs - reference))
              for h in (0.2, 0.1, 0.05)]
    # Measured ratios 16.0, 16.0 (one delay) and 17.3, 14.6 (two): the classical order, the
    # discontinuities stepped on; 12..20 leaves room for the reference's own error.
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 12.0) & (ratios < 20.0)), ratios


def test_two_delays_settle_at_the_dc_gain():
    r = step_response(two_delays(), np.linspace(0.0, 200.0, 2001))
    # G(0) = 1 / (0.5 + 0.25) (the rational part alone has its pole at 0); the rightmost
    # roots' decay leaves < 1e-9 by t = 200 s.
    assert abs(r.outputs[-1] - 1.0 / 0.75) <= 1e-9


def test_the_neutral_loop_is_its_staircase():
    """1 / (1 - 0.5 e^{-s}): y = u + 0.5 y(t - 1), jumps for ever (D22 = 0.5)."""
    N = feedback(1.0, 0.5 * delay(1.0), sign=1)
    t = np.linspace(0.0, 10.0, 1001)
    r = step_response(N, t)
    # Right-hand values at the jumps, as python-control reports a feedthrough at t = 0.
    # Exact to rounding (0.0 measured); the issue asks 1e-9.
    assert np.max(np.abs(r.outputs - (2.0 - 0.5 ** np.floor(t + 1e-9)))) <= 1e-9


def test_a_lossless_line_rings_as_its_square_wave():
    """A flow step into a lossless water line open at its far end (p_j = 0): Joukowsky's
    jump Z0 ΔQ at once, inverted at every round trip, and twice the flow out every other
    passage — a neutral system with states (Krus' filters, not excited)."""
    line = TransmissionLine(length=600.0, area=0.00785, density=998.0, speed_of_sound=1200.0,
                            resistance=0.0, omega_l=np.inf)
    tau = line.tau
    t = np.linspace(0.0, 8.0 * tau, 801) + 0.25 * tau / 100  # off the fronts
    t[0] = 0.0
    r = step_response(line.two_port(delay="exact"), t, input="q_i")
    p_i, q_j = r.outputs[0, 0], r.outputs[1, 0]
    trips = np.floor(t / (2.0 * tau))
    # Exact to rounding (0.0 measured): no filter is excited, every jump stepped on.
    np.testing.assert_allclose(p_i / line.Z0, (-1.0) ** trips, rtol=0, atol=1e-9)
    out = np.where(t >= tau, 1.0 + (-1.0) ** np.floor((t - tau) / (2.0 * tau)), 0.0)
    np.testing.assert_allclose(-q_j, out, rtol=0, atol=1e-9)


def test_the_impulse_travels_through_the_delays():
    G = lag() * delay(TAU, outputs="v")
    t = np.linspace(0.0, 4.0, 401)
    r = impulse_response(G, t)
    exact = np.where(t >= TAU, np.exp(-(t - TAU) / LAG) / LAG, 0.0)
    assert np.max(np.abs(r.outputs - exact)) <= 1e-8  # 3.1e-11 measured
    # Through a neutral loop the Dirac comes back every second, halved each time.
    H = ct.tf([1.0], [1.0, 1.0]) * feedback(1.0, 0.5 * delay(1.0), sign=1)
    t = np.linspace(0.0, 6.0, 601)
    exact = sum(0.5 ** k * np.where(t >= k, np.exp(-(t - k)), 0.0) for k in range(7))
    assert np.max(np.abs(impulse_response(H, t).outputs - exact)) <= 1e-8  # 4.1e-11


def test_an_impulse_passed_straight_to_the_output_is_said():
    with pytest.warns(UserWarning, match="reaches an output directly"):
        impulse_response(feedback(1.0, 0.5 * delay(1.0), sign=1), [0.0, 1.0])


def test_the_initial_response_by_the_method_of_steps():
    """x' = -a x + b x(t - τ) from x(0) = 1 and a zero past: e^{-at} on [0, τ], then
    e^{-at} + b (t - τ) e^{-a (t - τ)} on [τ, 2τ]."""
    a, b, tau = 1.0, 0.5, 1.0
    P = ct.ss([[-a]], [[b]], [[1.0], [1.0]], [[0.0], [0.0]], inputs=["w[0]"],
              outputs=["x", "z[0]"], states=["x"])
    G = DelayStateSpace(P, [tau])
    t = np.linspace(0.0, 2.0 * tau, 201)
    r = initial_response(G, t, [1.0])
    exact = np.exp(-a * t) + np.where(t >= tau, b * (t - tau) * np.exp(-a * (t - tau)), 0.0)
    assert np.max(np.abs(r.outputs - exact)) <= 1e-9  # 3.1e-11 measured
    assert r.states.shape == (1, t.size) and r.inputs is None


def test_a_steady_past_starts_at_rest():
    G = lag() * delay(TAU, outputs="v") + 2.0 * delay(0.3)
    t = np.linspace(0.0, 3.0, 301)
    r = forced_response(G, t, 0.7, past="steady")
    # At rest for ever: the DC gain times the input, to rounding.
    assert np.max(np.abs(r.outputs - 0.7 * G(0.0)[0, 0].real)) <= 1e-12


def test_a_steady_past_of_an_integrator_is_refused():
    integrator = ct.tf([1.0], [1.0, 0.0]) * delay(0.1)
    with pytest.raises(ParameterError, match="past.*integrator"):
        forced_response(integrator, [0.0, 1.0], 1.0, past="steady")


def test_python_controls_layout_and_plots():
    lags = ct.ss([[-1.0, 0.0], [0.0, -3.0]], [[1.0, 0.0], [0.0, 2.0]], [[1.0, 1.0]],
                 [[0.0, 0.0]], inputs=["u1", "u2"], outputs=["y"])  # 1/(s+1) + 2/(s+3)
    G = lags * delay([0.1, 0.2], inputs=["c1", "c2"], outputs=["u1", "u2"])
    t = np.linspace(0.0, 2.0, 201)
    r = step_response(G, t)
    assert r.outputs.shape == (1, 2, t.size) and r.trace_labels == ["From c1", "From c2"]
    one = step_response(G, t, input="c2")
    assert one.outputs.shape == (t.size,)  # one input, one output: squeezed, as ct does
    np.testing.assert_array_equal(one.outputs, r.outputs[0, 1])
    # Each trace is its own delayed first-order step: 2/3 (1 - e^{-3 (t - 0.2)}) from c2
    # (1.7e-9 measured at the default step).
    exact = np.where(t >= 0.2, 2.0 / 3.0 * (1.0 - np.exp(-3.0 * (t - 0.2))), 0.0)
    assert np.max(np.abs(one.outputs - exact)) <= 1e-8
    cplt = r.plot()
    assert cplt is not None
    plt.close("all")


def test_the_rigs_exact_model_follows_the_nonlinear_simulator():
    """A small throttle step: the exact-delay linearisation against the compiled nonlinear
    simulator (two independent paths: one linearises, the other steps the laws)."""
    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(15723.0, 0.5)
    G = rig.linearize(op, delay="exact")
    t = np.linspace(0.0, 2.0, 1025)
    mismatch = []
    for dy in (1e-4, 5e-5):
        u = np.full_like(t, dy)
        u[0] = 0.0  # the opening ramps to 0.5 + dy over the first sample, in both
        # The simulator at τ/64: its default 8 steps per delay add ~1e-5 at the fronts,
        # which would not halve with the amplitude.
        nl = rig.simulate(t, 15723.0, 0.5 + u, max_step=G.tau[0] / 64)
        lin = forced_response(G, t, np.vstack([np.zeros_like(t), u]))
        rows = []
        for name in ("m_c", "p_c", "p_2"):
            y = lin.outputs[lin.output_labels.index(name)]
            trace = nl.outputs[nl.output_labels.index(name)]
            deviation = trace - trace[0]  # from the simulator's own rest at t = 0
            rows.append(np.max(np.abs(deviation - y)) / np.max(np.abs(y)))
        mismatch.append(rows)
    mismatch = np.array(mismatch)
    # 1.5e-4..1.7e-4 measured at 1e-4 (the issue allows 2e-3): the linearisation's own
    # error, quadratic in the amplitude, so it halves with it (ratio 2 +- 5 %).
    assert np.all(mismatch[0] <= 2e-3)
    np.testing.assert_allclose(mismatch[0] / mismatch[1], 2.0, rtol=0.05)


def test_a_neutral_rig_line_agrees_with_the_simulator_at_a_fine_step():
    """Without the low-pass the rig's line is neutral (D22 = e^{-R/2Z0} = 0.99): its jumps
    come back for ever. The simulator at τ/128 against the exact-delay linearisation."""
    rig = van_helvoirt_2007(pipeline=True)
    rig = dataclasses.replace(rig, pipeline=dataclasses.replace(rig.pipeline,
                                                                omega_l=np.inf))
    op = rig.equilibrium(15723.0, 0.5)
    G = rig.linearize(op, delay="exact")
    assert np.max(np.abs(G.P.D[-2:, -2:])) > 0.9  # neutral
    t = np.linspace(0.0, 1.0, 513)
    u = np.full_like(t, 1e-4)
    u[0] = 0.0
    nl = rig.simulate(t, 15723.0, 0.5 + u, max_step=G.tau[0] / 128)
    lin = forced_response(G, t, np.vstack([np.zeros_like(t), u]))
    for name in ("m_c", "p_c", "p_2"):
        y = lin.outputs[lin.output_labels.index(name)]
        trace = nl.outputs[nl.output_labels.index(name)]
        deviation = trace - trace[0]
        # 1.0e-4..1.5e-4 measured, the linearisation's error (at the simulator's default 8
        # steps per delay p_c is 1.5e-3 off, its first order at a front); 2e-3 as above.
        assert np.max(np.abs(deviation - y)) <= 2e-3 * np.max(np.abs(y)), name


@pytest.mark.parametrize(("call", "name"), [
    (lambda G: step_response(G, [0.0, 1.0, 1.0]), "timepts"),
    (lambda G: step_response(G, [[0.0, 1.0]]), "timepts"),
    (lambda G: step_response(G, [0.0, np.nan]), "timepts"),
    (lambda G: forced_response(G, [0.0, 1.0], [1.0, 2.0, 3.0]), "inputs"),
    (lambda G: forced_response(G, [0.0, 1.0], [np.inf, 2.0]), "inputs"),
    (lambda G: forced_response(G, [0.0, 1.0], 1.0, [1.0, 2.0]), "initial_state"),
    (lambda G: forced_response(G, [0.0, 1.0], 1.0, past="before"), "past"),
    (lambda G: forced_response(G, [0.0, 1.0], 1.0, past=[1.0, 2.0]), "past"),
    (lambda G: step_response(G, [0.0, 1.0], max_step=0.0), "max_step"),
    (lambda G: step_response(G, [0.0, 1.0], input="u"), "input"),
    (lambda G: step_response(G, [0.0, 1.0], output=3), "output"),
    (lambda G: step_response(ct.c2d(ct.tf([1.0], [1.0, 1.0]), 0.1), [0.0, 1.0]), "system"),
])
def test_misuse_is_refused_by_name(call, name):
    G = lag() * delay(TAU, outputs="v")
    with pytest.raises(ParameterError) as caught:
        call(G)
    assert caught.value.name == name
