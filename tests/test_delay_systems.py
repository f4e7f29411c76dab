"""DelayStateSpace: exact transfer functions against closed
forms, python-control's algebra and names, the Padé form against the package's Padé
approximant, and every misuse refused by name."""

import control as ct
import numpy as np
import pytest

from compressor_control import ConvergenceError, ParameterError
from compressor_control.delays import (
    DelayStateSpace,
    append,
    delay,
    feedback,
    interconnect,
    pade_tf,
    parallel,
    series,
)

OMEGA = np.array([0.0, 0.1, 1.0, 3.0, 10.0, 40.0])
S = 1j * OMEGA
TAU, T = 0.3, 0.5


def first_order_plus_delay():
    lag = ct.tf([1.0], [T, 1.0], inputs="u", outputs="y", name="lag")
    return lag * delay(TAU, inputs="v", outputs="u")


def closed_form(s):
    return np.exp(-TAU * s) / (T * s + 1)


def test_a_first_order_plus_delay_is_exact():
    G = first_order_plus_delay()
    assert isinstance(G, DelayStateSpace) and G.input_labels == ["v"]
    assert G.output_labels == ["y"] and G.tau.tolist() == [TAU] and G.nstates == 1
    # The LFT evaluated at each s: rounding only (1e-15 of |G| <= 1).
    np.testing.assert_allclose(G(S)[0, 0], closed_form(S), rtol=0, atol=1e-15)
    frd = G.frequency_response(OMEGA)
    assert isinstance(frd, ct.FrequencyResponseData)
    np.testing.assert_allclose(frd.frdata[0, 0], closed_form(S), rtol=0, atol=1e-15)


def test_feedback_is_the_pointwise_closed_loop():
    G = first_order_plus_delay()
    K = ct.tf([2.0, 1.0], [1.0, 0.0], inputs="y", outputs="v", name="PI")  # 2 + 1/s
    g, k = closed_form(S[1:]), 2.0 + 1.0 / S[1:]
    for closed, expected in ((feedback(G, K), g / (1 + k * g)), (G.feedback(K), g / (1 + k * g)),
                             (feedback(G, 1.0, sign=1), g / (1 - g))):
        np.testing.assert_allclose(closed(S[1:])[0, 0], expected, rtol=1e-13)


def test_a_neutral_loop_is_exact():
    """1/(1 - 0.5 e^{-s}): the delay in a loop with feedthrough (D22 != 0)."""
    unit = ct.ss([], [], [], [[1.0]], inputs="e", outputs="y")
    N = feedback(unit, 0.5 * delay(1.0, inputs="y", outputs="f"), sign=1)
    assert N.nstates == 0 and np.abs(N.P.D[1, 1]) == 0.5  # z = 0.5 y: neutral
    np.testing.assert_allclose(N(S)[0, 0], 1.0 / (1.0 - 0.5 * np.exp(-S)), rtol=1e-15)


def test_sums_negation_scalars_and_series_order():
    G = first_order_plus_delay()
    g = closed_form(S)
    for system, expected in ((G + G, 2 * g), (G - 2 * G, -g), (-G, -g), (3.0 * G, 3 * g),
                             (G * 3.0, 3 * g), (parallel(G, G, G), 3 * g),
                             (G + 1.0, g + 1), (1.0 - G, 1 - g)):
        np.testing.assert_allclose(system(S)[0, 0], expected, rtol=1e-14, atol=1e-15)
    # G * H is G after H (python-control's order): a 1x2 after a 2x1 is 1x1, the other 2x2.
    split = ct.ss([], [], [], [[1.0], [2.0]], inputs=["a"], outputs=["b", "c"]) * delay(0.1)
    join = ct.ss([], [], [], [[1.0, 10.0]], inputs=["b", "c"], outputs=["d"])
    one = join * split
    assert (one.noutputs, one.ninputs) == (1, 1)
    np.testing.assert_allclose(one(S)[0, 0], 21.0 * np.exp(-0.1 * S), rtol=1e-14)
    both = series(join, split)
    assert (both.noutputs, both.ninputs) == (2, 2)
    np.testing.assert_allclose(both(1j)[:, :, None].squeeze(),
                               np.exp(-0.1j) * np.array([[1.0, 10.0], [2.0, 20.0]]), rtol=1e-14)


def test_names_and_indexing_as_python_control():
    G = append(first_order_plus_delay(), ct.tf([1.0], [1.0, 1.0], inputs="q", outputs="p"))
    assert G.input_labels == ["v", "q"] and G.output_labels == ["y", "p"]
    np.testing.assert_allclose(G["y", "v"](S)[0, 0], closed_form(S), atol=1e-15)
    np.testing.assert_allclose(G[["p"], ["q"]](S)[0, 0], 1.0 / (S + 1), rtol=1e-15)
    np.testing.assert_allclose(G[1, 0](S)[0, 0], 0.0, atol=1e-15)  # appended: no coupling
    with pytest.raises(ParameterError, match="^outputs: 'x' is not one of"):
        G["x", "v"]


