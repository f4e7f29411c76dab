"""Piping chains: lines and volumes in series on both sides of the compressor."""

import dataclasses
import math

import numpy as np
import pytest
from conftest import DRAWS, central_jacobian
from hypothesis import given
from hypothesis import strategies as st

from compressor_control import ConfigError, ParameterError, analysis
from compressor_control.components import interconnect, piping
from compressor_control.components.delay import Delay
from compressor_control.components.delay_systems import from_blocks
from compressor_control.components.piping import Volume
from compressor_control.config import load_config, save_rig
from compressor_control.config.load import RunSettings
from compressor_control.model import chains, nonlinear
from compressor_control.rigs import van_helvoirt_2007
from compressor_control.simulation.probe import derivatives

N0 = 15723.0


@pytest.fixture(scope="module")
def rig():
    return van_helvoirt_2007()


def test_a_volume_node_integrates_the_mass_flows_into_it():
    """(V/c²) dp/dt = Σ ṁ in, the one mass balance of the kernel and the linear blocks: the
    line ending at the node delivers, the next one draws; the compressor adds ṁ_c - ṁ_b at
    its outlet and takes ṁ_c at its inlet, where a recycle valve's ṁ_r comes in, and nowhere
    else (the values are exact in binary, so the balance is checked exactly)."""
    c = Volume(2.0, 348.7).capacitance
    assert piping.volume_rate(c, piping.VOLUME, 3.0, 1.0, 9.0, 9.0, 9.0) == 2.0 * c
    assert piping.volume_rate(c, piping.OUTLET, 0.0, 2.5, 3.0, 0.5, 9.0) == 0.0
    assert piping.volume_rate(c, piping.OUTLET, 0.0, 2.0, 3.0, 0.5, 9.0) == 0.5 * c
    assert piping.volume_rate(c, piping.INLET, 2.5, 0.0, 2.5, 0.0, 0.0) == 0.0
    assert piping.volume_rate(c, piping.INLET, 3.0, 0.0, 2.5, 0.0, 0.0) == 0.5 * c
    assert piping.volume_rate(c, piping.INLET, 1.5, 0.0, 2.5, 9.0, 1.0) == 0.0


def segment(line, length, **changes):
    """A piece of ``line`` of ``length`` m (its resistance pro rata, ω_l = 2/τ of the piece)."""
    piece = dataclasses.replace(line, length=length,
                                resistance=line.resistance * length / line.length, **changes)
    return dataclasses.replace(piece, omega_l=2.0 / piece.tau)


def chained(rig):
    """A discharge chain with a volume and a direct junction, and a suction chain ending in a
    volume at the compressor inlet."""
    line, c = rig.pipeline, rig.sound_speed
    return dataclasses.replace(
        rig, pipeline=[segment(line, 6.0), segment(line, 4.0, area=0.05), Volume(1.5, c),
                       segment(line, 5.4)],
        suction_line=[segment(line, 5.0, density=1.2), Volume(0.4, 343.0)])


# -- facts ---------------------------------------------------------------------------------
def test_a_lossless_line_split_in_halves_is_the_exact_whole(rig):
    """Lossless (R = 0, no low-pass) the Krus line is exact: the chain of two halves, joined
    directly, has the exact (Eq. 8) two-port of the whole line (1e-9; rounding, 1e-13)."""
    whole = dataclasses.replace(rig.pipeline, resistance=0.0, omega_l=math.inf)
    half = dataclasses.replace(whole, length=whole.length / 2)
    system = dataclasses.replace(rig, pipeline=[half, half])
    omega = np.linspace(0.5, 12.0 * math.pi / whole.tau, 400)
    fresp = from_blocks(chains.chain_blocks(system), ["m_in", "p_2"],
                        ["p_c", "m_p"]).frequency_response(omega).frdata
    rho = whole.density  # chain (ṁ_in, p_2) -> (p_c, ṁ_p); Eq. 8 (q_i, p_j) -> (p_i, q_j)
    chain = np.array([[fresp[0, 0] * rho, fresp[0, 1]], [-fresp[1, 0], -fresp[1, 1] / rho]])
    exact = whole.frequency_response(omega, model="exact").frdata
    np.testing.assert_allclose(chain, exact, rtol=1e-9, atol=1e-9 * np.abs(exact).max())


