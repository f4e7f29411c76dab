"""Kinks tracked: the simulator keeps its fourth order through them.

A kink is an instant where a derivative of the solution jumps: the start from a given state,
the corners of inputs that declare them, relay switches, actuator saturation and rate limits,
and their echoes a delay τ later. The steps land on them and no interpolation stencil
straddles one; these tests measure the order that buys under step halving, on the
benchmarks' closed-form model (Moore–Greitzer cubic and square-root throttle: smooth
everywhere else, so the kinks are the only non-smooth points):

* after the kinked start, against an independent jitcdde solution (``benchmarks/
  dde_reference.py``), for ω_l = 2/τ and ω_l = ∞ (a neutral line: the kinks never smooth);
* at declared input corners, relay switches and actuator limits, by self-convergence;
* an undeclared corner: second order, as the simulation docs state.

The errors are read where every run has a step: at the coarsest run's steps, which the
finer runs share, or at the ends of runs of different lengths where the kinks fall at
instants of their own (relay switches, actuator limits: an output resampled a fraction δ of
a step after a kink has an error of order δ h³, which looks like third order at a fixed
instant until h falls below δ).
"""

import dataclasses
import itertools
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import compressor_control as cc
from compressor_control import surge_control as sc
from compressor_control.simulation.history import stencil

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
import closed_form

#: Fourth order less a margin for the pre-asymptotic range: the issue's bound.
FOURTH_ORDER = 2**3.5
HALVINGS = (23, 46, 92, 184)  # steps per delay: the default step (τ/23), halved three times


def p_c_at_the_coarse_steps(rig, t_final, throttle, steps_per_delay, **options):
    """p_c of runs at each step in ``steps_per_delay``, sampled at the coarsest run's steps."""
    tau = rig.pipeline.tau
    rate = steps_per_delay[0] / tau
    runs = []
    for n in steps_per_delay:
        # max_step a hair above τ/n: the simulator takes exactly n steps per delay.
        response = rig.simulate(t_final, closed_form.SPEED, throttle, output_rate=rate,
                                max_step=tau / n * (1 + 1e-9), **options)
        assert response.params["steps_per_delay"] == n
        runs.append(np.asarray(response.outputs[list(response.output_labels).index("p_c")]))
    return response.time, runs


def p_c_at_the_ends(rig, ends, throttle, steps_per_delay, **options):
    """p_c at the end of runs to each time in ``ends``, at each step in ``steps_per_delay``:
    one row per step."""
    tau = rig.pipeline.tau
    rows = []
    for n in steps_per_delay:
        row = []
        for end in ends:
            response = rig.simulate(end, closed_form.SPEED, throttle, output_rate=1.0 / end,
                                    max_step=tau / n * (1 + 1e-9), **options)
            assert response.time[-1] == pytest.approx(end, rel=1e-12)
            row.append(response.outputs[list(response.output_labels).index("p_c")][-1])
        rows.append(np.array(row))
    return rows


def halving_ratios(errors):
    return [a / b for a, b in itertools.pairwise(errors)]


def fitted_order(errors):
    """The order of a least-squares fit of log2(error) against the number of halvings."""
    return -np.polyfit(np.arange(len(errors)), np.log2(errors), 1)[0]


def self_convergence(runs, scale=None):
    """Differences of successive runs relative to ``scale`` (default: the finest run's
    peak-to-peak)."""
    scale = np.ptp(runs[-1]) if scale is None else scale
    return [np.max(np.abs(a - b)) / scale for a, b in itertools.pairwise(runs)]


@pytest.mark.parametrize("omega_l_tau", [2.0, math.inf], ids=["omega_l=2/tau", "omega_l=inf"])
def test_kinked_start_converges_at_fourth_order_against_jitcdde(omega_l_tau):
    pytest.importorskip("jitcdde", reason="the bench extra: pip install -e '.[bench]'")
    import dde_reference

    rig = closed_form.system(omega_l_tau)
    time, runs = p_c_at_the_coarse_steps(rig, 2.0, closed_form.OPENING, HALVINGS,
                                         initial_state=closed_form.initial_state(rig))
    # jitcdde at 1e-13 is within 3e-12 (ω_l = 2/τ) and 8e-12 (∞) of its solution at 1e-14,
    # over ten times below the finest run's error (measured 4e-11 and 2e-9 of the p-p).
    with dde_reference.Reference(rig) as solver:
        reference = solver.p_c(time, tolerance=1e-13)
    errors = [np.max(np.abs(run - reference)) / np.ptp(reference) for run in runs]
    assert errors[0] < 1e-5  # the default step: the paper-level accuracy
    assert min(halving_ratios(errors)) >= FOURTH_ORDER, errors


def off_grid_corners(rig):
    """Two corners of a throttle closing into surge, a fifth of a step past a step of the
    coarsest run: 1/5, 2/5, 4/5, 3/5 of a step in the finer ones. Never on a step or half
    step, nor at a third of a step, where RK4's quadrature of a corner happens to be exact."""
    h = rig.pipeline.tau / HALVINGS[0]
    return np.array([16, 633]) * h + h / 5, np.array([0.5, 0.25])


def test_declared_input_corners_keep_fourth_order():
    rig = closed_form.system()
    closing = cc.piecewise_linear(*off_grid_corners(rig))
    _, runs = p_c_at_the_coarse_steps(rig, 3.0, closing, HALVINGS)
    assert min(halving_ratios(self_convergence(runs))) >= FOURTH_ORDER


