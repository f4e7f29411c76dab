"""Surge-control loop analysis on the exact characteristic roots (``delay="exact"``, the
default of stable_gain_range, analyse_loop and root_locus), against the Padé-based
analysis and against the nonlinear closed loop in the simulator."""

import dataclasses

import numpy as np
import pytest

from compressor_control import Actuator, ApproximationWarning, IECValve, ParameterError
from compressor_control import surge_control as sc
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0
BLEED = IECValve(kv=300.0, x_t=0.7, temperature=302.6)


@pytest.fixture(scope="module")
def loop():
    """The paper's coupled rig with a bleed valve behind a first-order actuator (no rate
    limits, so that small signals stay linear), 3 % beyond the surge line: P control of
    the bleed valve on p_2 has a window of stabilising gains."""
    rig = dataclasses.replace(van_helvoirt_2007(pipeline=True), bleed_valve=BLEED,
                              actuators={"bleed_opening": Actuator(time_constant=0.02)})
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    window = sc.stable_gain_range(rig, op, actuator="bleed_opening", measurement="p_2")
    return rig, op, window


def p_control(op, k):
    return sc.proportional(k, measurement="p_2", actuator="bleed_opening", setpoint=op.p_2,
                           bias=0.1)


def test_the_exact_window_is_the_pade_window_on_the_papers_rig(loop):
    rig, op, (lo, hi) = loop
    pade = sc.stable_gain_range(rig, op, actuator="bleed_opening", measurement="p_2",
                                delay="pade")
    # The issue asks 1e-3. The window's ends are crossings at 4 and 31 rad/s, where ωτ <=
    # 1.4 and Padé 8's phase error is below 1e-10: measured 1e-13 relative, asserted 1e-9.
    np.testing.assert_allclose((lo, hi), pade, rtol=1e-9)
    assert 5e-5 < lo < hi < 3e-4


@pytest.mark.parametrize(("end", "factor", "stable"),
                         [(0, 0.7, False), (0, 1.3, True), (1, 0.7, True), (1, 1.3, False)])
def test_the_verdict_is_what_the_nonlinear_loop_does_after_a_throttle_pulse(
        loop, end, factor, stable):
    rig, op, window = loop
    k = factor * window[end]
    analysis = sc.analyse_loop(rig, op, p_control(op, k))
    assert analysis.stable == stable and not analysis.disagreeing
    # A 1.7 % throttle pulse for 0.1 s: the slowest mode grows or decays at 0.16 to 0.8 /s
    # (the exact rightmost roots), so over 10 s the p_2 excursion changes by e^1.3 or more
    # (measured x0.25 and x3.7e-4 decaying, x4.2 and x26 growing). The verdict is the sign.
    T = 10.0
    rate = analysis.exact_roots[0].real
    assert (rate < 0) == stable and abs(rate) * (T - 1.3) > 1.2

    def pulse(t):
        return np.where((t > 0.1) & (t < 0.2), 0.305, 0.30)

    res = rig.simulate(T, SPEED, pulse, bleed_opening=0.1, controller=p_control(op, k),
                       initial_state=op)
    t, p_2 = res.time, res.outputs[res.output_labels.index("p_2")] - op.p_2
    early = np.max(np.abs(p_2[(t > 0.3) & (t < 1.3)]))
    late = np.max(np.abs(p_2[t > T - 1.0]))
    assert (late < 0.5 * early) if stable else (late > 2.0 * early)


def test_analyse_loop_puts_the_three_verdicts_side_by_side(loop):
    rig, op, (lo, hi) = loop
    a = sc.analyse_loop(rig, op, p_control(op, np.sqrt(lo * hi)))
    assert a.verdicts == {"exact roots": True, "Nyquist": True, "Padé poles": True}
    # The rightmost exact roots against the Padé-8 poles: the first six to 1e-6 relative
    # (below 100 rad/s, ωτ < 4.4, where Padé 8's phase error is tiny; measured 2.3e-10).
    for exact, pade in zip(a.exact_roots[:6], a.closed_loop_poles[:6], strict=True):
        assert abs(exact - pade) <= 1e-6 * abs(exact)
    assert np.all(np.diff(a.exact_roots.real) <= 0)
    # Padé 1 puts the upper end at 2.8e-4: between, its poles say stable and the exact
    # roots (and Nyquist on the exact FRD) say unstable; the analysis names the odd one out.
    k = 0.5 * (hi + 2.79e-4)
    with pytest.warns(ApproximationWarning, match="verdicts disagree"):
        a = sc.analyse_loop(rig, op, p_control(op, k), pade_order=1)
    assert a.disagreeing == ("Padé poles",) and not a.stable
    assert a.exact_roots[0].real > 0 and a.pole_stable
    # delay="pade" keeps the previous verdict and computes no exact roots.
    a = sc.analyse_loop(rig, op, p_control(op, np.sqrt(lo * hi)), delay="pade")
    assert a.exact_roots.size == 0 and "exact roots" not in a.verdicts and a.stable


