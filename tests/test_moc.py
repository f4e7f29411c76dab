"""The method-of-characteristics reference solver: water hammer facts,
the telegraph equation with linear friction and second-order convergence, steady flow with
every friction law, bad input refused by name."""

import math

import numpy as np
import pytest

from compressor_control import ConvergenceError, ParameterError, TransmissionLine
from compressor_control.analysis import ring_down
from compressor_control.components.friction import (
    BlasiusFriction,
    LinearFriction,
    QuadraticFriction,
)
from compressor_control.moc import Boundary, simulate_line

AREA = math.pi * 0.05**2  # a 0.1 m water line, 600 m long (the case)


def water_line(resistance=0.0):
    return TransmissionLine(length=600.0, area=AREA, density=998.0, speed_of_sound=1200.0,
                            resistance=resistance)


def test_joukowsky_jump_and_the_4L_over_c_period():
    # Inflow Q0 stopped at t = 0 at end i, pressure held at end j: without friction the
    # pressure at i falls by Joukowsky's Z Q0 at once and alternates with period 4L/c, exact
    # at the nodes (Courant 1): to rounding.
    line, q0, p_end, n = water_line(), 0.01, 5e5, 20
    res = simulate_line(line, 10 * 4 * line.tau, reaches=n, outlet=Boundary("pressure", p_end),
                        inlet=Boundary("flow", lambda t: q0 if t <= 0 else 0.0))
    p_i = res.outputs[0] - p_end
    steps = np.arange(p_i.size)
    phase = steps % (4 * n)  # 4L/c is 4N steps
    inside = (steps > 0) & (phase % (2 * n) != 0)  # away from the instants the wave returns
    expected = np.where(phase < 2 * n, -line.Z0 * q0, line.Z0 * q0)
    np.testing.assert_allclose(p_i[inside], expected[inside], rtol=1e-12)
    assert res.params["step"] == pytest.approx(line.tau / n, rel=1e-15)


def telegraph(line, t):
    """p(0, t) of the first quarter-wave mode with linear friction: p_tt + 2σ p_t + ω0² p = 0,
    σ = R/(2 Z0 τ), ω0 = π/(2τ), from p = cos(πx/2L), Q = 0."""
    sigma = line.resistance / (2 * line.Z0 * line.tau)
    omega = math.sqrt((math.pi / (2 * line.tau)) ** 2 - sigma**2)
    return np.exp(-sigma * t) * (np.cos(omega * t) + sigma / omega * np.sin(omega * t))


def test_linear_friction_decays_as_the_telegraph_equation_at_second_order():
    line = water_line(resistance=2e7)  # σ = 0.131 1/s: 10 periods lose 65 % of the amplitude
    errors = []
    for n in (16, 32, 64, 128):
        x = np.linspace(0.0, line.length, n + 1)
        res = simulate_line(line, 40 * line.tau, reaches=n, inlet=Boundary("flow", 0.0),
                            outlet=Boundary("pressure", 0.0),
                            initial_state=(np.cos(np.pi * x / (2 * line.length)), np.zeros(n + 1)))
        errors.append(np.max(np.abs(res.outputs[0] - telegraph(line, res.time))))
    # Measured 1.3e-4, 3.2e-5, 8.1e-6, 2.0e-6: the trapezoidal friction is second order.
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 3.9) and errors[2] < 1e-5


@pytest.mark.parametrize("friction", [
    LinearFriction(resistance=2e7),
    QuadraticFriction(friction_factor=0.02, diameter=0.1),
    BlasiusFriction(viscosity=1.0e-3, diameter=0.1),
])
def test_steady_flow_stays_steady_and_drops_as_its_law_says(friction):
    line = water_line()
    res = simulate_line(line, 20 * line.tau, reaches=32, friction=friction,
                        inlet=Boundary("pressure", 6e5), outlet=Boundary("pressure", 5e5))
    q = res.outputs[1]
    np.testing.assert_allclose(q, q[0], rtol=1e-10)
    np.testing.assert_allclose(-res.outputs[3], q, rtol=1e-10)  # the same flow leaves at j
    from compressor_control.components.friction import secant

    gradient = secant(friction, q[0], density=line.density, area=line.area,
                      length=line.length) * q[0]
    assert gradient * line.length == pytest.approx(1e5, rel=1e-12)


