"""Bad input is refused by name where it enters, nothing fails silently or half-way; frozen
objects and copies nobody can edit; runs too big are refused before they start.

Each test here failed on main before the fix it guards.
"""

import math

import numpy as np
import pytest

from compressor_control import ParameterError
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0


# -- unvalidated state -----------------------------------------------------------------------

def test_hand_written_operating_points_and_speed_lines_are_checked():
    import dataclasses

    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(SPEED, 0.5)
    # A NaN slope once gave a NaN StateSpace.
    with pytest.raises(ParameterError, match="^compressor_slope:"):
        dataclasses.replace(op, compressor_slope=math.nan)
    with pytest.raises(ParameterError, match="^throttle_opening:"):
        dataclasses.replace(op, throttle_opening=1.5)
    line = rig.compressor.lines[0]
    with pytest.raises(ParameterError, match="^peak_pressure:"):
        dataclasses.replace(line, peak_pressure=line.peak_pressure * 1.1)  # off its polynomial
    with pytest.raises(ParameterError, match="^stable:"):
        dataclasses.replace(line, stable=[np.nan, 1.0, 2.0])
    with pytest.raises(ParameterError, match="^shutoff_pressure:"):
        dataclasses.replace(line, shutoff_pressure=2 * line.peak_pressure)


def test_controller_set_points_are_checked_by_name():
    from compressor_control import surge_control as sc

    # A NaN set-point once surfaced as "the plenum pressure p_2 fell to zero".
    with pytest.raises(ParameterError, match=r"^setpoint\['p_2'\]:"):
        sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=math.nan,
                        bias=0.1)
    with pytest.raises(ParameterError, match="^setpoint:.*not inputs"):
        sc.FeedbackController(sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening",
                                              setpoint=1.5e5, bias=0.1).system,
                              {"p_2": 1.5e5, "p_c": 1.6e5}, 0.1)
    with pytest.raises(ParameterError, match="^anti_windup:"):
        sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=1.5e5,
                        bias=0.1, anti_windup="no")


def test_frozen_objects_cannot_be_changed_through_what_they_hold():
    import dataclasses

    from compressor_control import Actuator, IECValve

    rig = van_helvoirt_2007(pipeline=True)
    with pytest.raises(ValueError, match="read-only"):
        rig.compressor.lines[1].stable[-1] += 2e4  # once changed later equilibria silently
    with pytest.raises(ValueError, match="read-only"):
        rig.compressor.table.coeffs[0, 0] = 0.0
    with pytest.raises(TypeError):
        rig.actuators["throttle_opening"] = "junk"
    surge_line = rig.surge_line([15723.0, 19512.0])
    with pytest.raises(ValueError, match="read-only"):
        surge_line.m_dot[0] = 0.0
    bleed = dataclasses.replace(rig, bleed_valve=IECValve(kv=300.0, x_t=0.7),
                                actuators={"bleed_opening": Actuator(time_constant=0.02)})
    from compressor_control import surge_control as sc

    ctrl = sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=1.5e5,
                           bias=0.1)
    with pytest.raises(TypeError):
        ctrl.setpoint["p_2"] = 0.0
    assert bleed.actuator("bleed_opening").time_constant == 0.02


