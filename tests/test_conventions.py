"""Hardening (issue #12): python-control's conventions — named signals, T and U, results that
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