def test_a_lossy_krus_line_split_in_halves_against_the_exact_whole(rig):
    """With friction the Krus halves are not the whole: each lumps its own share of R into
    its G and H (the Krus line is exact only without loss), so two halves approximate the
    exact Eq. 8 line (steady R, no low-pass) more closely than the whole. The first peak of
    |p_i/ṁ_i| (far end held): the same frequency to the grid's 0.01 %; heights 0.21 % (whole)
    and 0.006 % (halves) above the exact one."""
    whole = dataclasses.replace(rig.pipeline, omega_l=math.inf)
    half = dataclasses.replace(whole, length=whole.length / 2, resistance=whole.resistance / 2)
    omega = np.linspace(0.25 * math.pi / whole.tau, 0.75 * math.pi / whole.tau, 4001)

    def peak(system):  # p_c per ṁ_in with p_2 held
        z = np.abs(from_blocks(chains.chain_blocks(system), ["m_in", "p_2"],
                               ["p_c"]).frequency_response(omega).frdata[0, 0])
        return omega[np.argmax(z)], z.max()

    exact = np.abs(whole.frequency_response(omega, model="exact").frdata[0, 0]) / whole.density
    reference = omega[np.argmax(exact)], exact.max()
    errors = []
    for system in (dataclasses.replace(rig, pipeline=whole),
                   dataclasses.replace(rig, pipeline=[half, half])):
        frequency, height = peak(system)
        assert frequency == pytest.approx(reference[0], rel=2e-4)  # the grid's spacing
        errors.append(abs(height / reference[1] - 1.0))
    assert errors[0] < 5e-3 and errors[1] < errors[0] / 10


def test_the_simulation_of_a_lossless_split_line_is_that_of_the_whole(rig):
    """Same step, a smooth input (no kinks): the compiled kernel's chain and its single line
    give the same surge to rounding (1e-12 of the swings)."""
    whole = dataclasses.replace(rig.pipeline, resistance=0.0, omega_l=math.inf)
    half = dataclasses.replace(whole, length=whole.length / 2)
    max_step = whole.tau / 24.0 * 1.0001

    def throttle(t):
        return 0.25 + 0.35 * np.exp(-t)

    one = dataclasses.replace(rig, pipeline=whole).simulate(10.0, N0, throttle,
                                                            max_step=max_step)
    two = dataclasses.replace(rig, pipeline=[half, half]).simulate(10.0, N0, throttle,
                                                                   max_step=max_step)
    for name in ("m_c", "p_c", "p_2"):
        a, b = one.outputs[one.output_labels.index(name)], two.outputs[two.output_labels.index(
            name)]
        assert np.abs(a - b).max() < 1e-12 * np.ptp(a), name
    joint = two.outputs[two.output_labels.index("pipeline0_p_j")]
    np.testing.assert_array_equal(joint, two.outputs[two.output_labels.index("pipeline1_p_i")])


def test_steady_flow_through_a_chain_conserves_mass_and_adds_the_drops(rig):
    system = chained(rig)
    op = system.equilibrium(N0, 0.5)
    res = system.simulate(2.0, N0, 0.5)
    out = {name: res.outputs[k] for k, name in enumerate(res.output_labels)}
    flows = [out[f"{name}_m_{end}"] for name in ("suction0", "pipeline0", "pipeline1",
                                                 "pipeline3") for end in ("i", "j")]
    for flow in flows:  # ṁ_c = ṁ_t through every element, held (no start-up transient)
        np.testing.assert_allclose(flow, op.m_dot, rtol=1e-9)
    np.testing.assert_allclose(out["m_t"], op.m_dot, rtol=1e-9)
    drops = {name: line.resistance * op.m_dot / line.density for name, line in
             piping.nodes(system.suction, system.discharge)[0]}
    for name, drop in drops.items():
        np.testing.assert_allclose(out[f"{name}_p_i"] - out[f"{name}_p_j"], drop, rtol=1e-6)
    assert op.p_c - op.p_2 == pytest.approx(sum(v for k, v in drops.items()
                                                if k.startswith("pipeline")), rel=1e-12)
    np.testing.assert_allclose(out["suction1_p"], rig.p_ambient - drops["suction0"],
                               rtol=1e-12)
    np.testing.assert_allclose(out["pipeline2_p"], op.p_2 + drops["pipeline3"], rtol=1e-12)