@pytest.mark.parametrize("call, name", [
    (lambda: simulate_line(water_line(), 1.0, reaches=0, inlet=Boundary("flow", 0.0),
                           outlet=Boundary("pressure", 0.0)), "reaches"),
    (lambda: Boundary("velocity", 1.0), "kind"),
    (lambda: simulate_line(water_line(), 1.0, inlet=Boundary("flow", 0.0),
                           outlet=Boundary("flow", 0.0)), "initial_state"),
    (lambda: simulate_line(water_line(), 1.0, friction="darcy", inlet=Boundary("flow", 0.0),
                           outlet=Boundary("pressure", 0.0)), "friction"),
    (lambda: simulate_line(water_line(), 1.0, reaches=4, initial_state=(np.zeros(3),
                           np.zeros(3)), inlet=Boundary("flow", 0.0),
                           outlet=Boundary("pressure", 0.0)), "initial_state"),
    (lambda: simulate_line(water_line(), 1.0, inlet=Boundary("pressure", 1.0),
                           outlet=Boundary("pressure", 0.0)), "friction"),
    (lambda: QuadraticFriction(friction_factor=-0.1, diameter=0.1), "friction_factor"),
])
def test_bad_input_is_refused_by_name(call, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        call()


def test_the_two_port_of_a_water_line_in_si_units():
    # Z0 = 1.5e8 Pa·s/m³: the static loop's unscaled condition number (~Z0²) once made
    # two_port() refuse every liquid line (fixed by the closed-form loops of the refactor).
    line = water_line(resistance=2e7)
    G = line.two_port(pade_order=8)
    np.testing.assert_allclose(G.dcgain(), [[line.resistance, 1.0], [-1.0, 0.0]], rtol=1e-9,
                               atol=1e-9)
    omega = np.linspace(0.0, 4.0 / line.tau, 200)
    exact = line.frequency_response(omega).frdata
    pade = np.moveaxis(G(1j * omega), -1, -1)
    scale = np.max(np.abs(exact), axis=2, keepdims=True)
    assert np.max(np.abs(pade - exact) / scale) < 1e-8  # Padé 8 below 4/τ, as for the gas line


# -- laminar unsteady friction (Zielke) ---------------------------------------------------------

def test_zielke_weighting_function_is_the_exponential_sum_over_the_zeros_of_j2():
    from scipy.special import jn_zeros

    lam2 = jn_zeros(2, 20000) ** 2
    for tau in (0.001, 0.005):  # where Zielke's own small-τ series holds to ~1e-6
        series = 0.282095 * tau**-0.5 - 1.25 + 1.057855 * tau**0.5 + 0.9375 * tau \
            + 0.396696 * tau**1.5 - 0.351563 * tau**2
        assert np.sum(np.exp(-lam2 * tau)) == pytest.approx(series, rel=5e-6)


OIL = dict(length=20.0, diameter=0.02, density=870.0, nu=1e-4, c=1300.0)  # laminar, ωr²/ν ~ 100


def laminar_input_impedance(line, omega, nu, radius):
    """p_i/q_i with p_j held, Eq. 8 with the exact laminar F(s) = 1/(1 - 2 J1(α)/(α J0(α))),
    α² = -s r²/ν (Bessel functions: independent of the exponential sum)."""
    from scipy.special import jv

    s = 1j * omega
    alpha = np.sqrt(-s * radius**2 / nu + 0j)
    F = 1.0 / (1.0 - 2.0 * jv(1, alpha) / (alpha * jv(0, alpha)))
    return line.Z0 * np.sqrt(F) * np.tanh(line.tau * s * np.sqrt(F))


def moc_input_impedance(line, omega, friction, reaches):
    """p_i/q_i from the MOC under q_i = Q0 sin ωt, p_j held, fitted over its last 20 periods
    (4 s: the transient has decayed by e^-16)."""
    q0 = 1e-5
    res = simulate_line(line, 4.0, reaches=reaches, friction=friction,
                        inlet=Boundary("flow", lambda t: q0 * math.sin(omega * t)),
                        outlet=Boundary("pressure", 0.0))
    keep = res.time > res.time[-1] - 20 * 2 * math.pi / omega
    t = res.time[keep]
    (a, b), *_ = np.linalg.lstsq(np.column_stack([np.sin(omega * t), np.cos(omega * t)]),
                                 res.outputs[0][keep], rcond=None)
    return (a + 1j * b) / q0


def test_moc_with_zielke_friction_has_the_exact_laminar_input_impedance():
    from compressor_control.components.friction import ZielkeFriction

    area = math.pi * OIL["diameter"] ** 2 / 4
    mu = OIL["nu"] * OIL["density"]
    poiseuille = 128 * mu * OIL["length"] / (math.pi * OIL["diameter"] ** 4)
    line = TransmissionLine(length=OIL["length"], area=area, density=OIL["density"],
                            speed_of_sound=OIL["c"], resistance=poiseuille)
    first = math.pi / (2 * line.tau)  # the first quarter-wave resonance
    omegas = first * np.array([0.5, 1.0, 1.5, 3.0])
    exact = laminar_input_impedance(line, omegas, OIL["nu"], OIL["diameter"] / 2)
    errors = {}
    for reaches in (32, 64):
        moc = np.array([moc_input_impedance(line, w, ZielkeFriction(mu, OIL["diameter"]),
                                            reaches) for w in omegas])
        errors[reaches] = np.abs(moc / exact - 1)
    # Measured at 32 reaches: |Z| within 0.04-1.7 %, phase within 0.3°; the unsteady term
    # taken at the foot is first order: the errors halve at 64 reaches.
    assert np.max(errors[32]) < 0.025
    assert np.all(errors[64] < 0.6 * errors[32])
    # Steady (Poiseuille) friction alone misses the laminar line by far at resonance.
    steady = moc_input_impedance(line, first, LinearFriction(poiseuille), 32)
    assert abs(steady / exact[1] - 1) > 0.5


# -- turbulent unsteady friction (Vardy–Brown) ---------------------------------------------------

WATER = dict(length=50.0, diameter=0.02, density=998.0, viscosity=1e-3, c=1200.0, reynolds=5e4)


def test_vardy_brown_weighting_function_as_an_exponential_sum():
    from compressor_control.components.friction import VardyBrownFriction

    friction = VardyBrownFriction(1e-3, 5e4, 0.02)
    dtau = 1e-5
    rates, weights, _ = friction.exponential_sum(dtau)
    tau = np.geomspace(dtau, 20.0 / friction.decay_rate, 60)
    approx = np.sum(weights * np.exp(-np.outer(tau, rates)), axis=1)
    # 96 terms; measured 5.6e-6 (trapezoid in ln λ at 20 nodes per decade).
    np.testing.assert_allclose(approx, friction.weighting(tau), rtol=2e-5)
    from compressor_control import ApproximationWarning

    with pytest.warns(ApproximationWarning, match="^reynolds: 2000 is laminar"):
        VardyBrownFriction(1e-3, 2000.0, 0.02)
    with pytest.raises(ParameterError, match="^reynolds:"):
        VardyBrownFriction(1e-3, -1.0, 0.02)


def turbulent_input_impedance(line, omega, friction):
    """Eq. 8 about a turbulent mean flow: F(s) = 1 + R_t/(Z0 τ s) + 2/√(B* + s D²/(4ν)), the
    Laplace transform of Vardy–Brown's W (in closed form) and the line's resistance (the
    tangent of the steady law)."""
    s = 1j * omega
    nu = friction.viscosity / line.density
    F = 1 + line.resistance / (line.Z0 * line.tau * s) + 2 / np.sqrt(
        friction.decay_rate + s * friction.diameter**2 / (4 * nu))
    return line.Z0 * np.sqrt(F) * np.tanh(line.tau * s * np.sqrt(F))


def test_moc_with_vardy_brown_friction_about_a_turbulent_flow():
    from compressor_control.components.friction import BlasiusFriction, VardyBrownFriction

    w = WATER
    area = math.pi * w["diameter"] ** 2 / 4
    mean = w["reynolds"] * w["viscosity"] / (w["density"] * w["diameter"]) * area  # Re 5e4
    blasius = BlasiusFriction(w["viscosity"], w["diameter"])
    # Small signals see the tangent of Blasius' law: 1.75 times its secant.
    tangent = 1.75 * float(blasius.secant(mean, w["density"], area)) * w["length"]
    line = TransmissionLine(length=w["length"], area=area, density=w["density"],
                            speed_of_sound=w["c"], resistance=tangent)
    vardy = VardyBrownFriction(w["viscosity"], w["reynolds"], w["diameter"])
    first = math.pi / (2 * line.tau)

    def moc(omega, friction, reaches):
        dq = 1e-3 * mean  # 0.1 % about the mean flow: linear
        res = simulate_line(line, 12.0, reaches=reaches, friction=friction,
                            inlet=Boundary("flow", lambda t: mean + dq * math.sin(omega * t)),
                            outlet=Boundary("pressure", 0.0))
        keep = res.time > res.time[-1] - 20 * 2 * math.pi / omega
        t = res.time[keep]
        fit = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones(t.size)])
        (a, b, _), *_ = np.linalg.lstsq(fit, res.outputs[0][keep], rcond=None)
        return (a + 1j * b) / dq

    omegas = first * np.array([0.5, 1.0, 1.5, 3.0])
    exact = turbulent_input_impedance(line, omegas, vardy)
    errors = {n: np.abs(np.array([moc(om, vardy, n) for om in omegas]) / exact - 1)
              for n in (32, 64)}
    # Measured at 32 reaches: 0.09-0.9 % (first order, as for Zielke: 0.05-0.4 % at 64).
    assert np.max(errors[32]) < 0.015
    assert np.all(errors[64] < 0.6 * errors[32])
    assert abs(moc(first, blasius, 32) / exact[1] - 1) > 0.25  # steady friction alone: 50 %


