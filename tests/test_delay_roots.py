"""Characteristic roots, stability and margins with exact delays:
against Lambert W, Hayes' stability region, the neutral loop's closed form, the integrator's
delay margin, the Padé poles' limit on the rig, and the argument principle."""

import itertools
import math

import control as ct
import numpy as np
import pytest
from scipy.special import lambertw

from compressor_control import ParameterError
from compressor_control.delays import (
    DelayStateSpace,
    crossing_gains,
    delay,
    delay_margin,
    essential_abscissa,
    feedback,
    rhp_count,
    stability_margins,
    strong_stability_radius,
)
from compressor_control.rigs import van_helvoirt_2007


def scalar_dde(a, b, tau=1.0):
    """x' = a x + b x(t - tau) as a DelayStateSpace (no external input or output)."""
    P = ct.ss([[a]], [[b]], [[1.0]], [[0.0]], inputs=["w[0]"], outputs=["z[0]"])
    return DelayStateSpace(P, [tau])


@pytest.mark.parametrize(("a", "b", "tau"), [(-1.0, -2.0, 1.0), (0.5, -0.2, 1.0),
                                             (-1.0, 3.0, 0.5), (0.3, -1.5, 2.0)])
def test_the_rightmost_roots_are_lambert_w(a, b, tau):
    """Every root of s = a + b e^{-s tau} is a + W_k(b tau e^{-a tau}) / tau."""
    branches = np.arange(-20, 21)
    exact = a + lambertw(b * tau * math.exp(-a * tau), k=branches) / tau
    exact = exact[np.argsort(-exact.real)]
    roots = scalar_dde(a, b, tau).poles(sigma_min=exact[6].real - 1.0, omega_max=60.0)
    assert roots.size >= 7
    for s in roots[:7]:  # 1e-10 asked; Newton leaves 2e-16..4e-16 measured
        assert np.min(np.abs(exact - s)) <= 1e-10 * max(1.0, abs(s))


def hayes_stable(a, b):
    """x' = a x + b x(t - 1) is asymptotically stable iff a < 1 and a < -b < sqrt(a^2 +
    xi^2), xi the root of xi = a tan xi in (0, pi) (pi/2 for a = 0) (Hayes 1950)."""
    if a >= 1.0:
        return False
    if a == 0.0:
        xi = math.pi / 2
    else:
        lo, hi = (1e-12, math.pi / 2 - 1e-12) if a > 0 else (math.pi / 2 + 1e-12,
                                                             math.pi - 1e-12)
        from scipy.optimize import brentq

        xi = brentq(lambda x: x - a * math.tan(x), lo, hi)
    return a < -b < math.sqrt(a * a + xi * xi)


def test_hayes_stability_region_on_a_grid():
    verdicts = []
    for a in np.linspace(-3.0, 1.5, 10):
        for b in np.linspace(-4.0, 3.0, 11):
            expected = hayes_stable(a, b)
            # Points within 0.05 of the boundary would test the rounding, not the method.
            near = any(hayes_stable(a + da, b + db) != expected
                       for da in (-0.05, 0.05) for db in (-0.05, 0.05))
            if not near:
                verdicts.append((scalar_dde(a, b).is_stable(), expected))
    assert len(verdicts) > 60
    assert all(got == expected for got, expected in verdicts)


@pytest.mark.parametrize(("c", "stable"), [(0.5, True), (1.5, False)])
def test_the_neutral_loop_sits_on_its_vertical_line(c, stable):
    """1/(1 - c e^{-s}): roots ln c + 2πik, the essential abscissa ln c."""
    N = feedback(1.0, c * delay(1.0), sign=1)
    assert N.is_stable() is stable
    assert abs(N.spectral_abscissa() - math.log(c)) <= 1e-6
    roots = N.poles(sigma_min=math.log(c) - 1.0, omega_max=30.0)
    np.testing.assert_allclose(roots.real, math.log(c), atol=1e-10)
    # The imaginary parts 2πk, |k| <= 4, each once.
    np.testing.assert_allclose(np.sort(roots.imag), 2 * np.pi * np.arange(-4, 5), atol=1e-9)