def test_connection_by_signal_name_mixes_python_control_systems():
    """A PI on p_2 around a plant with a delay, joined by names as ct.interconnect joins."""
    plant = ct.tf([2.0], [1.0, 0.5], inputs="u_d", outputs="p_2") * delay(
        0.4, inputs="u", outputs="u_d")
    error = ct.ss([], [], [], [[1.0, -1.0]], inputs=["r", "p_2"], outputs=["e"])
    pi = ct.tf([1.0, 0.8], [1.0, 0.0], inputs="e", outputs="u")
    loop = interconnect([plant, error, pi], ["r"], ["p_2", "u"])
    s = S[1:]
    g, k = 2.0 * np.exp(-0.4 * s) / (s + 0.5), (s + 0.8) / s
    np.testing.assert_allclose(loop(s)[0, 0], k * g / (1 + k * g), rtol=1e-13)
    np.testing.assert_allclose(loop(s)[1, 0], k / (1 + k * g), rtol=1e-13)


def test_margins_of_an_integrator_with_a_delay():
    """L = k e^{-τs}/s: crossover at ω = k, phase margin 90° - k τ in degrees. The FRD's
    margins are interpolated by python-control: 1e-3 of the crossover on 20,000 points."""
    k, tau = 2.0, 0.3
    L = ct.tf([k], [1.0, 0.0], inputs="u", outputs="y") * delay(tau, inputs="v", outputs="u")
    _, pm, _, _, crossover, _ = ct.stability_margins(L.frequency_response(
        np.linspace(0.01, 20.0, 20000)))
    assert crossover == pytest.approx(k, rel=1e-3)
    assert pm == pytest.approx(90.0 - np.degrees(k * tau), abs=0.1)


def test_pade_is_the_package_approximant_and_converges():
    G = first_order_plus_delay()
    lag = 1.0 / (T * S + 1)
    for order in (2, 8):
        approx = G.pade(order)
        assert isinstance(approx, ct.StateSpace) and approx.nstates == 1 + order
        np.testing.assert_allclose(approx(S, squeeze=True), lag * pade_tf(TAU, order)(S),
                                   rtol=1e-12)
    band = S[OMEGA * TAU <= 3.0]  # within the approximants' bandwidth, ωτ <= 3
    errors = [np.max(np.abs(G.pade(n)(band, squeeze=True) - closed_form(band)))
              for n in (2, 4, 8)]
    assert errors[0] > 10 * errors[1] > 100 * errors[2]