# -- the compression system with an MOC line -----------------------------------------------------

def test_the_coupled_rig_with_an_moc_line_converges_to_the_krus_line_without_low_pass():
    import dataclasses

    from compressor_control import piecewise_linear
    from compressor_control.analysis import surge_frequency
    from compressor_control.rigs import van_helvoirt_2007

    rig = van_helvoirt_2007(pipeline=True)
    # From the equilibrium the MOC line starts in its own steady state: nothing moves.
    steady = rig.simulate(2.0, 15723.0, 0.5, line_model="moc")
    outputs = np.asarray(steady.outputs)
    np.testing.assert_allclose(outputs, np.repeat(outputs[:, :1], outputs.shape[1], axis=1),
                               rtol=1e-12)
    # Deep surge: with R/Z0 = 0.017 the Krus line without its low-pass is the uniformly
    # damped line, so the MOC converges to it (first order in the step: the line's ends are
    # closed by the characteristics of the step's start).
    krus = dataclasses.replace(rig, pipeline=dataclasses.replace(rig.pipeline,
                                                                  omega_l=math.inf))
    closing = piecewise_linear([0.0, 2.0], [0.6, 0.25])
    reference = surge_frequency(krus.simulate(30.0, 15723.0, closing), t_start=10.0)
    gaps = [abs(surge_frequency(rig.simulate(30.0, 15723.0, closing, line_model="moc",
                                             reaches=n), t_start=10.0) / reference - 1)
            for n in (16, 32, 64)]
    # Measured (40 s): 0.64 %, 0.32 %, 0.16 %.
    assert gaps[2] < 0.003 and gaps[0] / gaps[1] > 1.6 and gaps[1] / gaps[2] > 1.6


