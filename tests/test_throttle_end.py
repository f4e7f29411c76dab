"""A discharge line that ends in the throttle to the reservoir, without a plenum (Sect. 3.3)."""

import dataclasses
import math

import control as ct
import numpy as np
import pytest
from conftest import DRAWS, central_jacobian
from hypothesis import given
from hypothesis import strategies as st

from compressor_control import (
    ConfigError,
    ParameterError,
    SquareRootThrottle,
    analysis,
    piecewise_linear,
)
from compressor_control.calibration.calibrate import into_surge
from compressor_control.components import interconnect
from compressor_control.components.delay import Delay
from compressor_control.components.piping import Volume
from compressor_control.config import load_config, save_rig
from compressor_control.config.load import RunSettings
from compressor_control.model import chains, nonlinear
from compressor_control.signals import line_states
from compressor_control.simulation.probe import derivatives

N0 = 15723.0


@pytest.fixture(scope="session")
def rig(coupled):  # the conftest's Table 2 rig
    return coupled


def no_plenum(rig, bleed=False, **line):
    """The rig's 15.4 m line ending in its throttle (``line``: changes to the line)."""
    pipeline = dataclasses.replace(rig.pipeline, **line) if line else rig.pipeline
    return dataclasses.replace(rig, plenum_volume=None, pipeline=pipeline,
                               bleed_valve=SquareRootThrottle(2e-6) if bleed else None)


def signal(response, name):
    return response.outputs[response.output_labels.index(name)]


# -- facts ---------------------------------------------------------------------------------
def test_without_a_plenum_p_2_is_an_output_not_a_state(rig):
    system = no_plenum(rig)
    assert not system.has_plenum and not system.single_line
    assert system.states() == ["m_c", *line_states("line")]
    assert system.outputs[:4] == ["m_c", "p_c", "p_2", "m_t"]
    assert "line_p_j" in system.outputs
    assert system.linearize(system.equilibrium(N0, 0.5)).state_labels == system.states(8)
    ax = analysis.piping_pressures_plot(system.simulate(0.5, N0, 0.5))  # both line ends
    assert [line.get_label() for line in ax.get_lines()] == ["line_p_i", "line_p_j"]


def test_steady_flow_is_the_plenum_rig_s_and_is_held(rig):
    """A plenum holds no flow in steady state: the equilibrium is the plenum rig's (1e-12);
    ṁ passes the throttle at p_2 and drops R ṁ/ρ over the line; a run from it stays there
    (1e-9: no start-up transient)."""
    system = no_plenum(rig)
    op, with_plenum = system.equilibrium(N0, 0.5), rig.equilibrium(N0, 0.5)
    for name in ("m_dot", "p_c", "p_2", "compressor_slope", "throttle_slope"):
        assert getattr(op, name) == pytest.approx(getattr(with_plenum, name), rel=1e-12)
    assert system.throttle.mass_flow(op.p_2, rig.p_ambient, 0.5) == pytest.approx(op.m_dot,
                                                                                 rel=1e-12)
    assert op.p_c - op.p_2 == pytest.approx(rig.pipeline.resistance * op.m_dot
                                            / rig.pipeline.density, rel=1e-12)
    res = system.simulate(1.0, N0, 0.5)
    for name, value in (("m_c", op.m_dot), ("m_t", op.m_dot), ("m_p", op.m_dot),
                        ("p_c", op.p_c), ("p_2", op.p_2), ("line_p_j", op.p_2)):
        np.testing.assert_allclose(signal(res, name), value, rtol=1e-9, err_msg=name)


