"""The pipeline transient after each flow reversal: damped modes against known truths."""

import control as ct
import numpy as np
import pytest

from compressor_control import ConvergenceError, ParameterError
from compressor_control.analysis import damped_modes, reversal_transients

FS = 256.0
F_SURGE = 0.55
# The transients rung after a reversal into reverse flow and after the recovery (Hz, ζ).
INTO_REVERSE, RECOVERY = (4.6, 0.16), (3.9, 0.10)


def _pole(frequency, zeta):
    """s of a mode with damped frequency ``frequency`` (Hz) and damping ratio ``zeta``."""
    wd = 2 * np.pi * frequency
    return complex(-zeta * wd / np.sqrt(1 - zeta**2), wd)


def _ringing(t, events, mode, amplitude):
    """The sum of a damped sine started at each event: every tail is the same exponential."""
    s = _pole(*mode)
    since = t[:, None] - events[None, :]
    return amplitude * np.where(since > 0, np.exp(s.real * since) * np.sin(s.imag * since),
                                0.0).sum(axis=1)


def surge_record(noise=0.0, seed=0, t_final=40.0):
    """m_c = sin(2π f t); p_c: a slow surge wave plus a different transient after each
    direction of reversal, and optionally white measurement noise of ``noise`` Pa."""
    t = np.arange(0.0, t_final, 1 / FS)
    m = np.sin(2 * np.pi * F_SURGE * t)
    period = 1 / F_SURGE
    down = np.arange(0.5 * period, t_final, period)
    up = np.arange(period, t_final, period)
    p = (1.5e5 + 1e4 * np.cos(2 * np.pi * F_SURGE * t) + _ringing(t, down, INTO_REVERSE, 3e3)
         + _ringing(t, up, RECOVERY, 2e3))
    p += noise * np.random.default_rng(seed).standard_normal(t.size)
    return ct.TimeResponseData(t, np.vstack([m, p]), output_labels=["m_c", "p_c"], issiso=False)


def test_damped_modes_are_exact_for_a_sum_of_exponentials():
    t = np.arange(0.0, 0.6, 1 / FS)
    s = [_pole(4.6, 0.16), -2.0]
    y = 5.0 * np.exp(s[0].real * t) * np.cos(s[0].imag * t + 0.3) + 2.0 * np.exp(s[1] * t) + 1.0
    modes = damped_modes(t, y, order=4)
    upper = modes.poles[modes.frequency > 1]
    # Four exponentials, four modes, no noise: exact up to the SVD's rounding.
    assert upper[0] == pytest.approx(s[0], rel=1e-8)
    assert modes.frequency[modes.frequency > 1][0] == pytest.approx(4.6, rel=1e-8)
    assert modes.damping_ratio[modes.frequency > 1][0] == pytest.approx(0.16, rel=1e-7)
    # y = Σ Re(a e^{st}): the pair's a = 5 e^{0.3i}, the decay's 2, the constant's 1.
    amplitude = dict(zip(np.round(modes.poles, 6), modes.amplitudes, strict=True))
    assert amplitude[np.round(upper[0], 6)] == pytest.approx(5.0 * np.exp(0.3j), rel=1e-7)
    reals = sorted((p.real, a.real) for p, a in amplitude.items() if p.imag == 0)
    np.testing.assert_allclose([a for _, a in reals], [2.0, 1.0], rtol=1e-7)


def test_each_direction_gets_its_own_transient():
    fits = reversal_transients(surge_record(), t_start=2.0)
    # Each window holds exactly seven exponentials (the constant, the surge wave's pair, both
    # transients' pairs: every earlier event's tail is the same mode), so the default order 8
    # recovers both modes to the SVD's rounding, at every reversal.
    for found, (frequency, zeta) in ((fits.into_reverse, INTO_REVERSE),
                                     (fits.recovery, RECOVERY)):
        assert found.missed.size == 0 and found.times.size >= 19
        np.testing.assert_allclose(found.frequency, frequency, rtol=1e-6)
        np.testing.assert_allclose(found.damping_ratio, zeta, rtol=1e-5)
        assert found.frequency_spread < 1e-6 and found.window_scatter.max() < 1e-6