def test_inputs_controllers_and_run_settings_are_copies_nobody_can_edit():
    """pl.values could be rebound; a FeedbackController kept the caller's StateSpace (editing
    K.C afterwards changed the closed loop) and exposed it; RunSettings.options held
    writable arrays."""
    import control as ct

    from compressor_control import piecewise_linear
    from compressor_control import surge_control as sc
    from compressor_control.config.load import RunSettings

    times = np.array([0.0, 1.0])
    pl = piecewise_linear(times, [0.5, 0.4])
    times[1] = 5.0  # the caller's array is theirs
    assert pl.times[1] == 1.0
    with pytest.raises(AttributeError, match="immutable"):
        pl.values = np.array([0.1, 0.2])
    with pytest.raises(ValueError, match="read-only"):
        pl.values[0] = 0.1
    K = ct.ss([[-1.0]], [[1.0]], [[2e-5]], [[0.0]], inputs=["p_2"], outputs=["bleed_opening"])
    ctrl = sc.FeedbackController(K, setpoint={"p_2": 1.5e5})
    K.C[0, 0] = 1.0
    assert ctrl.system.C[0, 0] == 2e-5
    for matrix in (ctrl.system.A, ctrl.system.B, ctrl.system.C, ctrl.system.D):
        with pytest.raises(ValueError, match="read-only"):
            matrix[0, 0] = 1e3
    state = np.array([1.0, 2.0])
    run = RunSettings(1.0, SPEED, pl, {"initial_state": state})
    state[0] = 9.0
    assert run.options["initial_state"][0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        run.options["initial_state"][0] = 3.0


@pytest.mark.parametrize(("build", "name"), [
    (lambda: __import__("compressor_control").IECValve(kv=1.0, characteristic=["linear"]),
     "characteristic"),
    (lambda: __import__("compressor_control").IECValve(kv=1.0, gas="air"), "gas"),
    (lambda: __import__("dataclasses").replace(van_helvoirt_2007().compressor, extrapolate="no"),
     "extrapolate"),
    (lambda: van_helvoirt_2007(pipeline=False).equilibrium(SPEED, 0.5, bleed_opening=0.5),
     "bleed_opening"),
    (lambda: van_helvoirt_2007(pipeline=False).equilibrium(SPEED, 0.5, ccv_opening=0.5),
     "ccv_opening"),
    (lambda: van_helvoirt_2007().simulate(1.0, SPEED, 0.5, pressure_dependent="no"),
     "pressure_dependent"),
    (lambda: __import__("dataclasses").replace(van_helvoirt_2007(), gas="air"), "gas"),
    (lambda: __import__("dataclasses").replace(van_helvoirt_2007(), actuators=["x"]),
     "actuators"),
])
def test_strict_types_are_refused_by_name(build, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        build()


def test_a_line_without_low_pass_simulates_without_warnings():
    """With ω_l = ∞ every run emitted four RuntimeWarnings (ω_l interpolated); pytest turns
    warnings into errors here, and ω_l is reported as exactly what it is."""
    import dataclasses

    rig = van_helvoirt_2007(pipeline=True)
    rig = dataclasses.replace(rig, pipeline=dataclasses.replace(rig.pipeline, omega_l=math.inf))
    res = rig.simulate(1.0, SPEED, 0.5)
    outputs = np.asarray(res.outputs)
    labels = list(res.output_labels)
    assert np.all(outputs[labels.index("omega_l")] == math.inf)
    assert np.all(np.isfinite(np.delete(outputs, labels.index("omega_l"), axis=0)))


# -- size limits -------------------------------------------------------------------------------

@pytest.mark.parametrize(("t_final", "options", "name"), [
    (1e7, {}, "t_final"),                          # 5e9 steps
    (10.0, {"output_rate": 1e9}, "output_rate"),   # 1e10 samples
    (10.0, {"max_step": 1e-9}, "max_step"),        # 1e10 steps
    (60.0, {"max_step": 2e-7}, "max_step"),        # 3e8 steps: 10 GiB of tabulated input
])
def test_runs_too_big_for_memory_are_refused_before_they_start(t_final, options, name):
    """They ended in numpy's MemoryError, sometimes after the run."""
    from compressor_control.simulation.simulator import MAX_BYTES, MAX_STEPS

    assert MAX_BYTES == 4 * 1024**3 and MAX_STEPS == 10**9  # as documented
    rig = van_helvoirt_2007(pipeline=True)
    with pytest.raises(ParameterError, match=f"^{name}:.*MAX_"):
        rig.simulate(t_final, SPEED, lambda t: 0.5 + 0.0 * t, **options)


@pytest.mark.parametrize("run", [
    lambda rig: rig.simulate(1.0, SPEED, 0.5, line_model="moc", reaches=10**6),
    lambda rig: __import__("compressor_control.simulation.moc", fromlist=["x"]).simulate_line(
        rig.pipeline, 10.0, reaches=10**5,
        inlet=__import__("compressor_control.simulation.moc", fromlist=["x"]).Boundary(
            "flow", 0.01),
        outlet=__import__("compressor_control.simulation.moc", fromlist=["x"]).Boundary(
            "pressure", 2e5)),
])
def test_moc_runs_too_big_to_finish_are_refused_before_they_start(run):
    """reaches=10**6 ran for hours (> 120 s seen): 2.3e7 steps of a million nodes."""
    from compressor_control.simulation.moc import MAX_NODE_STEPS

    with pytest.raises(ParameterError, match=r"^reaches:.*MAX_NODE_STEPS"):
        run(van_helvoirt_2007(pipeline=True))
    assert MAX_NODE_STEPS == 2 * 10**9  # as documented



# -- NaN in, NaN out; sizes that cannot fit; wrong types --------------------------------------

@pytest.mark.parametrize(("call", "name"), [
    (lambda rig: rig.pipeline.steady_state(math.nan, 2e5), "q_i"),
    (lambda rig: rig.pipeline.steady_state(1.0, math.inf), "p_j"),
    (lambda rig: __import__("compressor_control").Actuator(time_constant=0.1).derivative(
        math.nan, 0.5), "command"),
    (lambda rig: __import__("compressor_control").SquareRootThrottle(gain=3.0).pressure_drop(
        [1.0, math.nan], 0.5), "m_dot"),
    (lambda rig: rig.line_drop(math.nan), "m_dot"),
    (lambda rig: rig.line_drop("1.0"), "m_dot"),
])
def test_non_finite_arguments_are_refused_where_they_enter(call, name):
    """They came back as NaN."""
    with pytest.raises(ParameterError, match=f"^{name}: "):
        call(van_helvoirt_2007(pipeline=True))


def test_features_of_a_response_with_a_nan_sample_are_refused():
    """surge_frequency and power_spectrum returned NaN."""
    import control as ct

    from compressor_control.analysis import power_spectrum, surge_frequency

    t = np.linspace(0.0, 10.0, 2561)
    m = 3.0 + np.sin(2 * np.pi * 0.5 * t)
    y = np.vstack([m, 1.5e5 + 1e3 * np.sin(2 * np.pi * 0.5 * t)])
    y[1, 1000] = math.nan
    y[0, 1200] = math.nan
    response = ct.TimeResponseData(t, y, output_labels=["m_c", "p_c"], issiso=False)
    with pytest.raises(ParameterError, match=r"^response: p_c holds a NaN .*t = 3.90625 s"):
        power_spectrum(response)
    with pytest.raises(ParameterError, match=r"^response: m_c holds a NaN .*sample 1200"):
        surge_frequency(response)


@pytest.mark.parametrize(("call", "name", "limit"), [
    (lambda rig: rig.pipeline.frequency_response(np.linspace(0.0, 1e3, 10**7)), "omega",
     "MAX_FREQUENCIES"),
    (lambda rig: rig.pipeline.resonances(10**9), "count", "MAX_FREQUENCIES"),
    (lambda rig: rig.pipeline.simulate(1e9, 0.01, 2e5), "t_final", "MAX_BYTES"),
    (lambda rig: __import__("compressor_control.calibration", fromlist=["x"]).grid(
        {"duct_length": range(10**5), "plenum_volume": range(10**5)}), "axes", "MAX_CASES"),
])
def test_sizes_that_cannot_fit_are_refused_by_name_before_allocating(call, name, limit):
    with pytest.raises(ParameterError, match=f"^{name}: .*{limit}"):
        call(van_helvoirt_2007(pipeline=True))


@pytest.mark.parametrize(("executor", "message"), [
    ("threads", "executor: must be an Executor"),
    ("shut down", "executor: cannot take the cases"),
])
def test_a_sweep_without_a_working_executor_is_refused_by_name(executor, message):
    from concurrent.futures import ThreadPoolExecutor

    from compressor_control.calibration import sweep

    if executor == "shut down":
        executor = ThreadPoolExecutor(1)
        executor.shutdown()
    with pytest.raises(ParameterError, match=message):
        sweep(van_helvoirt_2007(pipeline=True), [{"duct_length": 10.0}], speed=SPEED,
              throttle_opening=0.25, t_final=2.0, t_start=1.0, executor=executor)


def test_strings_are_not_numbers():
    """'0.5' was parsed as 0.5 (piecewise_linear(['0', '1'], ...), frequencies 'abc')."""
    from compressor_control import piecewise_linear

    rig = van_helvoirt_2007(pipeline=True)
    for call, name in [(lambda: piecewise_linear(["0", "1"], [0.5, 0.4]), "times"),
                       (lambda: piecewise_linear([0, 1], ["a", "b"]), "values"),
                       (lambda: piecewise_linear([[0, 1], [2]], [0.5, 0.4]), "times"),
                       (lambda: rig.pipeline.frequency_response("abc"), "omega"),
                       (lambda: rig.pipeline.frequency_response([1.0, 2j]), "omega")]:
        with pytest.raises(ParameterError, match=f"^{name}: must be an array"):
            call()


def _rig_and_op():
    rig = van_helvoirt_2007(pipeline=True)
    return rig, rig.equilibrium(SPEED, 0.5)


@pytest.mark.parametrize(("call", "name"), [
    (lambda rig, op: rig.linearize(None), "op"),
    (lambda rig, op: rig.steady_state("op"), "op"),
    (lambda rig, op: rig.frequency_response("op", [1.0]), "op"),
    (lambda rig, op: rig.simulate(1.0, SPEED, lambda t: None), "throttle_opening"),
    (lambda rig, op: rig.simulate(1.0, SPEED, lambda t: "0.5"), "throttle_opening"),
    (lambda rig, op: rig.simulate(1.0, SPEED, lambda t: [0.5, 0.4]), "throttle_opening"),
    (lambda rig, op: rig.simulate(1.0, SPEED, lambda t: 0.5 + 1j), "throttle_opening"),
    (lambda rig, op: rig.simulate(1.0, lambda t: None, 0.5), "speed"),
    (lambda rig, op: rig.simulate(1.0, SPEED, 0.5, initial_state="eq"), "initial_state"),
    (lambda rig, op: rig.simulate(1.0, SPEED, 0.5, initial_state={"m_c": 1.0}),
     "initial_state"),
    (lambda rig, op: rig.simulate(["0", "1"], SPEED, 0.5), "t_final"),
    (lambda rig, op: rig.surge_line("15723"), "speeds"),
    (lambda rig, op: rig.actuator("bogus"), "name"),
    (lambda rig, op: __import__("compressor_control").surge_control.proportional(
        1e-4, measurement="p_2", actuator="bogus", setpoint=1.5e5, bias=0.1), "actuator"),
    (lambda rig, op: __import__("compressor_control").CompressorMap.from_points(
        [[13783.0, 3.0, 4e4], [13783.0, 3.5]], shutoff_pressure={13783.0: 3e4}), "points"),
    (lambda rig, op: __import__("compressor_control").IECValve(kv=300.0, x_t=0.7).mass_flow(
        [2e5, 2.1e5], [1e5, 1e5, 1e5], 0.5), "p_up"),
    (lambda rig, op: rig.compressor.pressure_rise("3.0", SPEED), "m_dot"),
])
def test_wrong_types_and_shapes_are_refused_by_name(call, name):
    """They reached numpy or python-control (AttributeError, TypeError, a broadcast
    ValueError), or a string was read as a number."""
    rig, op = _rig_and_op()
    with pytest.raises(ParameterError, match=f"^{name}: "):
        call(rig, op)


def test_a_dry_run_plans_what_the_run_takes():
    rig = van_helvoirt_2007(pipeline=True)
    plan = rig.simulate(2.0, SPEED, 0.5, dry_run=True)
    res = rig.simulate(2.0, SPEED, 0.5)
    assert plan.samples == res.time.size and plan.step == res.params["step"]
    assert plan.steps == math.ceil(2.0 / plan.step - 1e-9)
    moc = rig.simulate(2.0, SPEED, 0.5, line_model="moc", reaches=16, dry_run=True)
    assert moc.step == pytest.approx(rig.pipeline.tau / 16, rel=1e-12)


# -- huge but finite parameters ----------------------------------------------------------------

@pytest.mark.parametrize(("build", "name"), [
    (lambda rig: __import__("compressor_control").Gas(gamma=1e308), "gamma"),
    (lambda rig: __import__("compressor_control").Gas(gamma=1e30), "gamma"),
    (lambda rig: __import__("compressor_control").Gas(gas_constant=1e30), "gas_constant"),
    (lambda rig: __import__("compressor_control").SquareRootThrottle(gain=1e308), "gain"),
    (lambda rig: __import__("dataclasses").replace(rig.pipeline, omega_l=1e308), "omega_l"),
    (lambda rig: __import__("dataclasses").replace(rig.pipeline, resistance=1e30),
     "resistance"),
    (lambda rig: __import__("compressor_control").components.friction.BlasiusFriction(
        viscosity=1e308), "viscosity"),
])
def test_huge_parameters_are_refused_where_they_enter(build, name):
    """1e308 gave NaN or inf results, or Overflow/ZeroDivision tracebacks deep inside."""
    with pytest.raises(ParameterError, match=f"^{name}: (must|R/Z0 = 1.17e\\+26 is over)"):
        build(van_helvoirt_2007(pipeline=True))


def test_a_line_filter_too_fast_to_step_is_refused_by_name():
    """ω_l = 1e30 ran into "p_2 fell to zero" (RK4 unstable on the low-pass); the line's
    fastest filter sets the steps per delay, and a need beyond 1e6 is refused."""
    import dataclasses

    rig = van_helvoirt_2007(pipeline=True)
    fast = dataclasses.replace(rig, pipeline=dataclasses.replace(rig.pipeline, omega_l=1e30))
    with pytest.raises(ParameterError, match=r"^line: its fastest filter needs 2.21e\+28 RK4"):
        fast.simulate(1.0, SPEED, 0.5)
    line = rig.pipeline  # the preset: ω_l τ = 2, ω_d τ = 0.8, κ = 1.25: one step is stable
    assert line.min_steps_per_delay == 1
    stiff = dataclasses.replace(line, omega_l=100.0 / line.tau)
    assert stiff.min_steps_per_delay == 50  # ω_l h <= 2


def test_a_shutoff_pressure_for_a_speed_the_map_lacks_is_refused():
    from compressor_control import CompressorMap

    points = [[13783.0, m, 4.5e4 - 2e3 * m * m] for m in (3.0, 3.5, 4.0, 4.5)]
    with pytest.raises(ParameterError, match="^shutoff_pressure: no speed line at 12345"):
        CompressorMap.from_points(points, shutoff_pressure={13783.0: 3e4, 12345.0: 3e4})