def test_the_moc_system_march_resumes_across_its_chunks_bit_for_bit(monkeypatch):
    """The compiled march runs MARCH_CHUNK steps a call and carries its state over: chunks
    of 7 steps give the same record as the default, exactly (a bleed valve and a throttle
    ramp given as a function, so every command row and the outlet junction take part)."""
    import dataclasses

    from compressor_control import IECValve
    from compressor_control.rigs import van_helvoirt_2007
    from compressor_control.simulation import moc

    rig = dataclasses.replace(van_helvoirt_2007(pipeline=True), bleed_valve=IECValve(
        kv=300.0, x_t=0.7, temperature=302.6))

    def run():
        return np.asarray(rig.simulate(0.3, 15723.0, lambda t: 0.5 - 0.5 * t,
                                       bleed_opening=0.2, line_model="moc").outputs)

    whole = run()
    monkeypatch.setattr(moc, "MARCH_CHUNK", 7)
    np.testing.assert_array_equal(run(), whole)


def test_an_moc_run_that_loses_its_plenum_pressure_fails_by_name_at_that_time():
    """A plenum of 1 L behind the paper's line: its Helmholtz rate is far beyond what RK4
    takes at the MOC step τ/32, so p_2 swings below zero within milliseconds. The run fails
    with a ConvergenceError at that time (4.83 ms); a run ending a step before is finite."""
    import dataclasses

    from compressor_control.rigs import van_helvoirt_2007

    rig = dataclasses.replace(van_helvoirt_2007(pipeline=True), plenum_volume=1e-3)
    with pytest.raises(ConvergenceError, match=r"at t = 0\.00483\d* s: the plenum pressure p_2 "
                                               "fell to zero"):
        rig.simulate(0.01, 15723.0, 0.3, line_model="moc")
    before = rig.simulate(0.0048, 15723.0, 0.3, line_model="moc")
    assert np.all(np.isfinite(np.asarray(before.outputs)))


