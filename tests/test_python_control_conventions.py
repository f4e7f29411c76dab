"""python-control's conventions — named signals, T and U, results that
plot, loops with integral action, warnings where a result is an approximation.

Each test here failed on main before the fix it guards.
"""

import dataclasses

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from compressor_control import Actuator, IECValve, ParameterError, piecewise_linear
from compressor_control import surge_control as sc
from compressor_control.analysis import limit_cycle, limit_cycle_plot
from compressor_control.rigs import van_helvoirt_2007, van_helvoirt_2007_line

SPEED = 15723.0
CLOSING = piecewise_linear([0.0, 2.0], [0.6, 0.25])  # into deep surge (surge line at 0.333)


def test_line_filters_carry_named_signals():
    # H, K and G came out with python-control's default u[0]/y[0]; their signals are named
    # after the paper's Eqs. 12-14 so they can be connected by name (ct.interconnect).
    line = van_helvoirt_2007_line()
    for name, (inp, out) in {"H": ("q", "p"), "K": ("q", "p"), "G": ("c", "psi")}.items():
        filt = getattr(line, name)()
        assert (filt.name, filt.input_labels, filt.output_labels) == (name, [inp], [out])
    assert complex(line.K()(1j)) == pytest.approx(line.Z0)


def test_simulate_takes_python_controls_T_and_U():
    rig = van_helvoirt_2007(pipeline=True)
    reference = rig.simulate(20.0, SPEED, CLOSING)
    # The ramp sampled on T is the same input (collinear samples are no corners), so the
    # steps and their results are the same: equal to rounding (1e-12 of p_c ~ 1.5e5 Pa).
    T = reference.time
    sampled = rig.simulate(T, np.full(T.size, SPEED), CLOSING(T))
    np.testing.assert_allclose(sampled.outputs, reference.outputs, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(sampled.inputs[1], CLOSING(T))
    # Outputs on an uneven T: the same interpolation of the same steps.
    chosen = np.random.default_rng(0).choice(T.size - 1, 300, replace=False)
    uneven = T[np.append(np.sort(chosen), T.size - 1)]  # the same end: the same last step
    on_T = rig.simulate(uneven, SPEED, CLOSING)
    assert on_T.time.tolist() == uneven.tolist()
    np.testing.assert_allclose(on_T.outputs, reference.outputs[:, np.isin(T, uneven)],
                               rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("call, name", [
    (lambda rig: rig.simulate(5.0, SPEED, [0.5, 0.4]), "throttle_opening"),
    (lambda rig: rig.simulate([0.0, 1.0, 2.0], SPEED, [0.5, 0.4]), "throttle_opening"),
    (lambda rig: rig.simulate([0.0, 1.0], [SPEED, np.nan], 0.5), "speed"),
    (lambda rig: rig.simulate([0.0, 2.0, 1.0], SPEED, 0.5), "t_final"),
    (lambda rig: rig.simulate([-1.0, 2.0], SPEED, 0.5), "t_final"),
    (lambda rig: rig.simulate([[0.0, 2.0]], SPEED, 0.5), "t_final"),
    (lambda rig: rig.simulate([0.0, 2.0], SPEED, 0.5, output_rate=100.0), "output_rate"),
])
def test_bad_time_grids_and_samples_are_refused_by_name(call, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        call(van_helvoirt_2007(pipeline=True))


def test_closed_loop_runs_record_every_valves_command():
    bleed = IECValve(kv=300.0, x_t=0.7, temperature=302.6)
    rig = dataclasses.replace(van_helvoirt_2007(pipeline=True), bleed_valve=bleed,
                              actuators={"bleed_opening": Actuator(time_constant=0.02)})
    op = rig.equilibrium(SPEED, 0.3, bleed_opening=0.1)
    gain, start = 2e-4, 1.0
    control = sc.proportional(gain, measurement="p_2", actuator="bleed_opening",
                              setpoint=op.p_2, bias=0.1, start_time=start)
    res = rig.simulate(3.0, SPEED, CLOSING, bleed_opening=0.05, controller=control)
    out = dict(zip(res.output_labels, res.outputs, strict=True))
    # Before the start the valve follows its open-loop command, then the controller's
    # u = bias + K (p_2 - p_2*): linear in p_2, so the interpolated records agree to rounding.
    before, after = res.time < start, res.time >= start
    np.testing.assert_allclose(out["bleed_command"][before], 0.05, rtol=1e-12)
    np.testing.assert_allclose(out["bleed_command"][after],
                               0.1 + gain * (out["p_2"][after] - op.p_2), rtol=1e-9)
    np.testing.assert_allclose(out["throttle_command"], CLOSING(res.time), rtol=1e-12)
    np.testing.assert_array_equal(res.inputs[2], 0.05)  # the open-loop input, as given


def test_limit_cycles_take_the_system_or_what_simulate_recorded():
    rig = van_helvoirt_2007(pipeline=False)
    res = rig.simulate(20.0, SPEED, CLOSING)
    by_value = limit_cycle(res, rig.p_ambient)
    for other in (limit_cycle(res), limit_cycle(res, rig)):
        np.testing.assert_array_equal(other.pressure_rise, by_value.pressure_rise)
    ax = limit_cycle_plot(res, label="Greitzer")
    assert ax.get_lines()[0].get_label() == "Greitzer"
    ax = limit_cycle_plot(limit_cycle(res, label="own"), label="given")
    assert ax.get_lines()[0].get_label() == "given"
    with pytest.raises(ParameterError, match="^p_ambient:"):
        limit_cycle_plot(by_value, rig)


# -- loops with integral action, root loci ------------------------------------------------------

BLEED = IECValve(kv=300.0, x_t=0.7, temperature=302.6)


def bleed_rig(pipeline):
    return dataclasses.replace(van_helvoirt_2007(pipeline=pipeline), bleed_valve=BLEED,
                               actuators={"bleed_opening": Actuator(time_constant=0.02)})


@pytest.mark.parametrize("pipeline", [False, True])
@pytest.mark.parametrize("throttle", [0.45, 0.30])  # either side of the surge line (0.333)
@pytest.mark.parametrize("ki", [1e-6, -1e-6])
def test_pi_loops_get_one_verdict_from_nyquist_and_from_the_pade_poles(pipeline, throttle, ki):
    # analyse_loop crashed on a PI (L infinite at ω = 0), and without the indentation the
    # count missed the integrator's pole. kp = 1.2e-4 /Pa lies in the stable P range of all
    # four plants.
    rig = bleed_rig(pipeline)
    op = rig.equilibrium(SPEED, throttle, bleed_opening=0.1)
    kp = 1.2e-4
    pi = sc.pi_controller(kp, ki, measurement="p_2", actuator="bleed_opening",
                          setpoint=op.p_2, bias=0.1)
    a = sc.analyse_loop(rig, op, pi)
    assert a.verdicts["exact roots"] == a.nyquist_stable == a.pole_stable
    assert a.indented.tolist() == [0.0] and a.loop.omega[0] > 0
    assert not np.isnan([a.gain_margin, a.phase_margin]).any()
    # The DC gain from bleed to p_2 changes sign at the surge line, and with it the sign of
    # integral action that is stable: the slow closed-loop pole is, to first order in ki,
    # s = ki G(0) / (1 - kp G(0)) (2 %: the next order is ~ s / the nearest other pole).
    g0 = float(np.real(sc.plant(rig, op, actuator="bleed_opening", measurement="p_2")(0)))
    assert (g0 > 0) == (throttle < 0.333)
    slow = ki * g0 / (1 - kp * g0)
    nearest = a.closed_loop_poles[np.argmin(np.abs(a.closed_loop_poles - slow))]
    assert nearest.real == pytest.approx(slow, rel=2e-2) and nearest.imag == 0
    assert a.stable == (ki * g0 < 0)


def test_the_root_locus_from_the_state_space_is_python_controls_and_plots():
    import control as ct

    greitzer, coupled = bleed_rig(False), bleed_rig(True)
    op = greitzer.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    rl = sc.root_locus(greitzer, op, actuator="bleed_opening", measurement="p_2")
    assert isinstance(rl, ct.PoleZeroData)
    # The Greitzer plant is of third order: python-control's polynomial root locus is
    # accurate there, and the two agree (sorted roots, 1e-9 of the largest, ~50 rad/s).
    G = sc.plant(greitzer, op, actuator="bleed_opening", measurement="p_2")
    ref = ct.root_locus_map(-G, gains=rl.gains)
    # Without a line the exact locus is the eigenvalues' (rounded to 1e-9 before sorting, so
    # that a conjugate pair whose real parts differ by rounding sorts alike).
    np.testing.assert_allclose(np.sort_complex(rl.loci.round(9)),
                               np.sort_complex(ref.loci.round(9)), atol=5e-8)
    # The Padé-8 coupled plant: the loci cross into the left half-plane exactly over the
    # stable gain range.
    op = coupled.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    lo, hi = sc.stable_gain_range(coupled, op, actuator="bleed_opening", measurement="p_2",
                                  delay="pade")
    rl = sc.root_locus(coupled, op, actuator="bleed_opening", measurement="p_2", delay="pade")
    stable = np.max(rl.loci.real, axis=1) < 0
    np.testing.assert_array_equal(stable, (rl.gains > lo) & (rl.gains < hi))
    edges = sc.root_locus(coupled, op, actuator="bleed_opening", measurement="p_2",
                          gains=[lo, hi], delay="pade")
    np.testing.assert_allclose(np.max(edges.loci.real, axis=1), 0.0, atol=1e-7)
    rl.plot()


def test_stable_gain_range_scales_any_dynamic_controller():
    rig = bleed_rig(True)
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    pi = sc.pi_controller(1.2e-4, -1e-6, measurement="p_2", actuator="bleed_opening",
                          setpoint=op.p_2, bias=0.1)
    lo, hi = sc.stable_gain_range(rig, op, controller=pi)
    assert lo < 1.0 < hi  # the design itself is stable (the test above)
    edges = sc.root_locus(rig, op, pi, gains=[lo, hi])
    np.testing.assert_allclose(np.max(edges.loci.real, axis=1), 0.0, atol=1e-7)
    # A proportional controller of gain 1 is the proportional range itself.
    one = sc.proportional(1.0, measurement="p_2", actuator="bleed_opening", setpoint=op.p_2,
                          bias=0.1)
    np.testing.assert_allclose(
        sc.stable_gain_range(rig, op, controller=one, gains=np.geomspace(1e-6, 1e-2, 400)),
        sc.stable_gain_range(rig, op, actuator="bleed_opening", measurement="p_2"), rtol=1e-8)
    with pytest.raises(ParameterError, match="^actuator:"):
        sc.stable_gain_range(rig, op, controller=pi, actuator="bleed_opening")
    with pytest.raises(ParameterError, match="^controller:"):
        sc.root_locus(rig, op)


# -- warnings where a result is an approximation ------------------------------------------------

@pytest.mark.parametrize("order", [1, 3, 8, 20])
def test_the_pade_bandwidth_is_where_the_approximant_leaves_the_delay_by_one_percent(order):
    from test_pade_orders import exact_pade

    from compressor_control.components.delay import pade_bandwidth

    x = pade_bandwidth(order)
    # The exact approximant (its coefficients in fractions) is off by 1e-2 there, less below.
    errors = np.abs(exact_pade(order, [x, 0.99 * x]) - np.exp(-1j * np.array([x, 0.99 * x])))
    assert errors[0] == pytest.approx(1e-2, rel=1e-9)
    assert errors[1] < 1e-2


def test_pade_responses_beyond_their_bandwidth_warn():
    from compressor_control import ApproximationWarning
    from compressor_control.components.delay import pade_bandwidth

    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(SPEED, 0.5)
    top = pade_bandwidth(8) / rig.pipeline.tau  # 240 rad/s
    rig.frequency_response(op, np.linspace(0.0, 0.999 * top, 50), delay="pade")  # silent
    with pytest.warns(ApproximationWarning, match="^pade_order=8: .* 240.5 rad/s"):
        rig.frequency_response(op, np.linspace(0.0, 1.01 * top, 50), delay="pade")
    rig.frequency_response(op, np.linspace(0.0, 2 * top, 50))  # exact delays: silent


def test_the_map_beyond_its_measured_flows_warns_once_where_it_is_used():
    from compressor_control import ApproximationWarning

    rig = van_helvoirt_2007(pipeline=True)
    assert rig.compressor.measured_flow(SPEED) == pytest.approx(6.4236, rel=1e-4)
    rig.equilibrium(SPEED, 0.6)  # 5.38 kg/s: silent
    with pytest.warns(ApproximationWarning, match="^equilibrium: compressor flow 7.2"):
        rig.equilibrium(SPEED, 1.0)
    opening = piecewise_linear([0.0, 1.0], [0.6, 0.9])
    with pytest.warns(ApproximationWarning, match="^simulate, at t = ") as caught:
        rig.simulate(3.0, SPEED, opening)
    assert len(caught) == 1
    rig.surge_line([SPEED])  # its scan starts at opening 1 but finds the boundary: silent


# -- units ---------------------------------------------------------------------------------------

def test_every_signal_has_a_unit_and_a_row_in_the_units_table():
    from pathlib import Path

    from compressor_control.signals import MEASUREMENTS, SIMULATION_OUTPUTS, UNITS, unit

    table = (Path(__file__).parents[1] / "docs" / "units.rst").read_text()
    for name in {*UNITS, *SIMULATION_OUTPUTS, *MEASUREMENTS}:
        assert f"``{name}``" in table, name
    rig = bleed_rig(True)
    op = rig.equilibrium(SPEED, 0.3, bleed_opening=0.1)
    pi = sc.pi_controller(1.2e-4, -1e-6, measurement="p_2", actuator="bleed_opening",
                          setpoint=op.p_2, bias=0.1)
    res = rig.simulate(0.5, SPEED, 0.3, bleed_opening=0.1, controller=pi)
    for name in [*res.output_labels, *res.state_labels, *res.input_labels]:
        assert unit(name) in {"kg/s", "Pa", "rad/s", "rev/min", "1"}, name


def test_bode_axes_carry_units():
    import control as ct

    from compressor_control.analysis import label_bode_axes

    rig = van_helvoirt_2007(pipeline=True)
    frd = rig.frequency_response(rig.equilibrium(SPEED, 0.5), np.logspace(-1, 2, 20))
    cplt = label_bode_axes(ct.bode_plot(frd["p_c", "throttle_opening"]), "p_c",
                           "throttle_opening")
    axes = cplt.axes.reshape(-1)
    assert axes[0].get_ylabel() == "|p_c / throttle_opening| (Pa per unit)"
    assert (axes[1].get_ylabel(), axes[1].get_xlabel()) == ("phase (deg)", "ω (rad/s)")
    cplt = label_bode_axes(ct.bode_plot(frd["m_c", "speed"], dB=True), "m_c", "speed", dB=True)
    assert cplt.axes[0, 0].get_ylabel() == "|m_c / speed| (dB re 1 kg/s per rev/min)"