@pytest.mark.parametrize("case", ["the paper's line", "no low-pass, a bleed valve"])
def test_linearisation_matches_differences_of_the_nonlinear_model(rig, case):
    """The analytic linearisation against central differences of the python-control model.
    Without a low-pass the Padé delays pass the compressor's flow to the throttle at once and
    the block solves both valve junctions together (the secant method on ṁ_t)."""
    system = no_plenum(rig) if case == "the paper's line" else no_plenum(
        rig, bleed=True, omega_l=math.inf)
    op = system.equilibrium(N0, 0.5, bleed_opening=0.4 if system.bleed_valve else 0.0)
    lin = system.linearize(op, pade_order=4)
    sys = system.nonlinear_system(pade_order=4)
    assert list(sys.state_labels) == list(lin.state_labels) == system.states(4)
    u0 = np.array([N0, 0.5, *([0.4] if system.bleed_valve else [])])
    x0 = system.steady_state(op, pade_order=4)
    assert np.abs(sys._rhs(0.0, x0, u0)).max() < 1e-6  # rounding of the 1e5 Pa states
    np.testing.assert_allclose(sys.output(0.0, x0, u0)[:4], [op.m_dot, op.p_c, op.p_2,
                                                             op.m_dot - op.m_bleed], rtol=1e-10)
    A = central_jacobian(sys, x0, u0)
    # Central differences of smooth laws: rounding of the 1e5 Pa states, ~1e-9 of the scale.
    np.testing.assert_allclose(lin.A, A, rtol=1e-5, atol=1e-7 * np.abs(lin.A).max())


def test_exact_frequency_response_against_an_assembly_written_here(rig):
    """Lossless (R = 0, no low-pass) the Krus line is Eq. 8 exactly: the coupled rig's
    exact-delay FRD from the throttle against duct, Eq. 8 two-port and throttle assembled
    here at every frequency (1e-9)."""
    system = no_plenum(rig, resistance=0.0, omega_l=math.inf)
    op = system.equilibrium(N0, 0.5)
    line, rho = system.pipeline, system.pipeline.density
    omega = np.linspace(0.5, 10.0 * math.pi / line.tau, 300)
    got = system.frequency_response(op, omega)
    eq8 = line.frequency_response(omega, model="exact").frdata  # (q_i, p_j) -> (p_i, q_j)
    inertance, a, g = system.duct_length / system.duct_area, op.compressor_slope, \
        op.throttle_slope
    g_y = system.throttle.flow_derivatives(op.p_2, system.p_ambient, 0.5)[2]
    expected = []
    for k, w in enumerate(omega):  # unknowns ṁ_c, p_c, p_j, q_j for a unit opening
        t = eq8[:, :, k]
        M = np.array([[1j * w * inertance - a, 1.0, 0.0, 0.0],  # the duct, p_1 held
                      [-t[0, 0] / rho, 1.0, -t[0, 1], 0.0],      # p_c = p_i
                      [-t[1, 0] / rho, 0.0, -t[1, 1], 1.0],
                      [0.0, 0.0, g, rho]])                        # -ρ q_j = g p_j + g_y y
        expected.append(np.linalg.solve(M, [0.0, 0.0, 0.0, -g_y]))
    expected = np.array(expected).T
    y = got.frdata[:, got.input_labels.index("throttle_opening")]
    for name, row in (("m_c", 0), ("p_c", 1), ("p_2", 2)):
        np.testing.assert_allclose(y[got.output_labels.index(name)], expected[row],
                                   rtol=1e-9, atol=1e-9 * np.abs(expected[row]).max(),
                                   err_msg=name)


def test_pade_frequency_response_converges_to_the_exact_one(rig):
    """Padé delays of order 12 against the exact e^(-jωτ) up to ω = 3π/τ (34 Hz, six times
    the line's quarter-wave frequency): the FRDs agree to 1e-7 of their peak (measured
    5e-9)."""
    system = no_plenum(rig)
    op = system.equilibrium(N0, 0.5)
    omega = np.linspace(1.0, 3.0 * math.pi / system.pipeline.tau, 200)
    exact = system.frequency_response(op, omega).frdata
    pade = system.frequency_response(op, omega, delay="pade", pade_order=12).frdata
    scale = np.abs(exact).max(axis=2, keepdims=True)
    assert np.max(np.abs(pade - exact) / scale) < 1e-7


@DRAWS
@given(m_c=st.floats(-2.0, 8.0), p_2=st.floats(1.2e5, 2.2e5), opening=st.floats(0.1, 1.0),
       bleed=st.floats(0.0, 1.0), wave=st.lists(st.floats(-0.05, 0.05), min_size=8,
                                                max_size=8))
