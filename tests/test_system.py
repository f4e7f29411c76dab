import itertools
import math
import warnings

import control as ct
import numpy as np
import pytest

from compressor_control import ApproximationWarning, ParameterError
from compressor_control.components.delay import pade_bandwidth
from compressor_control.model.system import CompressionSystem
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0


def hand_jacobian(rig, op):
    """[[A_c a/L_c, -A_c/L_c], [c²/V, -c² g/V]] (Greitzer's Eqs. 1-2 linearised)."""
    ka, kp = rig.duct_area / rig.duct_length, rig.sound_speed**2 / rig.plenum_volume
    return np.array([[ka * op.compressor_slope, -ka], [kp, -kp * op.throttle_slope]])


def test_helmholtz_frequency_of_table1_rig(greitzer):
    # ω_H = c √(A_c/(V L_c)) with c = 348.72 m/s, A_c = 0.0255, V = 9.82, L_c = 10.6.
    expected = 348.72032060090794 * math.sqrt(0.0255 / (9.82 * 10.6))
    assert greitzer.helmholtz_frequency == pytest.approx(expected, rel=1e-12)
    assert greitzer.greitzer_b(SPEED) == pytest.approx(
        math.pi * 0.3 * SPEED / 60 / (2 * expected * 10.6), rel=1e-12)


@pytest.mark.parametrize("opening", [0.25, 0.33, 0.5, 1.0])
def test_greitzer_poles_are_eigenvalues_of_the_hand_jacobian(greitzer, opening):
    if opening == 1.0:  # 7.25 kg/s: beyond the measured 6.42 kg/s, and said so
        with pytest.warns(ApproximationWarning, match="beyond the largest measured flow"):
            op = greitzer.equilibrium(SPEED, opening)
    else:
        op = greitzer.equilibrium(SPEED, opening)
    expected = np.linalg.eigvals(hand_jacobian(greitzer, op))
    np.testing.assert_allclose(np.sort_complex(greitzer.poles(op)), np.sort_complex(expected),
                               rtol=1e-12)


def test_analytic_jacobian_matches_finite_differences_of_the_nonlinear_block(greitzer):
    op = greitzer.equilibrium(SPEED, 0.4)
    numeric = greitzer.nonlinear_system().linearize([op.m_dot, op.p_2], [SPEED, 0.4])
    analytic = greitzer.linearize(op)
    # python-control's forward differences (eps = 1e-6 absolute) on kg/s and Pa states:
    # truncation ~1e-6 relative at most.
    np.testing.assert_allclose(analytic.A, numeric.A, rtol=1e-4)
    np.testing.assert_allclose(analytic.B, numeric.B, rtol=1e-3, atol=1e-6)


def test_closed_throttle_gives_undamped_helmholtz_oscillation(greitzer):
    # y = 0: ṁ = 0, a = Δp_c'(0) = 0 and g = 0, so the poles are ±j ω_H exactly.
    op = greitzer.equilibrium(SPEED, 0.0)
    assert op.m_dot == 0.0
    np.testing.assert_allclose(np.sort(greitzer.poles(op).imag),
                               [-greitzer.helmholtz_frequency, greitzer.helmholtz_frequency],
                               rtol=1e-12)
    np.testing.assert_allclose(greitzer.poles(op).real, 0.0, atol=1e-12)


