import dataclasses
import itertools
import math

import control as ct
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from compressor_control import ParameterError, TransmissionLine, blasius_resistance

BASE = dict(length=15.4, area=0.0707, density=1.73, speed_of_sound=348.7, resistance=146.8)


def lossless(**kw):
    return TransmissionLine(**{**BASE, "resistance": 0.0, "omega_l": math.inf, **kw})


def test_table2_resistance_conversion_gives_total_resistance(table2_line):
    # R = R'·L/A = 0.674 · 15.4 / 0.0707 = 146.81 Pa·s/m³ (GUIDE, "Units of R").
    assert table2_line.resistance == pytest.approx(0.674 * 15.4 / 0.0707, rel=1e-12)
    assert table2_line.resistance == pytest.approx(146.8, abs=0.05)


def test_table2_line_reproduces_the_papers_omega_l(table2_line):
    # The paper reports ω_l = 1.4/τ = 31.7 rad/s; the preset's c0 was chosen for that (±0.05).
    assert 1.4 / table2_line.tau == pytest.approx(31.7, abs=0.05)
    assert table2_line.omega_l == pytest.approx(2.0 / table2_line.tau, rel=1e-15)


def test_derived_parameters_follow_their_definitions():
    line = TransmissionLine(**BASE, kappa=1.25)
    assert line.tau == pytest.approx(15.4 / 348.7, rel=1e-15)
    assert line.Z0 == pytest.approx(1.73 * 348.7 / 0.0707, rel=1e-15)
    assert line.omega_d == pytest.approx(1.0 / (1.25 * line.tau), rel=1e-15)
    assert line.omega_n == pytest.approx(line.omega_d * math.exp(146.8 / (2 * line.Z0)), rel=1e-15)


def test_blasius_law_equals_darcy_friction_with_blasius_factor():
    rho, u, d, mu = 1.7, 25.0, 0.3, 1.81e-5
    reynolds = rho * u * d / mu
    darcy = 0.3164 * reynolds**-0.25  # Blasius' Darcy friction factor
    dp_per_length = darcy * rho * u**2 / (2 * d)
    # Eq. 15 uses 0.1582 = 0.3164/2 exactly: agreement to rounding.
    assert blasius_resistance(density=rho, velocity=u, diameter=d, viscosity=mu) * u == (
        pytest.approx(dp_per_length, rel=1e-12))


@pytest.mark.parametrize("pade_order", [1, 4, 8, 12])
@pytest.mark.parametrize("omega_l", [None, math.inf])
def test_dc_gain_is_resistance_and_continuity(pade_order, omega_l):
    line = TransmissionLine(**BASE, omega_l=omega_l)
    two_port = line.two_port(pade_order=pade_order)
    # Steady state: p_i - p_j = R q_i, q_j = -q_i. 1e-9 relative: one 2n+6 state solve.
    np.testing.assert_allclose(ct.dcgain(two_port), [[line.resistance, 1.0], [-1.0, 0.0]],
                               rtol=1e-9, atol=1e-9)


def test_two_port_signal_names_and_causality(table2_line):
    two_port = table2_line.two_port(pade_order=4)
    assert two_port.input_labels == ["q_i", "p_j"]
    assert two_port.output_labels == ["p_i", "q_j"]
    assert two_port.isctime()
    frd = table2_line.frequency_response([0.0, 1.0], model="exact")
    assert frd.input_labels == ["q_i", "p_j"] and frd.output_labels == ["p_i", "q_j"]


@pytest.mark.parametrize("order", range(1, 13))
def test_two_port_realisation_is_well_conditioned(table2_line, order):
    two_port = table2_line.two_port(pade_order=order)
    assert np.max(np.abs(two_port.A)) * table2_line.tau < 1e3
    assert np.all(np.linalg.eigvals(two_port.A).real < 0)


def _pade_error(line, order, omega):
    """Largest error of the Padé two-port against the exact-delay one, relative per element."""
    exact = line.frequency_response(omega).frdata
    pade = line.two_port(pade_order=order)(1j * omega, squeeze=False)
    return max(np.max(np.abs(pade[k, m] - exact[k, m])) / np.max(np.abs(exact[k, m]))
               for k in range(2) for m in range(2))


def test_pade_two_port_converges_to_exact_delay_response(table2_line):
    omega = np.linspace(0.0, 4.0 / table2_line.tau, 801)
    errors = [_pade_error(table2_line, n, omega) for n in range(1, 11)]
    # Measured (docs/line_model.rst): 0.56, 7.5e-2, 1.2e-2, 8.7e-4, 3.9e-5, 1.2e-6, 2.5e-8,
    # 4.1e-10, 5.2e-12, 5e-14. Monotone until the ~1e-13 rounding floor; order 8 < 1e-8.
    above_floor = [e for e in errors if e > 1e-12]
    assert all(b < a for a, b in itertools.pairwise(above_floor))
    assert errors[7] < 1e-8
    assert errors[-1] < 1e-12


