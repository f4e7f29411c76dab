import control as ct
import numpy as np
import pytest

from compressor_control import ConvergenceError, ParameterError
from compressor_control.analysis import (
    flow_reversals,
    limit_cycle,
    power_spectrum,
    surge_frequency,
    surge_periods,
)

FS = 256.0


def synthetic(f_surge=0.5, f_wave=4.0, t_final=40.0):
    """m_c = sin(2π f t); p_c carries a 4 Hz transient decaying after each downward reversal."""
    t = np.arange(0.0, t_final, 1 / FS)
    m = np.sin(2 * np.pi * f_surge * t)
    since = np.mod(t - 1 / (2 * f_surge), 1 / f_surge)  # time since the last downward crossing
    p = 1.5e5 + 1e4 * np.cos(2 * np.pi * f_surge * t) + 2e3 * np.exp(-3 * since) * np.sin(
        2 * np.pi * f_wave * since)
    return ct.TimeResponseData(t, np.vstack([m, p]), output_labels=["m_c", "p_c"], issiso=False)


def test_surge_period_of_a_sinusoid():
    res = synthetic(f_surge=0.5)
    # Linear interpolation of a sine's zero crossing at 256 Hz: error O((ω h)²) ~ 1e-6.
    np.testing.assert_allclose(surge_periods(res), 2.0, rtol=1e-6)
    assert surge_frequency(res) == pytest.approx(0.5, rel=1e-6)


def test_flow_reversals_and_the_transient_period():
    res = synthetic(f_surge=0.5, f_wave=4.0)
    rev = flow_reversals(res, t_start=2.5)
    np.testing.assert_allclose(np.diff(rev.to_reverse), 2.0, rtol=1e-6)
    # From t = 2.5 s: reversals at 3, 5, ... s; forward again 1 s (half a period) later.
    n = rev.to_forward.size
    np.testing.assert_allclose(rev.to_forward - rev.to_reverse[:n], 1.0, rtol=1e-5)
    # Peak spacing of exp(-3t) sin(8πt) is 0.25 s; the decay and the high-pass shift the
    # maxima slightly: 1 % covers it, the parabolic sub-sample vertex gives the rest.
    assert rev.mean_transient_period == pytest.approx(0.25, rel=1e-2)



def test_flow_reversals_refuse_a_record_that_is_not_uniformly_sampled():
    """The high-pass that isolates the transients is designed for one sample rate: a record
    whose steps drift by 0.1 % per second was filtered at its mean rate without a word."""
    res = synthetic()
    uneven = np.asarray(res.time) * (1 + 1e-3 * np.asarray(res.time))
    with pytest.raises(ParameterError, match="^response: must be uniformly sampled"):
        flow_reversals(ct.TimeResponseData(uneven, res.outputs, output_labels=["m_c", "p_c"],
                                           issiso=False))

def test_power_spectrum_peaks_at_the_tone():
    t = np.arange(0.0, 64.0, 1 / FS)
    y = 1e3 * np.sin(2 * np.pi * 3.0 * t)
    res = ct.TimeResponseData(t, np.vstack([y, y]), output_labels=["m_c", "p_c"], issiso=False)
    psd = power_spectrum(res, "p_c", segment=16.0)
    assert psd.peak_frequency() == pytest.approx(3.0, abs=1 / 16)
    # Parseval: the PSD integrates to the signal's variance (A²/2) within the Hann leakage.
    assert psd.band_power(0.0, 128.0) == pytest.approx(1e6 / 2, rel=1e-2)


def test_limit_cycle_closes_and_reports_the_period():
    res = synthetic()
    cycle = limit_cycle(res, 1e5, cycles=2)
    assert cycle.period == pytest.approx(2.0, rel=1e-6)
    assert cycle.m_dot[0] == cycle.m_dot[-1]


def test_errors_name_the_problem():
    res = synthetic()
    with pytest.raises(ParameterError, match="^output:"):
        power_spectrum(res, "p_2")
    with pytest.raises(ParameterError, match="^t_start:"):
        surge_periods(res, t_start=1e3)
    t = np.arange(0, 10, 1 / FS)
    calm = ct.TimeResponseData(t, np.vstack([np.ones_like(t), np.ones_like(t)]),
                               output_labels=["m_c", "p_c"], issiso=False)
    with pytest.raises(ConvergenceError, match="not in surge"):
        surge_frequency(calm)
    with pytest.raises(ConvergenceError, match="cycles"):
        limit_cycle(calm, 1e5)


def test_surge_features_recover_a_known_periodic_signal():
    from compressor_control.analysis import surge_features

    f0 = 0.64  # Hz, a surge cycle of the rig
    t = np.arange(0.0, 60.0, 1 / FS)
    m = np.sin(2 * np.pi * f0 * t) - 0.1  # two reversals per cycle
    truth = np.array([8e3, 2.5e3, 1e3, 400.0, 150.0])
    p = 1.55e5 + sum(a * np.cos(2 * np.pi * (k + 1) * f0 * t + 0.3 * k)
                     for k, a in enumerate(truth))
    p = p + 10.0 * np.random.default_rng(1).standard_normal(t.size)
    res = ct.TimeResponseData(t, np.vstack([m, p]), output_labels=["m_c", "p_c"],
                              issiso=False)
    features = surge_features(res, t_start=5.0)
    # The reversals are interpolated linearly: the frequency to 1e-5; the fit of whole cycles
    # leaves noise only: amplitudes within 0.5 % (10 Pa noise on 150 Pa at 2e4 samples),
    # mean within 1 Pa; the sampled peak-to-peak within 0.5 % of the analytic one.
    assert features.frequency == pytest.approx(f0, rel=1e-5)
    np.testing.assert_allclose(features.harmonics, truth, rtol=5e-3)
    assert features.mean == pytest.approx(1.55e5, abs=1.0)
    phase = np.linspace(0, 2 * np.pi, 100001)
    clean = sum(a * np.cos((k + 1) * phase + 0.3 * k) for k, a in enumerate(truth))
    assert features.peak_to_peak == pytest.approx(np.ptp(clean), rel=5e-3)
    with pytest.raises(ParameterError, match="^harmonics:"):
        surge_features(res, harmonics=0)