@pytest.mark.parametrize("options, name", [
    ({"line_model": "tlm"}, "line_model"),
    ({"reaches": 16}, "reaches"),
    ({"line_model": "moc", "pressure_dependent": True}, "pressure_dependent"),
    ({"line_model": "moc", "friction": "steady"}, "friction"),
    ({"line_model": "moc", "max_step": 1e-3}, "max_step"),  # its step is τ/reaches
])
def test_moc_options_are_checked_by_name(options, name):
    from compressor_control.rigs import van_helvoirt_2007

    with pytest.raises(ParameterError, match=f"^{name}:"):
        van_helvoirt_2007(pipeline=True).simulate(1.0, 15723.0, 0.5, **options)
    with pytest.raises(ParameterError, match="^line_model:"):
        van_helvoirt_2007(pipeline=False).simulate(1.0, 15723.0, 0.5, line_model="moc")


def test_pade_step_responses_of_a_lossless_line_do_not_converge():
    """Documented limitation (docs/line_model.rst): each Padé delay has a direct feedthrough
    (D = ±1), so at t = 0+ a flow step's wave returns at once and cancels Joukowsky's jump;
    raising the order does not help, while the exact-delay MOC has the jump Z0 ΔQ."""
    import dataclasses

    import control as ct

    from compressor_control.rigs import van_helvoirt_2007_line

    line = dataclasses.replace(van_helvoirt_2007_line(), omega_l=math.inf)
    exact = simulate_line(line, 6 * line.tau, reaches=200, outlet=Boundary("pressure", 0.0),
                          inlet=Boundary("flow", lambda t: 1.0 if t > 0 else 0.0))
    assert exact.outputs[0][1] == pytest.approx(line.Z0, rel=1e-3)  # friction: 3e-4
    worst = []
    for order in (4, 8, 16):
        step = ct.step_response(line.two_port(pade_order=order)[0, 0], T=exact.time[1:])
        error = np.abs(np.asarray(step.outputs).ravel() - exact.outputs[0][1:]) / line.Z0
        assert error[0] > 0.9  # measured 0.99: the jump is missing at every order
        worst.append(error.max())
    assert min(worst) > 1.0  # measured 1.94, 1.52, 1.28 Z0 ΔQ: no convergence