def test_an_undeclared_corner_costs_second_order():
    rig = closed_form.system()
    corners, values = off_grid_corners(rig)
    plain = lambda t: np.interp(t, corners, values)  # noqa: E731  (no breakpoints)
    _, runs = p_c_at_the_coarse_steps(rig, 3.0, plain, HALVINGS)
    ratios = halving_ratios(self_convergence(runs))
    assert all(2**1.5 <= r <= 2**2.5 for r in ratios), ratios  # measured: 3.8 and 4.3


def test_relay_switches_keep_fourth_order():
    """Located events fall anywhere in a step, so the error constant varies from run to run
    (and is large while the line settles after a switch of ω_l τ from 1.4 to 4, measured:
    ratios 21, 8.5, 19, 22 over N = 23 ... 368 at t = 1.75 s): the order is fitted over four
    halvings, at the ends of runs of 21 lengths."""
    rig = closed_form.system()
    closing = cc.piecewise_linear(*off_grid_corners(rig))
    ends = np.arange(1.0, 3.01, 0.1)  # the switches: near 1.60 s and 2.10 s
    for hysteresis in (0.05, 0.09):
        relay = cc.SwitchedCutoff(positive=1.4, negative=4.0, hysteresis=hysteresis)
        runs = p_c_at_the_ends(rig, ends, closing, (*HALVINGS, 2 * HALVINGS[-1]),
                               switched_cutoff=relay)
        errors = self_convergence(runs)
        assert fitted_order(errors) >= 3.5, (hysteresis, errors)


def test_actuator_saturation_and_rate_limits_keep_fourth_order():
    rig = dataclasses.replace(
        closed_form.system(), bleed_valve=cc.SquareRootThrottle(gain=0.01),
        actuators={"bleed_opening": cc.Actuator(time_constant=0.02, opening_rate=5.0,
                                                closing_rate=0.1)})
    target = rig.equilibrium(closed_form.SPEED, 0.30, bleed_opening=0.1)
    control = sc.proportional(1.08e-4, measurement="p_2", actuator="bleed_opening",
                              setpoint=target.p_2, bias=0.1)
    closing = cc.piecewise_linear([0.0, 3.0], [0.5, 0.3])
    runs = p_c_at_the_ends(rig, np.arange(0.5, 6.01, 0.25), closing, HALVINGS,
                           bleed_opening=0.1, controller=control)
    response = rig.simulate(6.0, closed_form.SPEED, closing, bleed_opening=0.1,
                            controller=control)
    position = np.asarray(response.outputs[list(response.output_labels).index(
        "bleed_position")])
    rate = np.gradient(position, response.time)
    # The limits do act: the valve closes at its closing rate (measured: a quarter of the
    # time) and then stays shut (a seventh).
    assert np.mean(np.abs(rate + 0.1) < 1e-6) > 0.1
    assert np.mean(position < 1e-12) > 0.1
    assert min(halving_ratios(self_convergence(runs))) >= FOURTH_ORDER


def test_a_run_that_ends_just_after_a_kink_ends_on_its_end():
    """The last step never passes the end (it once did, when a kink fell less than
    MIN_GAP of a step before it, and the end state was then extrapolated)."""
    rig = closed_form.system()
    h = rig.pipeline.tau / HALVINGS[0]
    corner = 40 * h + 0.97 * h  # 0.03 steps before the grid point at 41 h
    closing = cc.piecewise_linear([0.0, corner], [0.5, 0.3])
    runs = p_c_at_the_ends(rig, [41 * h], closing, HALVINGS)
    errors = self_convergence(runs, scale=runs[-1][0])
    assert min(halving_ratios(errors)) >= FOURTH_ORDER, errors


def piecewise_cubic(t, kinks):
    """A continuous function, cubic between ``kinks``, its slope jumping at each."""
    value = 0.3 * t**3 - 2.0 * t**2 + t + 1.0
    for j, kink in enumerate(kinks):
        value = value + (j + 1.5) * np.maximum(t - kink, 0.0)
    return value


@settings(max_examples=200, deadline=None, derandomize=True)
@given(kinks=st.lists(st.floats(1.0, 29.0), min_size=0, max_size=4, unique=True),
       q=st.floats(0.0, 30.0))
def test_stencils_never_straddle_a_kink(kinks, q):
    """The grid of a run: integer steps, plus the kinks it landed on, flagged."""
    T = np.union1d(np.arange(31.0), kinks)
    K = np.isin(T, kinks).astype(np.int8)
    k = int(np.searchsorted(T, q, side="right") - 1)
    k = min(k, T.size - 1)
    nodes, w = np.zeros(4, dtype=np.int64), np.zeros(4)
    count = stencil(T, K, 0, T.size - 1, 1.0, q, k, nodes, w)
    used = T[nodes[:count]]
    inside = T[(T > used.min()) & (T < used.max())]
    assert not np.any(np.isin(inside, kinks)), (used, kinks)
    assert used.min() <= q <= used.max()
    assert math.isclose(w[:count].sum(), 1.0, rel_tol=1e-12)
    if count == 4:  # within one cubic piece: exact
        y = piecewise_cubic(T, kinks)
        assert math.isclose(float(w[:count] @ y[nodes[:count]]),
                            float(piecewise_cubic(np.array(q), kinks)), rel_tol=1e-11,
                            abs_tol=1e-10)