def test_a_forced_response_is_no_transient():
    """After each recovery p_c rises along a smooth step (tanh, 0.1 s): a forced response, not
    a sum of exponentials. Fitted modes move with the window, so it is reported as missed."""
    record = surge_record()
    t = np.asarray(record.time)
    up = np.arange(1 / F_SURGE, t[-1], 1 / F_SURGE)
    since = t[:, None] - up[None, :]
    rise = 2e3 * np.where(since > 0, np.tanh(since / 0.1), 0.0).sum(axis=1)
    outputs = np.asarray(record.outputs).copy()
    outputs[1] += rise - _ringing(t, up, RECOVERY, 2e3)
    fits = reversal_transients(ct.TimeResponseData(t, outputs, output_labels=["m_c", "p_c"],
                                                   issiso=False), t_start=2.0)
    assert fits.recovery.times.size == 0 and fits.recovery.missed.size >= 19


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_measurement_noise_costs_a_stated_accuracy(seed):
    """White noise of 1 % of p_c's swing (200 Pa): 7 % of the transient into reverse (3 kPa).

    Noise moves the mode between the window shares (window scatter: median 7-9 %, up to
    18 %), so ``stability`` is raised to 0.2. Measured over these seeds: no reversal missed;
    the mean frequency +0.7 to +1.5 % (a mode that decays by e^-2.6 over its window is fitted
    with a bias at this signal-to-noise), its scatter over the reversals 2.0-2.4 %; ζ -5 to
    +0.1 %, scatter 11 %. Bounds: 2 % and 8 % on the means, 3 % and 15 % on the scatter. The
    weaker recovery transient (2 kPa, ζ = 0.1) is found after only 1 to 3 of 20 reversals at
    this noise; the others are reported as missed."""
    record = surge_record(noise=200.0, seed=seed)
    fits = reversal_transients(record, t_start=2.0, stability=0.2)
    found = fits.into_reverse
    assert found.missed.size <= 1 and found.times.size >= 20
    assert found.mean_frequency == pytest.approx(INTO_REVERSE[0], rel=0.02)
    assert found.mean_damping_ratio == pytest.approx(INTO_REVERSE[1], rel=0.08)
    assert found.frequency_spread < 0.03 * INTO_REVERSE[0]
    assert found.damping_spread < 0.15 * INTO_REVERSE[1]
    assert fits.recovery.times.size + fits.recovery.missed.size == 20


def test_small_step_response_gives_the_linearised_line_mode(coupled):
    """Nonlinear small-amplitude response against the linearisation (Padé 12)."""
    speed = 15723.0
    opening = 1.3 * float(coupled.surge_line([speed]).throttle_opening[0])  # stable
    s = coupled.poles(coupled.equilibrium(speed, opening), pade_order=12)
    line_mode = s[np.argmin(np.abs(s.imag - 2 * np.pi * 4.97))]
    res = coupled.simulate(1.2, speed, lambda t: opening * (1 + 1e-3 * (t > 0.05)))
    t = np.asarray(res.time)
    p_c = np.asarray(res.outputs)[list(res.output_labels).index("p_c")]
    keep = (t >= 0.1) & (t <= 1.1)
    modes = damped_modes(t[keep], p_c[keep] - p_c[keep].mean(), order=12)
    fitted = modes.poles[np.argmin(np.abs(modes.poles - line_mode))]
    # A 0.1 % step: the nonlinear terms are ~1e-3 of the response; seen 7e-4 on the real part.
    assert fitted == pytest.approx(line_mode, rel=1e-3)
    assert abs(fitted.real - line_mode.real) < 2e-3 * abs(line_mode.real)


def test_a_window_without_the_band_reports_the_reversal():
    fits = reversal_transients(surge_record(), t_start=2.0, band=(20.0, 60.0))
    assert fits.into_reverse.times.size == 0 and fits.into_reverse.missed.size >= 19
    with pytest.raises(ConvergenceError, match="no transient was found"):
        fits.into_reverse.mean_frequency  # noqa: B018


def test_bad_input_is_named():
    record = surge_record()
    with pytest.raises(ParameterError, match="band"):
        reversal_transients(record, band=(5.0, 2.0))
    with pytest.raises(ParameterError, match="band"):
        reversal_transients(record, band=(-1.0, 2.0))
    with pytest.raises(ParameterError, match="window"):
        reversal_transients(record, window=0.0)
    with pytest.raises(ParameterError, match="order"):
        reversal_transients(record, order=1)
    with pytest.raises(ParameterError, match="output"):
        reversal_transients(record, "p_2")
    flat = ct.TimeResponseData(record.time, np.vstack([np.ones_like(record.time)] * 2),
                               output_labels=["m_c", "p_c"], issiso=False)
    with pytest.raises(ConvergenceError, match="not in surge"):
        reversal_transients(flat)
    outputs = np.asarray(record.outputs).copy()
    outputs[1, 100] = np.nan
    with pytest.raises(ParameterError, match="response.*NaN"):
        reversal_transients(ct.TimeResponseData(record.time, outputs,
                                                output_labels=["m_c", "p_c"], issiso=False))
    uneven = np.asarray(record.time) * (1 + 1e-3 * np.asarray(record.time))
    with pytest.raises(ParameterError, match="response.*uniformly sampled"):
        reversal_transients(ct.TimeResponseData(uneven, record.outputs,
                                                output_labels=["m_c", "p_c"], issiso=False))
    t = np.arange(0.0, 0.1, 1 / FS)
    with pytest.raises(ParameterError, match="order"):
        damped_modes(t, np.sin(t), order=20)
    with pytest.raises(ParameterError, match="values"):
        damped_modes(t, np.full_like(t, np.nan), order=2)
    with pytest.raises(ParameterError, match="time"):
        damped_modes(t[::-1], np.sin(t), order=2)