def test_exact_line_responses_with_frequency_dependent_friction():
    from scipy.special import jn_zeros, polygamma

    from compressor_control.components.friction import (
        QuadraticFriction,
        VardyBrownFriction,
        ZielkeFriction,
    )

    area = math.pi * OIL["diameter"] ** 2 / 4
    mu = OIL["nu"] * OIL["density"]
    line = TransmissionLine(length=OIL["length"], area=area, density=OIL["density"],
                            speed_of_sound=OIL["c"], resistance=1.0)
    omega = np.linspace(0.0, 8.0 / line.tau, 200)
    frd = line.frequency_response(omega, "exact", friction=ZielkeFriction(mu, OIL["diameter"]))
    # The Bessel form against Zielke's exponential sum in the Laplace domain,
    # F = 1 + 8ν/(r² s) + 4 Σ 1/(λ_k² + s r²/ν) (40,000 zeros of J2 and the sum's tail):
    # 1e-6 relative.
    r2 = (OIL["diameter"] / 2) ** 2
    lam2 = jn_zeros(2, 40000) ** 2
    s = 1j * omega[1:]
    x = s * r2 / OIL["nu"]
    series = 1 + 8 * OIL["nu"] / (r2 * s) + 4 * (np.sum(1 / (lam2[None, :] + x[:, None]), axis=1)
                                               + polygamma(1, 40001.75) / math.pi**2)
    expected = line.Z0 * np.sqrt(series) * np.tanh(line.tau * s * np.sqrt(series))
    np.testing.assert_allclose(frd.frdata[0, 0, 1:], expected, rtol=1e-6)
    # At DC the two-port is [[R, 1], [-1, 0]] with Poiseuille's R = 128 μ L/(π D⁴).
    poiseuille = 128 * mu * OIL["length"] / (math.pi * OIL["diameter"] ** 4)
    np.testing.assert_allclose(frd.frdata[:, :, 0].real, [[poiseuille, 1], [-1, 0]],
                               rtol=1e-12)
    # The MOC tests' Eq. 8 with the closed-form Vardy–Brown F(s) is the package's.
    w = WATER
    water = TransmissionLine(length=w["length"], area=math.pi * w["diameter"] ** 2 / 4,
                             density=w["density"], speed_of_sound=w["c"], resistance=1.0)
    vardy = VardyBrownFriction(w["viscosity"], w["reynolds"], w["diameter"])
    package = water.frequency_response(omega[1:], "exact", friction=vardy).frdata[0, 0]
    mean = w["reynolds"] * w["viscosity"] / (w["density"] * w["diameter"]) * water.area
    tangent = 1.75 * float(BlasiusFriction(w["viscosity"], w["diameter"]).secant(
        mean, w["density"], water.area)) * w["length"]
    import dataclasses

    np.testing.assert_allclose(package, turbulent_input_impedance(
        dataclasses.replace(water, resistance=tangent), omega[1:], vardy), rtol=1e-12)
    with pytest.raises(ParameterError, match="^friction:"):
        line.frequency_response(omega, friction=ZielkeFriction(mu, OIL["diameter"]))
    with pytest.raises(ParameterError, match="^friction:"):
        line.frequency_response(omega, "exact", friction=QuadraticFriction(0.02, 0.02))


# -- the convective terms --------------------------------------------------------------------

