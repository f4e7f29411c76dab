import itertools

import control as ct
import numpy as np
import pytest
from scipy.integrate import simpson

from compressor_control import (
    ConvergenceError,
    ParameterError,
    SquareRootThrottle,
    SwitchedCutoff,
    piecewise_linear,
)
from compressor_control.analysis import flow_reversals, surge_periods
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0


def into_surge(t):
    """Close the throttle from 0.5 (stable) to 0.25 (left of the surge line, 0.333) in 1 s."""
    return np.where(t < 1.0, 0.5 - 0.25 * t, 0.25)


@pytest.mark.parametrize("options", [{}, {"pressure_dependent": True},
                                     {"switched_cutoff": SwitchedCutoff(positive=1.4,
                                                                        negative=4.0)}])
def test_default_start_is_a_consistent_steady_state(coupled, options):
    res = coupled.simulate(3.0, SPEED, 0.5, **options)
    # Equilibrium, line states and wave history all consistent: only rounding moves
    # (1e-12 relative of the 1.6 bar and 4.7 kg/s levels).
    for k in range(5):
        y = res.outputs[k]
        assert np.ptp(y) <= 1e-12 * abs(y[0]) + 1e-12


def test_greitzer_only_steady_state_and_output_sampling(greitzer):
    res = greitzer.simulate(2.0, SPEED, 0.6)
    assert np.ptp(res.outputs[2]) < 1e-12 * res.outputs[2][0]
    np.testing.assert_allclose(np.diff(res.time), 1 / 256.0, rtol=1e-9)
    assert res.output_labels == ["m_c", "p_c", "p_2", "m_t", "m_p"]
    np.testing.assert_array_equal(res.outputs[1], res.outputs[2])  # p_c = p_2 without a line


def test_step_divides_the_delay(coupled):
    res = coupled.simulate(1.0, SPEED, 0.5, max_step=1e-3)
    n = res.params["steps_per_delay"]
    assert coupled.pipeline.tau / res.params["step"] == pytest.approx(n, rel=1e-12)
    assert res.params["step"] <= 1e-3
    assert res.output_labels == ["m_c", "p_c", "p_2", "m_t", "m_p", "omega_l"]


@pytest.mark.slow
def test_agrees_with_input_output_response_of_the_pade_model(coupled):
    res = coupled.simulate(6.0, SPEED, into_surge)
    sys = coupled.nonlinear_system(pade_order=8)
    x0 = coupled.steady_state(coupled.equilibrium(SPEED, 0.5), pade_order=8)
    u = np.vstack([np.full_like(res.time, SPEED), into_surge(res.time)])
    ref = ct.input_output_response(sys, res.time, u, x0,
                                   solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-6})
    ours, theirs = surge_periods(res), surge_periods(ref)
    assert ours.size >= 2
    # The bound is 1 %; measured 3e-8 (Padé 8 is 4e-10 accurate up to 4/τ).
    np.testing.assert_allclose(ours, theirs, rtol=1e-5)
    # p_c waveforms: measured 4.5e-7 of the 21 kPa peak-to-peak; 1e-4 leaves room for
    # the reference's rtol = 1e-6.
    assert np.max(np.abs(res.outputs[1] - ref.outputs[1])) < 1e-4 * np.ptp(res.outputs[1])


def test_surge_period_converges_under_step_halving(coupled):
    periods = [surge_periods(coupled.simulate(12.0, SPEED, into_surge, max_step=step),
                             t_start=4.0).mean() for step in (4e-3, 2e-3, 1e-3)]
    # The bound is 0.5 %; measured 5.5e-8 and 4e-9 (RK4 and exact delays).
    assert abs(periods[1] / periods[0] - 1) < 1e-6
    assert abs(periods[2] / periods[1] - 1) < 1e-6