def test_kernel_matches_the_blocks_at_random_states(rig, m_c, p_2, opening, bleed, wave):
    """The kernel's throttle-ended line (with a bleed valve at the outlet) against the
    python-control blocks with the delays cut (the arriving waves as inputs) and the
    Greitzer block's junctions: the same compiled laws, joined the same way. Rounding only:
    p_2 to 1e-12; ṁ_t to 1e-9 (+1e-12 kg/s: near zero flow the throttle's √Δp slope turns
    a 1e-12 pressure difference into a larger relative one); the line rates to 1e-11 of
    their terms' size and dṁ_c/dt to 1e-10 (each a difference of pressures ~1e5 Pa)."""
    system = no_plenum(rig, bleed=True)
    line = system.pipeline
    states, c_i, c_j, _ = line.steady_state(m_c / line.density, p_2)
    scale = abs(c_i) + abs(c_j)
    x = np.array([m_c, *(s + w * scale for s, w in zip(states, wave, strict=False))])
    waves = [(c_i + wave[6] * scale, c_j + wave[7] * scale)]
    dx, outputs, _, names = derivatives(system, x, speed=N0, throttle_opening=opening,
                                        bleed_opening=bleed, delayed_waves=waves, p_2=p_2)
    blocks = [b for b in chains.chain_blocks(system, reservoir=True)
              if not isinstance(b, Delay)]
    model = interconnect.state_space(blocks, ["m_in", "m_t", "line_c_i_delayed",
                                              "line_c_j_delayed"],
                                     ["p_c", "p_2", "line_p_i", "line_p_j"], pade_order=1)
    d = model.D[:2, :2].copy()  # the ends' instantaneous parts (no cross terms: no delay)
    assert d[0, 1] == d[1, 0] == 0.0
    cut = [names.index(s) for s in model.state_labels]
    u_waves = np.array([waves[0][0], waves[0][1]])
    psi = model.C[:2] @ x[cut] + model.D[:2, 2:] @ u_waves
    p_t, m_t, psi_c = nonlinear._end_junctions(system.law(), psi[0], psi[1], d, m_c, bleed,
                                               opening)
    assert outputs["p_2"] == pytest.approx(p_t, rel=1e-12)
    assert outputs["m_t"] == pytest.approx(m_t, rel=1e-9, abs=1e-12)
    m_in = m_c - outputs["m_b"]
    u = np.array([m_in, m_t, *u_waves])
    rates = model.A @ x[cut] + model.B @ u
    size = np.abs(model.A) @ np.abs(x[cut]) + np.abs(model.B) @ np.abs(u)
    np.testing.assert_allclose(dx[cut], rates, rtol=1e-11, atol=1e-11 * size.max())
    y = model.C @ x[cut] + model.D @ u
    assert outputs["p_c"] == pytest.approx(y[0], rel=1e-12)
    block = nonlinear._greitzer(system, d[0, 0], "m_in", 1.0, d)
    greitzer = block._rhs(0.0, x[:1], np.array([N0, opening, bleed, psi_c - d[0, 1] * m_t,
                                                psi[1]]))
    assert dx[0] == pytest.approx(greitzer[0], rel=1e-10, abs=1e-10 * abs(m_c) + 1e-12)


def test_a_small_throttle_ramp_in_the_kernel_follows_the_linearisation(rig):
    """Linear vs small-amplitude nonlinear: a 0.2 % throttle ramp over 0.1 s on the stable
    rig, the compiled exact-delay kernel against the Padé-12 linearisation's response, to
    5e-3 of the response's swing (measured 1.7e-3 to 1.8e-3 for p_c, ṁ_c and p_2: the
    second-order terms of a 0.2 % step)."""
    system = no_plenum(rig)
    op = system.equilibrium(N0, 0.5)
    ramp = piecewise_linear([0.0, 0.1], [0.5, 0.501])
    res = system.simulate(2.0, N0, ramp)
    lin = system.linearize(op, pade_order=12)
    t = res.time
    u = np.vstack([np.zeros_like(t), ramp(t) - 0.5])
    linear = ct.forced_response(lin, t, u)
    for name, value in (("p_c", op.p_c), ("m_c", op.m_dot), ("p_2", op.p_2)):
        deviation = signal(res, name) - value
        predicted = linear.outputs[lin.output_labels.index(name)]
        assert np.abs(deviation - predicted).max() < 5e-3 * np.ptp(predicted), name