@pytest.mark.parametrize("mach", [0.1, 0.2])
def test_convected_waves_take_l_over_a_plus_and_minus_v(mach):
    # A lossless gas line with a mean flow at Mach M, the inflow cut by 0.1 % of the sound
    # flow: waves run L/(a + V) downstream and L/(a - V) upstream, so p_i rings with the
    # period 2L/(a + V) + 2L/(a - V) = (4L/a)/(1 - M²), 1 % and 4 % above 4L/a. Measured
    # 2e-6 at 128 reaches (Courant 0.8, the interpolated feet): bound 1e-4. The jump is still
    # Joukowsky's Z ΔQ (to rounding).
    line = TransmissionLine(length=15.4, area=0.0707, density=1.6, speed_of_sound=348.0,
                            resistance=0.0)
    sound_flow = line.speed_of_sound * line.area
    q0, dq = mach * sound_flow, 1e-3 * sound_flow
    res = simulate_line(line, 12 * 4 * line.tau, reaches=128, convective=True,
                        inlet=Boundary("flow", lambda t: q0 + dq if t <= 0 else q0),
                        outlet=Boundary("pressure", 1e5))
    ring = ring_down(res, "p_i", final=1e5, cycles=8)
    assert ring.period == pytest.approx(4 * line.tau / (1 - mach**2), rel=1e-4)
    jump = (res.outputs[0][1] - res.outputs[0][0]) / (line.Z0 * dq)
    assert jump == pytest.approx(-1.0, abs=1e-9)
    assert res.params["step"] == pytest.approx(0.8 * line.tau / 128, rel=1e-15)


def test_interpolated_feet_damp_at_first_order():
    # Space-line interpolation (Courant < 1) is dissipative: on the lossless line the ring's
    # log decrement per cycle is numerical, 0.0155, 0.0077, 0.0039 at 64, 128, 256 reaches
    # (Courant 0.8): it halves with the reach.
    line = TransmissionLine(length=15.4, area=0.0707, density=1.6, speed_of_sound=348.0,
                            resistance=0.0)
    decrements = []
    for reaches in (64, 128):
        res = simulate_line(line, 8 * 4 * line.tau, reaches=reaches, courant=0.8,
                            inlet=Boundary("flow", lambda t: 1.0 if t <= 0 else 0.0),
                            outlet=Boundary("pressure", 1e5))
        decrements.append(ring_down(res, "p_i", final=1e5, cycles=6).decrement(5))
    assert 0.01 < decrements[0] < 0.02
    assert decrements[0] / decrements[1] == pytest.approx(2.0, rel=0.05)


def test_bad_courant_numbers_are_refused_by_name():
    from compressor_control import ConvergenceError

    line = water_line()
    ends = dict(inlet=Boundary("flow", 0.01), outlet=Boundary("pressure", 1e5))
    for bad in (0.0, 1.5, -0.5):
        with pytest.raises(ParameterError, match="^courant:"):
            simulate_line(line, 1.0, courant=bad, **ends)
    with pytest.raises(ConvergenceError, match="^courant: the flow reached Mach"):
        simulate_line(line, 1.0, convective=True, courant=1.0, **ends)
    with pytest.raises(ParameterError, match="^convective:"):
        simulate_line(line, 1.0, convective="yes", **ends)


def test_friction_laws_have_one_public_home_and_the_old_names_warn():
    """The laws live in components.friction; compressor_control.moc names only its solver
    and reads the laws it once re-exported from there, with a DeprecationWarning."""
    import compressor_control.moc as moc_facade
    from compressor_control.components import friction

    assert moc_facade.__all__ == ["Boundary", "simulate_line"]
    for name in ("BlasiusFriction", "LinearFriction", "QuadraticFriction",
                 "VardyBrownFriction", "ZielkeFriction"):
        with pytest.warns(DeprecationWarning, match=f"moc.{name} is deprecated: import it"):
            assert getattr(moc_facade, name) is getattr(friction, name)
    with pytest.raises(AttributeError, match="no attribute 'Nothing'"):
        moc_facade.Nothing  # noqa: B018