def test_lossless_krus_model_equals_eq8():
    line = lossless()
    omega = np.linspace(0.0, 20.0, 2001) / line.tau
    krus = line.frequency_response(omega, model="krus").frdata
    exact = line.frequency_response(omega, model="exact").frdata
    # With R = 0 and no low-pass, G = 1 and H = 0: Fig. 8 is exactly Eq. 8. 1e-9 relative to
    # each element's scale: the tan() poles near (2k+1)π/2 amplify rounding there.
    for k in range(2):
        for m in range(2):
            scale = np.maximum(np.abs(exact[k, m]), 1.0 if (k, m) != (0, 0) else line.Z0)
            assert np.max(np.abs(krus[k, m] - exact[k, m]) / scale) < 1e-9


@pytest.mark.parametrize("k", [0, 1, 2])
def test_lossless_input_impedance_peaks_at_quarter_wave_resonances(k):
    line = lossless()
    predicted = (2 * k + 1) * math.pi / (2 * line.tau)

    def admittance(w):
        return abs(1.0 / line.frequency_response([w]).frdata[0, 0, 0])

    found = minimize_scalar(admittance, bounds=(predicted - 0.5 / line.tau,
                                                predicted + 0.5 / line.tau),
                            method="bounded", options={"xatol": 1e-10})
    # p_i/q_i = j Z0 tan(ωτ) with p_j = 0: a pole at each quarter-wave frequency.
    assert found.x == pytest.approx(predicted, rel=1e-7)
    assert 1.0 / found.fun > 1e5 * line.Z0


def test_eq8_tends_to_dc_gain_with_its_first_order_terms():
    line = TransmissionLine(**BASE)
    R, z0, tau = line.resistance, line.Z0, line.tau
    dc = np.array([[R, 1.0], [-1.0, 0.0]])
    # Taylor terms of Eq. 8 in s: [[Z0τ - R²τ/(3Z0), -τR/(2Z0)], [τR/(2Z0), τ/Z0]];
    # the last is the line's compliance A L/(ρ c²).
    slope = np.array([[z0 * tau - R**2 * tau / (3 * z0), -tau * R / (2 * z0)],
                      [tau * R / (2 * z0), tau / z0]])
    omega = np.array([0.0, 1e-7, 1e-6, 1e-5]) / tau
    resp = line.frequency_response(omega, model="exact").frdata
    np.testing.assert_array_equal(resp[:, :, 0], dc)
    for n in range(1, 4):
        derivative = (resp[:, :, n] - dc) / (1j * omega[n])
        # The next term is O(ωτ) relative: 1e-3 holds with margin at ωτ <= 1e-5.
        np.testing.assert_allclose(derivative, slope, rtol=1e-3)


def test_g_high_frequency_gain_is_the_attenuation_of_the_lossy_delay():
    line = TransmissionLine(**BASE, omega_l=math.inf)
    high = abs(line.G()(1j * 1e9))
    assert high == pytest.approx(math.exp(-line.resistance / (2 * line.Z0)), rel=1e-6)
    assert line.G()(0.0) == pytest.approx(1.0, rel=1e-15)
    assert line.H()(0.0) == pytest.approx(line.resistance, rel=1e-15)
    assert line.K()(0.0) == pytest.approx(line.Z0, rel=1e-15)


def test_delay_method_matches_control_pade(table2_line):
    omega = np.logspace(-1, 3, 50)
    ours = table2_line.delay(6)(1j * omega)
    theirs = ct.tf(*ct.pade(table2_line.tau, 6))(1j * omega)
    np.testing.assert_allclose(ours, theirs, atol=1e-12)


@pytest.mark.parametrize("name", ["length", "area", "density", "speed_of_sound"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.inf, math.nan])
def test_invalid_geometry_and_gas_name_the_argument(name, value):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        TransmissionLine(**{**BASE, name: value})


@pytest.mark.parametrize(("name", "value"), [
    ("resistance", -1.0), ("resistance", math.nan), ("kappa", 0.0), ("kappa", -1.0),
    ("omega_l", 0.0), ("omega_l", -3.0), ("omega_l", -math.inf), ("omega_l", math.nan),
])
def test_invalid_filter_parameters_name_the_argument(name, value):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        TransmissionLine(**{**BASE, name: value})


@pytest.mark.parametrize("order", [0, 1.5, "8", None])
def test_invalid_pade_order_names_the_argument(table2_line, order):
    with pytest.raises(ParameterError, match="^pade_order:"):
        table2_line.two_port(pade_order=order)


@pytest.mark.parametrize(("omega", "model", "name"), [
    ([-1.0, 2.0], "krus", "omega"), ([2.0, 1.0], "krus", "omega"), ([np.nan], "exact", "omega"),
    ([1.0], "pade", "model"),
])
def test_invalid_frequency_response_arguments_name_the_argument(table2_line, omega, model, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        table2_line.frequency_response(omega, model=model)


def test_line_is_frozen(table2_line):
    with pytest.raises(dataclasses.FrozenInstanceError):
        table2_line.length = 3.0
