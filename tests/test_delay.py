import control as ct
import numpy as np
import pytest

from compressor_control import ParameterError, pade_ss, pade_tf
from compressor_control.components.delay import Delay

TAU = 0.05  # s: the delay at which python-control's companion form reaches ~1e13 (#75)
ORDERS = range(1, 13)


@pytest.mark.parametrize("order", ORDERS)
def test_pade_tf_coefficients_match_control_pade(order):
    num, den = ct.pade(TAU, order)
    ours = pade_tf(TAU, order)
    # Both normalised to a monic denominator; the coefficients span ~30 decades, so
    # compare relative to each coefficient. 1e-9: roots → polynomial expansion rounding.
    np.testing.assert_allclose(ours.den[0][0] / ours.den[0][0][0], np.array(den) / den[0],
                               rtol=1e-9)
    np.testing.assert_allclose(ours.num[0][0] / ours.den[0][0][0], np.array(num) / den[0],
                               rtol=1e-9, atol=1e-12 * abs(num[-1] / den[0]))


@pytest.mark.parametrize("order", ORDERS)
def test_pade_ss_is_the_same_all_pass_and_well_conditioned(order):
    sys = pade_ss(TAU, order)
    omega = np.logspace(-1, 4, 300)
    reference = ct.tf(*ct.pade(TAU, order))
    # Both are unit-modulus all-passes: absolute 1e-12 is ~1e4 eps, the spread of the
    # companion-form evaluation at high frequency.
    np.testing.assert_allclose(sys(1j * omega), reference(1j * omega), atol=1e-12)
    np.testing.assert_allclose(np.abs(sys(1j * omega)), 1.0, atol=1e-13)
    assert sys(0.0) == pytest.approx(1.0, abs=1e-13)
    assert np.max(np.abs(sys.A)) * TAU < 1e3
    assert np.all(np.linalg.eigvals(sys.A).real < 0)


def test_pade_ss_phase_tracks_the_exact_delay_at_low_frequency():
    # Padé [n/n] matches e^{-τs} to O((τs)^{2n+1}); at ωτ = 1 order 6 is below 1e-10.
    omega = np.array([0.1, 1.0]) / TAU
    np.testing.assert_allclose(pade_ss(TAU, 6)(1j * omega), np.exp(-1j * omega * TAU),
                               atol=1e-10)


def test_delay_block_response_is_exact():
    block = Delay(TAU, "u", "y", "d")
    omega = np.array([0.0, 10.0, 1000.0])
    np.testing.assert_allclose(block.response(1j * omega), np.exp(-1j * omega * TAU), rtol=0)
    assert block.pade(4).input_labels == ["u"]


@pytest.mark.parametrize("order", [0, -1, 2.0, True, "3"])
def test_invalid_order_names_the_argument(order):
    with pytest.raises(ParameterError, match="^order:"):
        pade_ss(TAU, order)


@pytest.mark.parametrize("tau", [0.0, -1.0, np.inf, np.nan])
def test_invalid_tau_names_the_argument(tau):
    with pytest.raises(ParameterError, match="^tau:"):
        pade_tf(tau, 3)


def test_a_delay_blocks_pade_form_is_one_read_only_object_equal_to_pade_ss():
    """Delay.pade is built once per delay and order (a surge-line scan asks at every
    opening); its matrices cannot be written, so nobody can change it for the next caller;
    it is pade_ss to the bit, with the block's names."""
    from compressor_control.components.delay import Delay

    block = Delay(tau=0.044, input="c_i", output="c_i_delayed", name="ij")
    first, again = block.pade(8), Delay(0.044, "c_i", "c_i_delayed", "ij").pade(8)
    assert first is again and block.pade(6) is not first
    reference = pade_ss(0.044, 8)
    for m, r in zip((first.A, first.B, first.C, first.D),
                    (reference.A, reference.B, reference.C, reference.D), strict=True):
        np.testing.assert_array_equal(m, r)
        with pytest.raises(ValueError, match="read-only"):
            m[0, 0] = 1.0
    assert first.state_labels == [f"ij_x{k}" for k in range(8)]
    assert (first.input_labels, first.output_labels) == (["c_i"], ["c_i_delayed"])