def test_strong_stability_of_two_delays_takes_every_phase():
    """w(t) = 0.5 w1(t - 1) + 0.6 w2(t - sqrt 2) as a 2x2 D22 of rank one: its γ0 is
    0.5 + 0.6 = 1.1 (the phases align for some delay ratio), unstable though each alone is
    stable; the essential abscissa is the real root of 0.5 e^{-c} + 0.6 e^{-c sqrt 2} = 1."""
    D22 = np.array([[0.5, 0.6], [0.5, 0.6]])
    tau = np.array([1.0, math.sqrt(2.0)])
    assert abs(strong_stability_radius(D22, tau) - 1.1) <= 1e-9
    c = essential_abscissa(D22, tau)
    assert abs(0.5 * math.exp(-c) + 0.6 * math.exp(-c * math.sqrt(2.0)) - 1.0) <= 1e-9


def test_the_delay_margin_of_an_integrator_loop():
    """2 e^{-0.1 s}/s: crossover at 2 rad/s, phase margin π/2 - 0.2, delay margin
    π/4 - 0.1."""
    L = ct.tf([2.0], [1.0, 0.0]) * delay(0.1)
    assert abs(delay_margin(L) - (math.pi / 4 - 0.1)) <= 1e-6  # 0.0 measured
    gm, pm, wg, wp = stability_margins(L)
    assert abs(wp - 2.0) <= 1e-9 and abs(pm - math.degrees(math.pi / 2 - 0.2)) <= 1e-7
    # Phase crossover where 0.1 ω = π/2: ω = 5π, |L| = 2/(5π).
    assert abs(wg - 5 * math.pi) <= 1e-9 and abs(gm - 5 * math.pi / 2) <= 1e-9


def hayes_edges(a):
    """The ends of the stable b of x' = a x + b x(t - 1), a < 1: (-sqrt(a^2 + xi^2), -a)."""
    from scipy.optimize import brentq

    xi = brentq(lambda x: x - a * math.tan(x), math.pi / 2 + 1e-12, math.pi - 1e-12)
    return -math.sqrt(a * a + xi * xi), -a


def test_the_crossing_gains_bound_hayes_interval():
    """u = k y around y = e^{-s} x, x' = -x + u is x' = -x + k x(t - 1): its roots reach the
    axis at the crossing gains, and the stable gains are the interval between two of them,
    Hayes' (-2.2618, 1)."""
    L = ct.tf([1.0], [1.0, 1.0]) * delay(1.0)
    gains, omega = crossing_gains(L)
    lo, hi = hayes_edges(-1.0)
    inside = gains[(gains >= lo - 1e-6) & (gains <= hi + 1e-6)]
    np.testing.assert_allclose(inside, [lo, hi], rtol=1e-12)  # Brent to 1e-14; measured 0
    assert omega[gains == inside[1]] == 0.0
    near = gains[np.abs(gains) < 60.0]  # the crossings go on to |k| ~ 1000/τ; 19 intervals
    for left, right in itertools.pairwise(near):  # one verdict per interval
        middle = 0.5 * (left + right)
        assert scalar_dde(-1.0, middle).is_stable() == (lo < middle < hi)


def test_the_traced_locus_is_lambert_w_at_every_gain():
    """The roots of s = -1 + k e^{-s} are -1 + W_j(k e): along k from 0.05 to 3 (through the
    crossing at k = 1) and to -3 (through the pair at -2.26), every locus value is a branch
    and every branch in the region is on a locus, including those that enter the region
    between the full searches (traced back from the check that finds them)."""
    from compressor_control.components.delay_locus import trace

    sigma_min, omega_max = -4.0, 40.0
    for gains in (np.geomspace(0.05, 3.0, 120), -np.geomspace(0.05, 3.0, 120)):
        loci = trace(lambda k: scalar_dde(-1.0, k), gains, sigma_min=sigma_min,
                     omega_max=omega_max)
        for k, row in zip(gains, loci, strict=True):
            exact = -1.0 + lambertw(k * math.e, k=np.arange(-12, 13))
            exact = exact[(exact.real >= sigma_min) & (np.abs(exact.imag) <= omega_max)]
            found = row[np.isfinite(row)]
            assert found.size == exact.size
            # Newton to rounding: 1e-12 of the root's size (measured 4e-15)
            distance = np.abs(found[:, None] - exact[None, :])
            assert np.all(np.min(distance, axis=1) <= 1e-12 * np.maximum(1, np.abs(found)))
            assert np.all(np.min(distance, axis=0) <= 1e-12 * np.maximum(1, np.abs(exact)))
        # the loci are continuous: no jump of more than a tenth of the roots' spacing (2π)
        steps = np.abs(np.diff(loci, axis=0))
        assert np.nanmax(steps) < 0.2 * math.pi