@pytest.mark.parametrize("pipeline", [False, True])
def test_equilibrium_satisfies_the_steady_equations(pipeline):
    rig = van_helvoirt_2007(pipeline=pipeline)
    op = rig.equilibrium(SPEED, 0.45)
    dp_c = rig.compressor.pressure_rise(op.m_dot, SPEED)
    # Residuals of Δp_c = p_c - p_1, ṁ = ṁ_t and the line drop, relative to Δp_c: brentq's
    # xtol 1e-10 Pa on p_2.
    assert op.p_c - op.p_1 == pytest.approx(dp_c, rel=1e-10)
    assert rig.throttle.mass_flow(op.p_2, op.p_1, 0.45) == pytest.approx(op.m_dot, rel=1e-12)
    drop = rig.pipeline.resistance * op.m_dot / rig.pipeline.density if pipeline else 0.0
    assert op.p_c - op.p_2 == pytest.approx(drop, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("pipeline", [False, True])
def test_steady_state_is_an_equilibrium_of_the_nonlinear_system(pipeline):
    rig = van_helvoirt_2007(pipeline=pipeline)
    op = rig.equilibrium(SPEED, 0.45)
    sys = rig.nonlinear_system(pade_order=6)
    x0 = rig.steady_state(op, pade_order=6)
    rhs = sys._rhs(0.0, x0, np.array([SPEED, 0.45]))
    # Relative to the state scales (kg/s and Pa): rounding only.
    assert np.max(np.abs(rhs[:2]) / [op.m_dot, op.p_2]) < 1e-10
    out = sys.output(0.0, x0, [SPEED, 0.45])
    np.testing.assert_allclose(out, [op.m_dot, op.p_c, op.p_2, op.m_dot], rtol=1e-9)


def test_dc_gain_of_coupled_linearisation_is_the_hand_derived_one(coupled):
    op = coupled.equilibrium(SPEED, 0.5)
    g_y = coupled.throttle.flow_derivatives(op.p_2, op.p_1, 0.5)[2]
    r_over_rho = coupled.pipeline.resistance / coupled.pipeline.density
    # Steady perturbation: a δm = δp_c, δp_c = δp_2 + (R/ρ) δm, δm = g δp_2 + g_y δy.
    dm = g_y / (1 - op.throttle_slope * (op.compressor_slope - r_over_rho))
    dp2 = (op.compressor_slope - r_over_rho) * dm
    gain = ct.dcgain(coupled.linearize(op))
    np.testing.assert_allclose(gain[:, 1], [dm, op.compressor_slope * dm, dp2, dm], rtol=1e-8)


@pytest.mark.slow
@pytest.mark.parametrize("pipeline", [False, True])
def test_linearisation_matches_small_amplitude_nonlinear_response(pipeline):
    rig = van_helvoirt_2007(pipeline=pipeline)
    op = rig.equilibrium(SPEED, 0.5)
    sys, lin = rig.nonlinear_system(pade_order=6), rig.linearize(op, pade_order=6)
    x0 = rig.steady_state(op, pade_order=6)
    t = np.linspace(0.0, 1.5, 385)
    errors = []
    for dy in (1e-3, 5e-4):
        u = np.vstack([np.full_like(t, SPEED), np.full_like(t, 0.5 + dy)])
        nl = ct.input_output_response(sys, t, u, x0,
                                      solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-10})
        li = ct.forced_response(lin, t, np.vstack([np.zeros_like(t), np.full_like(t, dy)]))
        ref = np.array([op.m_dot, op.p_c, op.p_2, op.m_dot])[:, None]
        deviation = nl.outputs - ref
        errors.append(np.max(np.abs(deviation - li.outputs), axis=1)
                      / np.max(np.abs(li.outputs), axis=1))
    # The mismatch is the quadratic term of the nonlinearity: 1.3e-3 to 1.7e-3 relative at
    # δy = 1e-3 (0.2 % of the opening), and it halves with the amplitude (ratio 2 ± 5 %).
    assert np.all(errors[0] < 3e-3)
    np.testing.assert_allclose(errors[0] / errors[1], 2.0, rtol=0.05)


def test_coupled_pade_response_converges_to_exact_delay(coupled):
    op = coupled.equilibrium(SPEED, 0.5)
    omega = np.linspace(0.0, 4.0 / coupled.pipeline.tau, 401)
    exact = coupled.frequency_response(op, omega).frdata
    scale = np.max(np.abs(exact), axis=2, keepdims=True)
    errors = []
    for n in range(1, 11):
        # Orders whose delays are not within 1 % of e^{-jωτ} up to 4/τ say so.
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ApproximationWarning)
            pade = coupled.frequency_response(op, omega, delay="pade", pade_order=n)
        assert (len(caught) == 1) == (pade_bandwidth(n) < 4.0)
        errors.append(np.max(np.abs(pade.frdata - exact) / scale))
    # Measured 0.47, 7e-2, 1.2e-2, 8.9e-4, 4e-5, 1.2e-6, 2.6e-8, 4.2e-10, 5.3e-12, 5.4e-14:
    # monotone to the rounding floor; order 8 below 1e-8 relative.
    assert all(b < a for a, b in itertools.pairwise(errors))
    assert errors[7] < 1e-8