def test_suction_line_frequency_response_against_an_assembly_written_here(rig):
    """Greitzer (Table 1) with a suction line: δp_2/δy from the line's exact-delay Krus
    two-port and the Greitzer equations solved by hand at each frequency, against
    ``frequency_response`` (1e-9)."""
    greitzer = van_helvoirt_2007(pipeline=False)
    line = segment(rig.pipeline, 8.0, density=1.2)
    system = dataclasses.replace(greitzer, suction_line=line)
    op = system.equilibrium(N0, 0.5)
    omega = np.logspace(-1, 2.3, 120)
    frd = system.frequency_response(op, omega)
    got = frd.frdata[system.outputs.index("p_2"), system.inputs.index("throttle_opening")]
    T = line.frequency_response(omega).frdata  # [p_i, q_j] = T [q_i, p_j]
    a, g = op.compressor_slope, op.throttle_slope
    g_y = float(system.throttle.flow_derivatives(op.p_2, op.p_1, 0.5)[2])
    duct, plenum = system.duct_area / system.duct_length, system.sound_speed**2 / \
        system.plenum_volume
    expected = []
    for k, w in enumerate(omega):
        s = 1j * w
        # Unknowns δṁ, δp_2, q_i, δp_s: the reservoir holds p_i = 0, the inlet draws ṁ.
        M = np.array([
            [s - duct * a, duct, 0.0, -duct],
            [-plenum, s + plenum * g, 0.0, 0.0],
            [0.0, 0.0, T[0, 0, k], T[0, 1, k]],
            [1.0 / line.density, 0.0, T[1, 0, k], T[1, 1, k]]])
        rhs = np.array([0.0, -plenum * g_y, 0.0, 0.0])
        expected.append(np.linalg.solve(M, rhs)[1])
    np.testing.assert_allclose(got, expected, rtol=1e-9)


def test_linearisation_with_chains_matches_differences_of_the_nonlinear_model(rig):
    system = chained(rig)
    op = system.equilibrium(N0, 0.5)
    lin = system.linearize(op, pade_order=4)
    sys = system.nonlinear_system(pade_order=4)
    assert list(sys.state_labels) == list(lin.state_labels) == system.states(4)
    x0, u0 = system.steady_state(op, pade_order=4), np.array([N0, 0.5])
    assert np.abs(sys._rhs(0.0, x0, u0)).max() < 1e-7  # the steady state (rounding of 1e5 Pa)
    A = central_jacobian(sys, x0, u0)
    # Central differences of smooth laws: rounding of the 1e5 Pa states, ~1e-9 of the scale.
    np.testing.assert_allclose(lin.A, A, rtol=1e-5, atol=1e-7 * np.abs(lin.A).max())


@DRAWS
@given(m_c=st.floats(-2.0, 8.0), p_2=st.floats(1.2e5, 2.2e5), opening=st.floats(0.1, 1.0),
       wave=st.lists(st.floats(-0.05, 0.05), min_size=64, max_size=64))