def test_a_crossing_on_the_frequency_grid_itself_is_found():
    """4 e^{-0.3 s}/s has |L| = 1 at ω = 4, a point of the default grid (steps of 0.05/τ):
    its sign is 0, not a change (the margins were inf before)."""
    L = ct.tf([4.0], [1.0, 0.0]) * delay(0.3)
    gm, pm, wg, wp = stability_margins(L)
    assert wp == 4.0 and abs(pm - (90.0 - math.degrees(1.2))) <= 1e-9
    # Phase crossover where 0.3 ω = π/2: |L| = 4/ω there.
    assert abs(wg - math.pi / 0.6) <= 1e-9 and abs(gm - math.pi / 2.4) <= 1e-9
    assert abs(delay_margin(L) - (math.pi / 2 - 1.2) / 4.0) <= 1e-12


def test_an_unstable_loop_has_no_delay_margin():
    L = ct.tf([-2.0], [1.0, 0.0]) * delay(0.1)  # positive feedback around an integrator
    assert delay_margin(L) == 0.0


@pytest.fixture(scope="module", params=[0.5, 0.25], ids=["stable", "surging"])
def rig_model(request):
    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(15723.0, request.param)
    return rig, op, rig.linearize(op, delay="exact")


def test_the_rigs_exact_roots_are_the_pade_poles_limit(rig_model):
    rig, op, G = rig_model
    roots = G.poles()
    pade = rig.linearize(op, pade_order=20).poles()
    for s in roots[:6]:  # 1e-6 asked; 8e-15..1.4e-13 measured
        assert np.min(np.abs(pade - s)) <= 1e-6 * abs(s)


def test_the_rigs_right_half_plane_count_is_the_argument_principles(rig_model):
    _, op, G = rig_model
    found = int(np.sum(G.poles().real > 0))
    assert found == rhp_count(G.P, G.ninputs, G.noutputs, G.tau)
    assert found == (0 if op.throttle_opening == 0.5 else 2)  # the surge pair at 0.25
    assert G.is_stable() is (found == 0)


def test_a_multiple_root_is_found_once_with_its_multiplicity():
    """x' = A x + B x(t - 1) with two identical uncoupled channels: every root double."""
    P = ct.ss(-np.eye(2), -2.0 * np.eye(2), np.eye(2), np.zeros((2, 2)),
              inputs=["w[0]", "w[1]"], outputs=["z[0]", "z[1]"])
    G = DelayStateSpace(P, [1.0, 1.0])
    from compressor_control.components.delay_roots import roots_of

    roots, multiplicity = roots_of(G, -3.0, 20.0)
    single = scalar_dde(-1.0, -2.0).poles(sigma_min=-3.0, omega_max=20.0)
    np.testing.assert_allclose(roots, single, atol=1e-9)
    assert np.all(multiplicity == 2)


@pytest.mark.parametrize(("kwargs", "name"), [({"omega_max": 0.0}, "omega_max"),
                                              ({"sigma_min": math.nan}, "sigma_min"),
                                              ({"omega_max": "wide"}, "omega_max")])
def test_a_bad_region_is_refused_by_name(kwargs, name):
    with pytest.raises(ParameterError) as caught:
        scalar_dde(-1.0, -2.0).poles(**kwargs)
    assert caught.value.name == name


def test_margins_of_a_mimo_loop_are_refused():
    with pytest.raises(ParameterError, match="one input and one output"):
        delay_margin(delay([0.1, 0.2]))


def test_margins_refuse_a_bad_frequency_grid_by_name():
    L = ct.tf([2.0], [1.0, 0.0]) * delay(0.1)
    for call in (delay_margin, stability_margins, crossing_gains):
        with pytest.raises(ParameterError, match="^omega:"):
            call(L, omega=[1.0, np.nan])


def test_a_zero_of_the_loop_on_the_axis_is_no_crossing_gain():
    """L = (s² + 1) e^{-s}/(s + 1)³ is 0 at ω = 1: Im L changes sign there but no finite k
    reaches it (it gave k = 1.9e16, from L's rounding). The other crossings are k = 1/L(iω)
    to rounding."""
    L = ct.tf([1.0, 0.0, 1.0], [1.0, 3.0, 3.0, 1.0]) * delay(1.0)
    gains, omega = crossing_gains(L)
    assert np.all(np.abs(omega - 1.0) > 1e-6) and np.max(np.abs(gains)) < 1e6
    for k, w in zip(gains, omega, strict=True):
        assert abs(k * L(1j * w)[0, 0] - 1.0) <= 1e-9