def test_the_rational_part_cannot_be_edited():
    G = first_order_plus_delay()
    with pytest.raises(ValueError, match="read-only"):
        G.P.A[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        G.tau[0] = 1.0


@pytest.mark.parametrize(("call", "name"), [
    (lambda: delay(0.0), "tau"),
    (lambda: delay(-1.0), "tau"),
    (lambda: delay([0.1, float("nan")]), "tau"),
    (lambda: delay(0.1, inputs=["a", "b"]), "inputs"),
    (lambda: DelayStateSpace(ct.tf([1.0], [1.0, 1.0]), [0.1]), "P"),
    (lambda: DelayStateSpace(ct.ss([], [], [], [[1.0]]), [0.1, 0.2]), "P"),
    (lambda: first_order_plus_delay() * ct.tf([1.0], [1.0, 1.0], 0.1), "system"),
    (lambda: series(delay(0.1), ct.ss([], [], [], [[1.0, 1.0]])), "systems"),
    (lambda: feedback(first_order_plus_delay(), 1.0, sign=2), "sign"),
    (lambda: interconnect([first_order_plus_delay()], ["r"], ["y"]), "systems"),
    (lambda: first_order_plus_delay()(float("nan")), "s"),
])
def test_misuse_is_refused_by_name(call, name):
    with pytest.raises(ParameterError, match=f"^{name}: "):
        call()


def test_an_algebraic_loop_is_refused():
    unit = ct.ss([], [], [], [[1.0]], inputs="e", outputs="y")
    with pytest.raises(ConvergenceError, match="static loop is singular"):
        feedback(unit, 1.0, sign=1)  # y = e + y


# -- from the package --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def plant():
    import dataclasses

    from compressor_control import Actuator, IECValve
    from compressor_control.rigs import van_helvoirt_2007

    rig = dataclasses.replace(van_helvoirt_2007(pipeline=True),
                              bleed_valve=IECValve(kv=300.0, x_t=0.7, temperature=302.6),
                              actuators={"bleed_opening": Actuator(time_constant=0.02)})
    op = rig.equilibrium(15723.0, 0.30, bleed_opening=0.1)
    return rig, op, rig.linearize(op, delay="exact")


PLANT_OMEGA = np.logspace(-1, 2.5, 400)


def test_the_exact_linearisation_is_the_packages_frd_and_its_pade_the_padé_model(plant):
    """One assembly, two closures: with the delays exact it is what frequency_response gives
    (the package's exact FRD now goes this way: a consistency check); closed with Padé
    blocks by the other path (interconnect.state_space) it is linearize(pade_order=12), to
    1e-9 of the largest entry (measured 7e-15): the independent check."""
    rig, op, G = plant
    assert G.input_labels == list(rig.inputs) and G.output_labels == list(rig.outputs)
    assert G.tau.size == 2 and G.tau == pytest.approx(rig.pipeline.tau, rel=1e-15)
    exact = rig.frequency_response(op, PLANT_OMEGA).frdata
    ours = G.frequency_response(PLANT_OMEGA).frdata
    assert np.max(np.abs(ours - exact)) <= 1e-9 * np.max(np.abs(exact))
    pade = rig.linearize(op, pade_order=12)(1j * PLANT_OMEGA, squeeze=False)
    ours = G.pade(12)(1j * PLANT_OMEGA, squeeze=False)
    assert np.max(np.abs(ours - pade)) <= 1e-9 * np.max(np.abs(pade))


def test_a_users_loop_around_the_exact_plant_is_the_pointwise_loop(plant):
    rig, op, G = plant
    K = ct.tf([2e-5, 1e-5], [1.0, 0.0], inputs="p_2", outputs="bleed_opening")  # a PI
    closed = feedback(G["p_2", "bleed_opening"], K, sign=1)
    g = rig.frequency_response(op, PLANT_OMEGA)["p_2", "bleed_opening"].frdata[0, 0]
    k = K(1j * PLANT_OMEGA)
    expected = g / (1 - k * g)
    np.testing.assert_allclose(closed.frequency_response(PLANT_OMEGA).frdata[0, 0], expected,
                               rtol=1e-9)


def test_the_line_two_port_with_exact_delays(plant):
    rig, _, _ = plant
    line = rig.pipeline
    two_port = line.two_port(delay="exact")
    assert two_port.input_labels == ["q_i", "p_j"] and two_port.output_labels == ["p_i", "q_j"]
    np.testing.assert_allclose(two_port(0.0).real, [[line.resistance, 1.0], [-1.0, 0.0]],
                               atol=1e-12 * line.resistance)  # DC gain [[R, 1], [-1, 0]]
    # Lossless and without the low-pass the Krus structure is exact: Eq. 8's two-port, an
    # independent formula (tanh, cosh), to 1e-9 of its largest entry.
    import dataclasses
    import math

    lossless = dataclasses.replace(line, resistance=0.0, omega_l=math.inf)
    omega = np.linspace(0.5, 12.0 * math.pi / line.tau, 300)
    ours = lossless.two_port(delay="exact").frequency_response(omega).frdata
    exact = lossless.frequency_response(omega, model="exact").frdata
    assert np.max(np.abs(ours - exact)) <= 1e-9 * np.max(np.abs(exact))


def test_an_open_loop_from_u_to_u_closes_with_pade():
    """pi * plant has input u and output u (python-control allows it); its Padé form once
    treated them as one signal ("u is driven twice")."""
    plant = ct.tf([1.0], [0.5, 1.0], inputs="u_d", outputs="y") * delay(0.3, inputs="u",
                                                                         outputs="u_d")
    loop = ct.tf([1.2, 1.0], [1.0, 0.0], inputs="y", outputs="u") * plant
    assert loop.input_labels == ["u"] and loop.output_labels == ["u"]
    s = 1j * np.array([0.5, 2.0])
    expected = (1.2 + 1 / s) * pade_tf(0.3, 6)(s) / (0.5 * s + 1)
    np.testing.assert_allclose(loop.pade(6)(s, squeeze=True), expected, rtol=1e-12)


def test_a_frequency_on_a_pole_is_refused_not_nan():
    """An integrator's FRD at ω = 0 came back NaN."""
    L = ct.tf([1.0], [1.0, 0.0], inputs="u", outputs="y") * delay(0.1, inputs="v", outputs="u")
    with pytest.raises(ParameterError, match="^s: 0.*is a pole"):
        L.frequency_response([0.0, 1.0])
    np.testing.assert_allclose(L(1j)[0, 0], np.exp(-0.1j) / 1j, rtol=1e-15)


def test_a_frequency_on_a_root_of_the_delay_loop_is_refused_not_nan():
    """1/(1 - e^{-s}) at s = 0, where 1 - e^{-s} vanishes."""
    unit = ct.ss([], [], [], [[1.0]], inputs="e", outputs="y")
    N = feedback(unit, delay(1.0, inputs="y", outputs="f"), sign=1)
    with pytest.raises(ConvergenceError, match="characteristic root of the delay loop"):
        N(0.0)
    np.testing.assert_allclose(N(1j)[0, 0], 1.0 / (1.0 - np.exp(-1j)), rtol=1e-15)