def test_greitzer_limit_cycle_repeats(greitzer):
    res = greitzer.simulate(40.0, SPEED, into_surge)
    periods = surge_periods(res, t_start=10.0)
    assert periods.size >= 10
    # Cycle to cycle within 0.5 % (the issue); measured 3.5e-6 (crossing interpolation).
    assert np.ptp(periods) / periods.mean() < 5e-3
    t, p = res.time, res.outputs[1]
    starts = flow_reversals(res, t_start=10.0).to_reverse
    amplitudes = [np.ptp(p[(t >= a) & (t < b)]) for a, b in itertools.pairwise(starts)]
    assert np.ptp(amplitudes) / np.mean(amplitudes) < 5e-3


@pytest.mark.parametrize("pipeline", [False, True])
def test_plenum_mass_is_conserved_over_a_cycle(pipeline):
    rig = van_helvoirt_2007(pipeline=pipeline)
    res = rig.simulate(12.0, SPEED, into_surge, output_rate=4096.0)
    a, b = flow_reversals(res, t_start=5.0).to_reverse[:2]
    sel = (res.time >= a) & (res.time <= b)
    t, m_p, m_t, p_2 = res.time[sel], res.outputs[4][sel], res.outputs[3][sel], res.outputs[2][sel]
    stored = rig.plenum_volume / rig.sound_speed**2 * (p_2[-1] - p_2[0])
    net = simpson(m_p - m_t, x=t)
    # V/c² Δp_2 = ∫(ṁ_p - ṁ_t) dt; Simpson at 4096 Hz integrates the resampled outputs to
    # ~1e-7 of the throughput ∫|ṁ_p| dt.
    assert abs(stored - net) < 1e-6 * simpson(np.abs(m_p), x=t)


def test_switched_cutoff_uses_two_values_with_hysteresis(coupled):
    switch = SwitchedCutoff(positive=1.4, negative=4.0, hysteresis=0.1)
    res = coupled.simulate(12.0, SPEED, into_surge, switched_cutoff=switch, output_rate=2048.0)
    tau = coupled.pipeline.tau
    omega_l, m_c = res.outputs[5], res.outputs[0]
    np.testing.assert_allclose(np.unique(omega_l), [1.4 / tau, 4.0 / tau], rtol=1e-12)
    changes = np.flatnonzero(np.diff(omega_l) != 0) + 1
    to_negative = changes[omega_l[changes] > 2.0 / tau]
    to_positive = changes[omega_l[changes] < 2.0 / tau]
    # The relay switches once per crossing of the band, after the flow has crossed it.
    assert np.all(m_c[to_negative] < -0.1 + 1e-3)
    assert np.all(m_c[to_positive] > 0.1 - 1e-3)
    reversals = flow_reversals(res)
    # No chatter: exactly one switch each way per flow reversal.
    assert to_negative.size == reversals.to_reverse.size
    assert to_positive.size == reversals.to_forward.size


def test_pressure_dependent_line_changes_the_transients_not_the_mean(coupled):
    base = coupled.simulate(20.0, SPEED, into_surge)
    varying = coupled.simulate(20.0, SPEED, into_surge, pressure_dependent=True)
    # The surge cycle is set by the compressor and plenum: the period moves by < 2 %.
    assert surge_periods(varying, t_start=5).mean() == pytest.approx(
        surge_periods(base, t_start=5).mean(), rel=2e-2)
    assert not np.allclose(varying.outputs[1], base.outputs[1], rtol=1e-4)