def test_the_exact_root_locus_crosses_the_axis_at_the_windows_ends(loop):
    import control as ct

    rig, op, (lo, hi) = loop
    rl = sc.root_locus(rig, op, actuator="bleed_opening", measurement="p_2")
    assert isinstance(rl, ct.PoleZeroData) and rl.zeros.size == 0
    assert rl.gains.size == 301 and rl.gains[0] == 0.0
    # Every locus starts at an open-loop root; the loci are stable exactly over the window.
    start = rl.loci[0][np.isfinite(rl.loci[0])]
    np.testing.assert_allclose(np.sort_complex(start.round(9)),
                               np.sort_complex(rl.poles.round(9)), atol=1e-9)
    stable = np.nanmax(rl.loci.real, axis=1) < 0
    np.testing.assert_array_equal(stable, (rl.gains > lo) & (rl.gains < hi))
    # At the ends a pair is on the axis: the continuation is exact Newton, rounding-level.
    edges = sc.root_locus(rig, op, actuator="bleed_opening", measurement="p_2",
                          gains=[lo, hi])
    np.testing.assert_allclose(np.nanmax(edges.loci.real, axis=1), 0.0, atol=1e-8)
    rl.plot()


def test_a_dynamic_controllers_exact_window_scales_it(loop):
    rig, op, _ = loop
    pi = sc.pi_controller(1.2e-4, -1e-6, measurement="p_2", actuator="bleed_opening",
                          setpoint=op.p_2, bias=0.1)
    lo, hi = sc.stable_gain_range(rig, op, controller=pi)
    pade = sc.stable_gain_range(rig, op, controller=pi, delay="pade")
    np.testing.assert_allclose((lo, hi), pade, rtol=1e-9)  # as the P window above
    assert lo < 1.0 < hi
    edges = sc.root_locus(rig, op, pi, gains=[lo, hi])
    np.testing.assert_allclose(np.nanmax(edges.loci.real, axis=1), 0.0, atol=1e-8)


@pytest.mark.parametrize("call", ["plant", "analyse_loop", "stable_gain_range",
                                  "root_locus", "closed_loop_surge_opening"])
def test_an_unknown_delay_model_is_refused_by_name(loop, call):
    rig, op, _ = loop
    kwargs = {"actuator": "bleed_opening", "measurement": "p_2", "delay": "pade8"}
    with pytest.raises(ParameterError, match="^delay:"):
        if call == "analyse_loop":
            sc.analyse_loop(rig, op, p_control(op, 1e-4), delay="pade8")
        elif call == "closed_loop_surge_opening":
            sc.closed_loop_surge_opening(rig, SPEED, p_control(op, 1e-4), delay="pade8")
        else:
            getattr(sc, call)(rig, op, **kwargs)


def test_the_closed_loop_surge_opening_is_the_pade_ones(loop):
    """The line-aware P gain holds the linearisation stable down to throttle 0.2902 (docs):
    the exact roots' boundary and the Padé-8 poles' agree to 1e-9 (measured 3e-15; Padé 8
    is exact to 2e-10 on the dominant roots, which decide here)."""
    rig, op, _ = loop
    ctrl = p_control(op, 1.08e-4)
    exact = sc.closed_loop_surge_opening(rig, SPEED, ctrl)
    pade = sc.closed_loop_surge_opening(rig, SPEED, ctrl, delay="pade")
    assert exact[2] and pade[2]
    np.testing.assert_allclose(exact[:2], pade[:2], rtol=1e-9)
    assert exact[0] == pytest.approx(0.2902, abs=1e-4)


def test_a_loop_with_a_direct_path_is_traced_too():
    """G = 0.5 + e^{-s}/(s + 1) has a feedthrough: u = k G u is not affine in k, so the locus
    closes the loop at every gain. Its roots are -1 + W_j(b e), b = k/(1 - k/2), Lambert W
    (tolerance 1e-10: Newton to rounding, measured 4e-16). The region must come from the
    closed loops: the open loop's (k = 0, the delay only in series) is abs(Im s) <= 1."""
    import math

    import control as ct
    from scipy.special import lambertw

    from compressor_control.delays import delay, parallel
    from compressor_control.surge_control.delay_loop import locus

    G = parallel(ct.ss([], [], [], [[0.5]]), ct.tf([1.0], [1.0, 1.0]) * delay(1.0))
    gains = np.linspace(0.1, 1.5, 40)
    rl = locus(G, ct.ss([], [], [], [[1.0]]), gains)
    for k, row in zip(gains, rl.loci, strict=True):
        b = k / (1.0 - 0.5 * k)
        exact = -1.0 + lambertw(b * math.e, k=np.arange(-8, 9))
        exact = exact[(exact.real >= -2.0) & (np.abs(exact.imag) <= 20.0)]
        found = row[np.isfinite(row)]
        assert found.size == exact.size
        assert np.max(np.min(np.abs(found[:, None] - exact[None, :]), axis=1)) <= 1e-10