def test_chain_kernel_matches_the_chain_blocks_at_random_states(rig, m_c, p_2, opening, wave):
    """The kernel's piping (lines, a direct junction, volumes, the suction chain) against the
    python-control models' blocks with the delays cut (the arriving waves as inputs) and the
    Greitzer block: the same compiled laws, joined the same way (1e-12 of the scale)."""
    system = chained(rig)
    lines, points = piping.nodes(system.suction, system.discharge)
    steady = piping.steady_flow(system.suction, system.discharge, m_c=m_c, m_bleed=0.0,
                                p_1=system.p_ambient, p_2=p_2)
    x = [m_c, p_2]
    waves = []
    for k, ((_, line), (q_i, p_j)) in enumerate(zip(lines, steady.lines, strict=True)):
        states, c_i, c_j, _ = line.steady_state(q_i, p_j)
        scale = abs(c_i) + abs(c_j)
        x += [s + w * scale for s, w in zip(states, wave[8 * k:8 * k + states.size],
                                            strict=False)]
        waves.append((c_i + wave[8 * k + 6] * scale, c_j + wave[8 * k + 7] * scale))
    volumes = [p.volume for p in points if p.volume is not None]
    x += [steady.volumes[v] * (1.0 + w) for v, w in zip(volumes, wave[-len(volumes):],
                                                      strict=True)]
    x = np.array(x)
    dx, outputs, _, names = derivatives(system, x, speed=N0, throttle_opening=opening,
                                        delayed_waves=waves)
    blocks = [b for b in chains.chain_blocks(system, reservoir=True) if not isinstance(b, Delay)]
    delayed = [f"{name}_c_{end}_delayed" for name, _ in lines for end in ("i", "j")]
    ends = [name for name in system.chain_signals if name[-4:] in ("_p_i", "_m_i", "_p_j",
                                                                   "_m_j")]
    signals = [*ends, *(f"{name}_c_{end}" for name, _ in lines for end in ("i", "j"))]
    model = interconnect.state_space(blocks, ["m_in", "p_2", "m_c", "p_1", *delayed],
                                     ["p_c", "m_p", "p_s", *signals], pade_order=1)
    chain_states = [names.index(s) for s in model.state_labels]
    u = np.array([m_c, p_2, m_c, system.p_ambient, *(c for pair in waves for c in pair)])
    rates = model.A @ x[chain_states] + model.B @ u
    y = model.C @ x[chain_states] + model.D @ u
    scale = np.abs(model.A) @ np.abs(x[chain_states]) + np.abs(model.B) @ np.abs(u)
    np.testing.assert_allclose(dx[chain_states], rates, rtol=1e-12, atol=1e-12 * scale.max())
    p_c, m_p, p_s = y[:3]
    for name, value in zip(signals, y[3:], strict=True):
        assert outputs[name] == pytest.approx(value, rel=1e-11, abs=1e-9 * p_2), name
    assert outputs["p_c"] == pytest.approx(p_c, rel=1e-12)
    block = nonlinear._greitzer(system, 0.0, "m_in", 1.0)  # a volume at the outlet: k = 0
    greitzer = block._rhs(0.0, x[:2], np.array([N0, opening, p_c, m_p, p_s]))
    np.testing.assert_allclose(dx[:2], greitzer, rtol=1e-12, atol=1e-12 * np.abs(dx[:2]).max())


# -- bad input -----------------------------------------------------------------------------
V = Volume(1.0, 340.0)


@pytest.mark.parametrize(("name", "chain", "where", "text"), [
    ("pipeline", [], "pipeline", "empty chain"),
    ("pipeline", "15.4 m", "pipeline", "TransmissionLine, a sequence"),
    ("pipeline", ["15.4 m"], r"pipeline\[0\]", "TransmissionLine or a Volume"),
    ("pipeline", ["line", V, V, "line"], r"pipeline\[2\]", "two volumes in a row"),
    ("pipeline", ["line", V], r"pipeline\[1\]", "next to the plenum"),
    ("suction_line", [V, "line"], r"suction_line\[0\]", "reservoir"),
    ("pipeline", ["line"] * 9, "pipeline", "more than 8 lines"),
])
def test_chains_that_cannot_be_closed_are_refused_by_name(rig, name, chain, where, text):
    value = chain if isinstance(chain, str) else [rig.pipeline if e == "line" else e
                                                  for e in chain]
    with pytest.raises(ParameterError, match=f"^{where}:.*{text}"):
        dataclasses.replace(rig, **{name: value})


@pytest.mark.parametrize(("volume", "speed", "name"), [(0.0, 340.0, "volume"),
                                                      (-1.0, 340.0, "volume"),
                                                      (1.0, 0.0, "sound_speed")])