def test_small_step_matches_the_exact_delay_linearisation(coupled):
    op = coupled.equilibrium(SPEED, 0.5)
    dy = 1e-3
    res = coupled.simulate(2.0, SPEED, 0.5 + dy, initial_state=op, output_rate=512.0)
    lin = coupled.linearize(op, pade_order=10)
    ref = ct.forced_response(lin, res.time, np.vstack([np.zeros_like(res.time),
                                                       np.full_like(res.time, dy)]))
    deviation = res.outputs[1] - op.p_c
    # Nonlinear (exact delay) against linear (Padé 10): the quadratic term dominates,
    # 1.7e-3 relative at δy = 1e-3 (test_system measures the same with the Padé model).
    assert np.max(np.abs(deviation - ref.outputs[1])) < 3e-3 * np.max(np.abs(ref.outputs[1]))


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"t_final": 0.0}, "t_final"), ({"output_rate": -1.0}, "output_rate"),
    ({"max_step": 0.0}, "max_step"), ({"throttle_opening": lambda t: 1.0 + t}, "throttle_opening"),
    ({"speed": 30000.0}, "speed"), ({"speed": lambda t: np.nan * t}, "speed"),
    ({"initial_state": [1.0]}, "initial_state"), ({"switched_cutoff": (1.4, 4.0)},
                                                   "switched_cutoff"),
])
def test_invalid_simulation_arguments_name_the_argument(coupled, kwargs, name):
    args = {"t_final": 1.0, "speed": SPEED, "throttle_opening": 0.5, **kwargs}
    with pytest.raises(ParameterError, match=f"^{name}:"):
        coupled.simulate(args.pop("t_final"), args.pop("speed"), args.pop("throttle_opening"),
                         **args)


def test_line_variants_need_a_line(greitzer):
    with pytest.raises(ParameterError, match="^pressure_dependent:"):
        greitzer.simulate(1.0, SPEED, 0.5, pressure_dependent=True)


def test_unsupported_throttle_is_named(greitzer):
    class Custom(SquareRootThrottle):
        pass

    import dataclasses

    rig = dataclasses.replace(greitzer, throttle=Custom(gain=1e-3))
    res = rig.simulate(0.5, SPEED, 0.5, initial_state=[3.0, 1.5e5])  # a subclass is supported
    assert res.outputs.shape[0] == 5

    class Foreign:
        def mass_flow(self, p_up, p_down, opening):
            return 0.0

        flow_derivatives = upstream_pressure = mass_flow

    # The compiled laws know the package's two valve kinds: anything else is refused when
    # the system is built, for every analysis alike.
    with pytest.raises(ParameterError, match="^throttle:"):
        dataclasses.replace(greitzer, throttle=Foreign())


def test_failure_raises_with_the_time(greitzer):
    import dataclasses

    # A 1 cm³ plenum started in strong reverse flow is emptied within the first step.
    rig = dataclasses.replace(greitzer, plenum_volume=1e-6)
    with pytest.raises(ConvergenceError, match="simulation failed at t ="):
        rig.simulate(1.0, SPEED, 1.0, initial_state=[-50.0, 1.2e5], max_step=5e-2)


def test_records_at_a_fine_rate_start_at_the_equilibrium(coupled):
    """The first output samples' stencils reach into the constant history before t = 0: it
    holds the first sample's outputs, so a run from the equilibrium starts there (a slowly
    closing throttle moves ṁ_c by < 1e-6 kg/s in 2 ms)."""
    res = coupled.simulate(0.5, SPEED, into_surge, output_rate=4096.0)
    op = coupled.equilibrium(SPEED, 0.5)
    early = res.time <= 2e-3
    np.testing.assert_allclose(res.outputs[0][early], op.m_dot, atol=1e-6)
    np.testing.assert_allclose(res.outputs[1][early], op.p_c, rtol=1e-9)


def test_chunks_do_not_change_the_run(coupled, capsys):
    """The kernel is called in chunks (a Ctrl-C is seen between them; the progress bar takes
    40): a chunk ends after a whole step, so a run in 40 chunks is bit-identical to one."""
    closing = piecewise_linear([0.0, 2.0], [0.6, 0.25])
    whole = coupled.simulate(30.0, SPEED, closing)
    chunked = coupled.simulate(30.0, SPEED, closing, progress=True)
    assert "simulating [" in capsys.readouterr().err
    np.testing.assert_array_equal(chunked.outputs, whole.outputs)
    np.testing.assert_array_equal(chunked.states, whole.states)