def test_frequency_response_names_and_greitzer_delay_options_agree(greitzer):
    op = greitzer.equilibrium(SPEED, 0.5)
    omega = np.logspace(-1, 2, 50)
    exact = greitzer.frequency_response(op, omega)
    pade = greitzer.frequency_response(op, omega, delay="pade")
    np.testing.assert_allclose(exact.frdata, pade.frdata, rtol=1e-12)
    assert exact.input_labels == ["speed", "throttle_opening"]
    assert exact.output_labels == ["m_c", "p_c", "p_2", "m_t"]


def test_linearisation_signal_names(coupled):
    lin = coupled.linearize(coupled.equilibrium(SPEED, 0.5), pade_order=4)
    assert lin.input_labels == ["speed", "throttle_opening"]
    assert lin.output_labels == ["m_c", "p_c", "p_2", "m_t"]
    assert lin.state_labels[:2] == ["m_c", "p_2"]
    assert lin.nstates == 2 + 6 + 2 * 4  # Greitzer, the line's filters, two Padé-4 delays


@pytest.mark.parametrize("omega_l_tau", [2.0, math.inf])
def test_one_state_naming_and_order_in_all_three_models(omega_l_tau):
    import dataclasses

    from compressor_control import Actuator, IECValve

    rig = van_helvoirt_2007(pipeline=True)
    rig = dataclasses.replace(
        rig, pipeline=dataclasses.replace(rig.pipeline, omega_l=omega_l_tau / rig.pipeline.tau),
        bleed_valve=IECValve(kv=300.0, x_t=0.7, temperature=302.6),
        actuators={"bleed_opening": Actuator(time_constant=0.02)})
    op = rig.equilibrium(SPEED, 0.5, bleed_opening=0.1)
    nonlinear = rig.nonlinear_system(pade_order=3).state_labels
    linear = rig.linearize(op, pade_order=3).state_labels
    simulated = rig.simulate(0.1, SPEED, 0.5, bleed_opening=0.1).state_labels
    # The same names in the same order; the Padé models add their delays' states after the
    # line's filters, and without a low-pass no model has its states.
    assert nonlinear == linear == rig.states(pade_order=3)
    assert simulated == rig.states()
    assert [name for name in linear if "delay" not in name] == simulated
    assert ("line_G_ji_lowpass" in simulated) == math.isfinite(omega_l_tau)
    assert simulated[-1] == "bleed_position"


@pytest.mark.parametrize(("speed", "opening", "name"), [
    (SPEED, 1.5, "throttle_opening"), (SPEED, -0.1, "throttle_opening"),
    (0.0, 0.5, "speed"), (25000.0, 0.5, "speed"), (SPEED, math.nan, "throttle_opening"),
])
def test_invalid_operating_conditions_name_the_argument(greitzer, speed, opening, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        greitzer.equilibrium(speed, opening)


@pytest.mark.parametrize("name", ["duct_length", "duct_area", "plenum_volume", "sound_speed",
                                  "p_ambient"])
def test_non_physical_geometry_names_the_argument(greitzer, name):
    fields = {k: getattr(greitzer, k) for k in (
        "duct_length", "duct_area", "plenum_volume", "sound_speed", "p_ambient", "compressor",
        "throttle")}
    with pytest.raises(ParameterError, match=f"^{name}:"):
        CompressionSystem(**{**fields, name: -1.0})


def test_wrong_component_types_name_the_argument(greitzer):
    fields = {k: getattr(greitzer, k) for k in (
        "duct_length", "duct_area", "plenum_volume", "sound_speed", "p_ambient", "compressor",
        "throttle")}
    with pytest.raises(ParameterError, match="^compressor:"):
        CompressionSystem(**{**fields, "compressor": "map"})
    with pytest.raises(ParameterError, match="^throttle:"):
        CompressionSystem(**{**fields, "throttle": object()})
    with pytest.raises(ParameterError, match="^pipeline:"):
        CompressionSystem(**fields, pipeline="line")


def test_invalid_pade_order_and_delay_name_the_argument(coupled):
    op = coupled.equilibrium(SPEED, 0.5)
    with pytest.raises(ParameterError, match="^pade_order:"):
        coupled.linearize(op, pade_order=0)
    with pytest.raises(ParameterError, match="^delay:"):
        coupled.frequency_response(op, [1.0], delay="exactly")