def test_non_positive_volumes_are_refused(volume, speed, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        Volume(volume, speed)


def test_the_paper_s_variants_refuse_a_chain(rig):
    system = chained(rig)
    with pytest.raises(ParameterError, match="^pressure_dependent:.*chain"):
        system.simulate(1.0, N0, 0.5, pressure_dependent=True)
    with pytest.raises(ParameterError, match="^line_model:.*chain"):
        system.simulate(1.0, N0, 0.5, line_model="moc")


# -- rig files -----------------------------------------------------------------------------
def test_rig_file_with_chains_round_trips(tmp_path, rig):
    system = chained(rig)
    path = save_rig(tmp_path / "rig.toml", system, RunSettings(1.0, N0, 0.5, {}))
    again, run = load_config(path)
    assert again.discharge == system.discharge and again.suction == system.suction
    a, b = system.simulate(1.0, N0, 0.5), again.simulate(run.t_final, run.speed,
                                                          run.throttle_opening)
    np.testing.assert_array_equal(a.outputs, b.outputs)


@pytest.mark.parametrize(("table", "key"), [
    ('[[pipeline]]\ntype = "pump"\n', r"pipeline\[0\]\.type"),
    ('[[pipeline]]\ntype = "volume"\nvolume = -1.0\nsound_speed = 340.0\n'
     '[[pipeline]]\ntype = "line"\nlength = 1.0\narea = 0.07\ndensity = 1.7\n'
     "speed_of_sound = 348.0\n", r"pipeline\[0\]\.volume"),
    ('[[pipeline]]\ntype = "volume"\nvolume = 1.0\n', r"pipeline\[0\]\.sound_speed"),
    ('[[pipeline]]\ntype = "volume"\nvolume = 1.0\nsound_speed = 340.0\nlength = 2.0\n',
     r"pipeline\[0\]\.length"),
    ('[[suction_line]]\ntype = "line"\nlength = -1.0\narea = 0.07\ndensity = 1.2\n'
     "speed_of_sound = 343.0\n", r"suction_line\[0\]\.length"),
])
def test_rig_file_chain_errors_name_the_key(tmp_path, table, key):
    greitzer = van_helvoirt_2007(pipeline=False)
    body = save_rig(tmp_path / "base.toml", greitzer, RunSettings(1.0, N0, 0.5, {})).read_text(
        encoding="utf-8")
    bad = tmp_path / "bad.toml"
    bad.write_text(body + "\n" + table, encoding="utf-8")
    with pytest.raises(ConfigError, match=f"^{key}"):
        load_config(bad)


def test_piping_pressures_plot_draws_every_node(rig):
    system = chained(rig)
    res = system.simulate(1.0, N0, 0.5)
    ax = analysis.piping_pressures_plot(res, t_window=(0.0, 0.5))
    # Nodes: the suction line's two ends, the inlet volume, three discharge lines' i ends,
    # the volume between them and the last line's j end (the plenum).
    assert [line.get_label() for line in ax.get_lines()] == [
        "suction0_p_i", "pipeline0_p_i", "pipeline1_p_i", "pipeline3_p_i", "suction1_p",
        "pipeline2_p", "pipeline3_p_j"]
    with pytest.raises(ValueError, match="^response:"):
        analysis.piping_pressures_plot(rig.simulate(0.1, N0, 0.5))


def test_surge_line_with_chains_is_where_the_linearisation_turns_unstable(rig):
    """On the chained rig the surge line's opening separates stable from unstable
    linearisations (the rightmost pole's real part changes sign within ±0.2 % of it)."""
    system = chained(rig)
    opening = float(system.surge_line([N0]).throttle_opening[0])
    right = [system.poles(system.equilibrium(N0, y))[0].real
             for y in (opening * 1.002, opening / 1.002)]
    assert right[0] < 0.0 < right[1]


def test_single_line_analyses_refuse_a_chain_by_name(rig):
    from compressor_control.calibration.parameters import get_parameter
    from compressor_control.calibration.sensitivity import feature_values

    system = chained(rig)
    with pytest.raises(ParameterError, match="^parameters:.*pipeline.length"):
        get_parameter(system, "pipeline.length")
    with pytest.raises(ParameterError, match="^features:.*chain"):
        feature_values(system, speed=N0, throttle_opening=0.3, features=["transient_frequency"])


def test_pade_and_loop_analyses_take_a_chain(rig):
    """The Padé frequency response warns by the longest line's delay; the loop analysis's
    default grid reaches 40/τ of the shortest."""
    import warnings

    from compressor_control import ApproximationWarning
    from compressor_control.surge_control.loop import default_omega

    system = chained(rig)
    op = system.equilibrium(N0, 0.5)
    top = 40.0 / min(system.delays)
    assert default_omega(system)[-1] == pytest.approx(top)
    with pytest.warns(ApproximationWarning, match="pade_order=2"):
        system.frequency_response(op, [1.0, 10.0 / max(system.delays)], delay="pade",
                                  pade_order=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        system.frequency_response(op, [1.0, 2.0], delay="pade", pade_order=8)