def test_surge_line_is_where_the_linearisation_turns_unstable(rig):
    """The surge line's opening separates stable from unstable linearisations (the rightmost
    pole's real part changes sign within ±0.2 % of it), and the nonlinear run surges below
    it (flow reversal) and settles above it."""
    system = no_plenum(rig)
    opening = float(system.surge_line([N0]).throttle_opening[0])
    right = [system.poles(system.equilibrium(N0, y))[0].real
             for y in (opening * 1.002, opening / 1.002)]
    assert right[0] < 0.0 < right[1]
    for factor, surges in ((1.1, False), (0.8, True)):
        res = system.simulate(30.0, N0, into_surge(factor * opening))
        late = res.time > 20.0
        m_c = signal(res, "m_c")[late]
        # Settled: the closing's transient decays to < 1e-6 of the flow; surge: reverse flow.
        assert (m_c.min() < 0.0) if surges else (np.ptp(m_c) < 1e-6 * m_c.mean()), factor


# -- bad input -----------------------------------------------------------------------------
def test_a_system_without_plenum_needs_a_line(rig):
    with pytest.raises(ParameterError, match="^plenum_volume:.*pipeline"):
        dataclasses.replace(rig, plenum_volume=None, pipeline=None)
    with pytest.raises(ParameterError, match=r"^pipeline\[1\]:.*plenum_volume"):
        dataclasses.replace(rig, plenum_volume=None,
                            pipeline=[rig.pipeline, Volume(1.0, 340.0)])


def test_plenum_quantities_and_the_paper_s_variants_are_refused_by_name(rig):
    system = no_plenum(rig)
    with pytest.raises(ParameterError, match="^plenum_volume:.*no plenum"):
        system.helmholtz_frequency  # noqa: B018
    with pytest.raises(ParameterError, match="^plenum_volume:.*no plenum"):
        system.greitzer_b(N0)
    with pytest.raises(ParameterError, match="^line_model:.*plenum"):
        system.simulate(1.0, N0, 0.5, line_model="moc")
    with pytest.raises(ParameterError, match="^pressure_dependent:.*plenum"):
        system.simulate(1.0, N0, 0.5, pressure_dependent=True)
    op = system.equilibrium(N0, 0.5)
    x = [op.m_dot, *system.pipeline.steady_state(op.m_dot / system.pipeline.density,
                                                 op.p_2)[0]]
    with pytest.raises(ParameterError, match="^p_2:"):
        derivatives(system, x, speed=N0, throttle_opening=0.5)


def test_an_explicit_initial_state_starts_the_line_at_p_2(rig):
    """[m_c, p_2]: the line starts in steady flow m_c to p_2 (here the equilibrium's, so
    the run stays there to 1e-9)."""
    system = no_plenum(rig)
    op = system.equilibrium(N0, 0.5)
    res = system.simulate(0.5, N0, 0.5, initial_state=[op.m_dot, op.p_2])
    np.testing.assert_allclose(signal(res, "p_c"), op.p_c, rtol=1e-9)


def test_rig_file_without_plenum_volume_round_trips(tmp_path, rig):
    system = no_plenum(rig)
    path = save_rig(tmp_path / "rig.toml", system, RunSettings(0.5, N0, 0.5, {}))
    assert "volume" not in path.read_text(encoding="utf-8").split("[plenum]")[1].split("[")[0]
    again, run = load_config(path)
    assert again.plenum_volume is None and again.pipeline == system.pipeline
    a, b = system.simulate(0.5, N0, 0.4), again.simulate(run.t_final, run.speed, 0.4)
    np.testing.assert_array_equal(a.outputs, b.outputs)
    greitzer = dataclasses.replace(rig, pipeline=None, plenum_volume=9.82)
    text = save_rig(tmp_path / "g.toml", greitzer, RunSettings(0.5, N0, 0.5, {})).read_text(
        encoding="utf-8")
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("volume = 9.82\n", ""), encoding="utf-8")
    with pytest.raises(ConfigError, match="^plenum.volume:.*pipeline"):
        load_config(bad)
