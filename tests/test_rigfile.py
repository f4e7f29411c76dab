"""Rig files: one schema, every part the Python API builds, exact round trips,
``compressor-control check``, closed-loop scenarios from a file, errors that name the key."""

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from compressor_control import (
    Actuator,
    CompressorMap,
    IECValve,
    SquareRootThrottle,
    piecewise_linear,
)
from compressor_control import surge_control as sc
from compressor_control.analysis import flow_reversals
from compressor_control.cli import main
from compressor_control.components.friction import (
    RIG_FRICTION_LAWS,
    VardyBrownFriction,
    ZielkeFriction,
)
from compressor_control.components.gas import Gas
from compressor_control.components.line import SwitchedCutoff, TransmissionLine
from compressor_control.components.piping import Volume
from compressor_control.components.rig_form import rig_keys
from compressor_control.components.rotor import Rotor
from compressor_control.components.valves import VALVE_LAWS
from compressor_control.config import (
    ConfigError,
    RunSettings,
    load_config,
    same_rig,
    save_rig,
)
from compressor_control.config.schema import LINE_KEYS, PARTS, REQUIRED, SCHEMA, reference
from compressor_control.model.system import CompressionSystem
from compressor_control.rigs import MEASURED_SPEEDS, van_helvoirt_2007

EXAMPLES = Path(__file__).parents[1] / "examples"
OPEN_LOOP, ANTI_SURGE = EXAMPLES / "van_helvoirt_2007.toml", EXAMPLES / "anti_surge.toml"
CLASSES = {c.__name__: c for c in (CompressionSystem, CompressorMap, Gas, IECValve,
                                   SquareRootThrottle, TransmissionLine, Actuator,
                                   sc.FeedbackController, sc.SurgeControlLine, RunSettings,
                                   SwitchedCutoff, Rotor, Volume)}
CLASSES["SpeedLine"] = type(van_helvoirt_2007().compressor.lines[0])


# -- one schema --------------------------------------------------------------------------------

def test_every_field_of_every_class_built_is_a_key_or_said_to_be_derived():
    covered = {(name, f) for name, f in (part.split(".") for part in PARTS)}
    for sec in SCHEMA:
        keys = [*sec.keys, *(k for key in sec.keys for k in key.keys)]
        for cls in sec.builds:
            covered |= {(cls, k.field) for k in keys if k.field}
            covered |= {(cls, f) for f in sec.derived}
    missing = [f"{name}.{f.name}" for name, cls in CLASSES.items()
               for f in dataclasses.fields(cls) if f.init and (name, f.name) not in covered]
    assert missing == []
    # ... and every key's field is a field of a class its section builds.
    for sec in SCHEMA:
        fields = {f.name for cls in sec.builds for f in dataclasses.fields(CLASSES[cls])}
        keys = [*sec.keys, *(k for key in sec.keys for k in key.keys)]
        assert {k.field for k in keys if k.field} <= fields, sec.name


def test_the_docs_page_is_the_schema():
    text = reference()
    for sec in SCHEMA:
        assert f"[{sec.name}" in text
        for key in sec.keys:
            assert f"``{key.name}``" in text and key.doc in text
    assert (Path(__file__).parents[1] / "docs" / "conf.py").read_text().count("reference()") == 1


# -- round trips -------------------------------------------------------------------------------

@pytest.mark.parametrize("path", [OPEN_LOOP, ANTI_SURGE], ids=["open_loop", "anti_surge"])
def test_a_file_written_back_loads_to_the_same_objects(tmp_path, path):
    system, run = load_config(path)
    again = load_config(save_rig(tmp_path / "again.toml", system, run))
    assert same_rig(system, again[0]) and same_rig(run, again[1])
    # Written a second time, the file itself is the same.
    twice = save_rig(tmp_path / "twice.toml", *again)
    assert twice.read_text() == (tmp_path / "again.toml").read_text()


@pytest.mark.parametrize("pipeline", [True, False])
def test_the_preset_round_trips_through_a_file(tmp_path, pipeline):
    preset = van_helvoirt_2007(pipeline=pipeline)
    run = RunSettings(10.0, 15723.0, piecewise_linear([0.0, 2.0], [0.6, 0.25]),
                      {"output_rate": 256.0, "max_step": 2e-3})
    system, back = load_config(save_rig(tmp_path / "preset.toml", preset, run))
    assert same_rig(system, preset) and same_rig(back, run)


def test_every_part_round_trips(tmp_path):
    """A Moore–Greitzer map, square-root valves in all three places, every actuator, the
    switched cut-off and a lead-lag controller starting late."""
    rig = dataclasses.replace(
        van_helvoirt_2007(pipeline=True),
        compressor=CompressorMap.moore_greitzer(speed=15723.0, shutoff_pressure=4.56e4,
                                                semi_height=7.3e3, semi_width=1.62),
        throttle=SquareRootThrottle(gain=0.04), bleed_valve=SquareRootThrottle(gain=0.01),
        close_coupled_valve=SquareRootThrottle(gain=0.3), impeller_diameter=0.3,
        actuators={"throttle_opening": Actuator(time_constant=0.1),
                   "bleed_opening": Actuator(time_constant=0.02, opening_rate=5.0,
                                             closing_rate=0.1)})
    control = sc.lead_lag(2e-4, 3.0, 30.0, measurement="p_c", actuator="bleed_opening",
                          setpoint=1.5e5, bias=0.1, start_time=2.0, anti_windup=False)
    run = RunSettings(5.0, piecewise_linear([0.0, 2.0], [15723.0, 17000.0]), 0.5, {
        "output_rate": 128.0, "max_step": 1e-3, "bleed_opening": 0.1,
        "initial_state": np.array([4.0, 1.52e5]),
        "ccv_opening": piecewise_linear([0.0, 1.0], [1.0, 0.9]), "controller": control,
        "switched_cutoff": SwitchedCutoff(positive=1.4, negative=4.0, hysteresis=0.05)})
    system, back = load_config(save_rig(tmp_path / "all.toml", rig, run))
    assert same_rig(system, rig) and same_rig(back, run)


def test_what_a_file_cannot_hold_is_refused_by_name(tmp_path):
    from compressor_control import ParameterError

    rig = van_helvoirt_2007()
    with pytest.raises(ParameterError, match="^run.throttle_opening:"):
        save_rig(tmp_path / "x.toml", rig, RunSettings(1.0, 15723.0, lambda t: 0.5, {}))
    assert not (tmp_path / "x.toml").exists()


# -- closed loop from a file -------------------------------------------------------------------

def test_the_anti_surge_file_is_the_python_scenario_and_holds_the_rig_off_surge(tmp_path):
    # The scenario of examples/surge_control_design.py, built in Python...
    rig = dataclasses.replace(
        van_helvoirt_2007(pipeline=True),
        bleed_valve=IECValve(kv=300.0, x_t=0.7, temperature=302.6),
        actuators={"bleed_opening": Actuator(time_constant=0.02, opening_rate=5.0,
                                             closing_rate=0.1)})
    line = sc.SurgeControlLine(rig.surge_line(MEASURED_SPEEDS), margin=0.1)
    control = sc.anti_surge_controller(line, kp=1.0, ki=2.0)
    # ... is what the file describes, but for the map points (rounded to 6 digits in the
    # file: the equilibrium agrees to 1e-7).
    system, run = load_config(ANTI_SURGE)
    for name in ("bleed_valve", "actuators", "pipeline", "throttle"):
        assert same_rig(getattr(system, name), getattr(rig, name)), name
    controller = run.options["controller"]
    assert same_rig(controller.system, control.system)
    np.testing.assert_allclose(controller.control_line.table, line.table, rtol=1e-6)
    # Simulated by the CLI: no flow reversal, held on the control line (10 % margin).
    assert main(["simulate", str(ANTI_SURGE), "--out", str(tmp_path)]) == 0
    data = np.load(tmp_path / "anti_surge.npz")
    labels = list(data["output_labels"])
    assert {"bleed_command", "bleed_position", "throttle_command"} <= set(labels)
    res = system.simulate(run.t_final, run.speed, run.throttle_opening, **run.options)
    assert flow_reversals(res).to_reverse.size == 0
    m, p = res.outputs[0], res.outputs[1]
    margin = m / np.interp(p - system.p_ambient, line.surge_line.pressure_rise,
                           line.surge_line.m_dot) - 1
    assert margin[-1] == pytest.approx(0.10, abs=2e-3)  # the controller's set-point: 10 %


def test_check_prints_what_a_user_checks_first(capsys):
    assert main(["check", str(ANTI_SURGE)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{ANTI_SURGE}: valid")
    for text in ("ω_H = 6.196 rad/s", "Greitzer B = 1.88", "τ = 44.16 ms", "Z0 = 8517.7",
                 "ω_l τ = 2",
                 "surge line at 15723 rev/min: throttle opening 0.3329",
                 "68 % right of the surge line", "42.4 % BEYOND the surge line",
                 "['scl_deviation'] → bleed_opening", "control line 10 % from"):
        assert text in out, text


# -- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("old", "new", "key"), [
    ("[bleed_valve]", "[bleed_valve_]", "bleed_valve_"),
    ('type = "anti_surge"', 'type = "pid"', "controller.type"),
    ("kp = 1.0", "kp = 1.0\ngain = 2.0", "controller.gain"),
    ("kp = 1.0", 'kp = "one"', "controller.kp"),
    ("margin = 0.1", "margin = -0.1", "controller.margin"),
    ('actuator = "bleed_opening"', 'actuator = "ccv_opening"', "controller.actuator"),
    ("time_constant = 0.02     # s\nopening_rate = 5.0       # full travel in 0.2 s\n"
     "closing_rate = 0.1       # full travel in 10 s", "time_constant = 0.0",
     "controller.actuator"),  # a valve without a lag cannot be driven by feedback
    ("closing_rate = 0.1", "closing_rate = 0.0", "actuators.bleed_opening.closing_rate"),
    ("[actuators.bleed_opening]", "[actuators.blead_opening]", "actuators.blead_opening"),
    ("kv = 300.0", "kv = -300.0", "bleed_valve.kv"),
    ("bleed_opening = 0.0", "bleed_opening = 1.5", "run.bleed_opening"),
    ("# surge_line_speeds", "surge_line_speeds = [99.0]\n#", "controller.surge_line_speeds"),
    ("speed = 15723.0", "speed = { time = [0.0, 5.0], speed = [15723.0, 30000.0] }",
     "run.speed"),  # a speed schedule leaving the map
    ("speed = 15723.0", "speed = { time = [0.0, 5.0], rpm = [15723.0, 17000.0] }",
     "run.speed.rpm"),
])
def test_closed_loop_file_errors_name_the_key(tmp_path, old, new, key):
    text = ANTI_SURGE.read_text()
    assert old in text
    config = tmp_path / "rig.toml"
    config.write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError, match=f"^{re.escape(key)}:"):
        load_config(config)


def test_references_to_missing_parts_exit_2(tmp_path, capsys):
    # The anti-surge file without its bleed valve: the actuator, the controller and the run's
    # bleed command refer to a part the rig does not have.
    text = ANTI_SURGE.read_text()
    bleed = text[text.index("[bleed_valve]"):text.index("[actuators.bleed_opening]")]
    config = tmp_path / "rig.toml"
    for cut, key in ((bleed, "actuators.bleed_opening"),
                     (bleed + text[text.index("[actuators.bleed_opening]"):
                                   text.index("[controller]")], "controller.actuator")):
        config.write_text(text.replace(cut, "").replace("bleed_opening = 0.0", "#"))
        for command in (["check", str(config)],
                        ["simulate", str(config), "--out", str(tmp_path / "out")]):
            assert main(command) == 2
            err = capsys.readouterr().err.strip()
            assert f": {key}:" in err and "no [bleed_valve]" in err and "\n" not in err
    without = text[:text.index("[bleed_valve]")] + text[text.index("[run]"):]
    config.write_text(without)
    with pytest.raises(ConfigError, match="^run.bleed_opening: the rig has no"):
        load_config(config)


@pytest.mark.parametrize("friction", [
    VardyBrownFriction(1.81e-5, 1.5e5), ZielkeFriction(1.81e-5, diameter=0.31)], ids=str)
def test_a_line_with_frequency_dependent_friction_round_trips(tmp_path, friction):
    preset = van_helvoirt_2007()
    rig = dataclasses.replace(preset, pipeline=dataclasses.replace(
        preset.pipeline, friction=friction, resistance=None, omega_l=math.inf))
    run = RunSettings(1.0, 15723.0, 0.5, {"output_rate": 256.0, "max_step": 2e-3})
    system, back = load_config(save_rig(tmp_path / "friction.toml", rig, run))
    assert same_rig(system, rig) and same_rig(back, run)
    assert system.pipeline.friction == friction


def test_the_friction_keys_are_the_laws_own_rig_forms():
    """The schema's friction choice and keys are read from each law's rig_form (a new law is
    its class, its form and its entry in RIG_FRICTION_LAWS): the kinds in order after
    "steady", and every law's key with its check and unit, saying which laws take it."""
    keys = {key.name: key for key in LINE_KEYS}
    forms = [law.rig_form for law in RIG_FRICTION_LAWS]
    assert keys["friction"].choices == ("steady", "zielke", "vardy_brown")
    for form in forms:
        assert f"{form.kind} ({form.doc})" in keys["friction"].doc
        for key in form.keys:
            assert (keys[key.name].kind, keys[key.name].unit) == (key.check, key.unit)
            assert form.kind in keys[key.name].doc and keys[key.name].default is None
    assert "with vardy_brown)" in keys["reynolds"].doc


def test_the_valve_sections_are_the_valve_laws_own_rig_forms():
    """Each valve section's keys are its laws' rig forms (the throttle takes every law in
    VALVE_LAWS, the close-coupled valve the square-root law), each default the law's own
    (one place for it: the dataclass), and a saved valve writes its form's keys."""
    import dataclasses as dc

    sections = {sec.name: sec for sec in SCHEMA}
    for name, kinds in (("throttle", ("iec", "square_root")),
                        ("close_coupled_valve", ("square_root",))):
        sec = sections[name]
        assert sec.keys[0].choices == kinds and tuple(sec.variants) == kinds
        keys = {key.name: key for key in sec.keys}
        for law in (law for law in VALVE_LAWS if law.rig_form.kind in kinds):
            assert sec.variants[law.rig_form.kind][1:] == tuple(k.name for k in
                                                                 law.rig_form.keys)
            for rig_key in law.rig_form.keys:
                defaults = {f.name: f.default for f in dc.fields(law)}
                assert keys[rig_key.name].default == (REQUIRED if rig_key.required
                                                      else defaults[rig_key.name])
    valve = IECValve(kv=300.0, characteristic="equal_percentage")
    assert rig_keys(valve) == {"kv": 300.0, "x_t": 0.7, "temperature": 293.15,
                               "characteristic": "equal_percentage", "rangeability": 50.0}


def test_the_actuator_and_rotor_sections_are_their_classes_own_rig_forms(tmp_path):
    """[actuators.<input>] and [rotor] have the keys of Actuator's and Rotor's rig forms,
    each default the class's own, and a rig file's actuator and rotor come back as they
    were written."""
    import dataclasses as dc

    for name, kind in (("actuators", Actuator), ("rotor", Rotor)):
        section = next(sec for sec in SCHEMA if sec.name == name)
        defaults = {f.name: f.default for f in dc.fields(kind)}
        assert [(k.name, k.kind, k.unit, k.default) for k in section.keys] == [
            (k.name, k.check, k.unit, REQUIRED if k.required else defaults[k.name])
            for k in kind.rig_form.keys]
    lag = Actuator(time_constant=0.05, opening_rate=4.0, closing_rate=0.5)
    spool = Rotor(inertia=2.0, slip_factor=0.85)
    system = dataclasses.replace(van_helvoirt_2007(pipeline=True),
                                 bleed_valve=IECValve(kv=300.0),
                                 actuators={"bleed_opening": lag}, rotor=spool)
    run = RunSettings(1.0, 15723.0, 0.3, {"bleed_opening": 0.1})
    back, _ = load_config(save_rig(tmp_path / "rig.toml", system, run))
    assert back.actuators == {"bleed_opening": lag} and back.rotor == spool


def test_a_valve_law_outside_the_registry_is_refused_on_save(tmp_path):
    from compressor_control import ParameterError

    @dataclasses.dataclass(frozen=True)
    class Tuned(SquareRootThrottle):
        pass

    rig = dataclasses.replace(van_helvoirt_2007(), bleed_valve=Tuned(gain=0.01))
    with pytest.raises(ParameterError, match=r"^bleed_valve: a rig file holds the valve laws "
                                             r"\['IECValve', 'SquareRootThrottle'\], not Tuned"):
        save_rig(tmp_path / "tuned.toml", rig, RunSettings(1.0, 15723.0, 0.5, {}))


def test_a_friction_law_outside_the_registry_is_refused_on_save(tmp_path):
    """save_rig once wrote any unsteady law as "vardy_brown": a law the registry does not
    hold (here a subclass, which the line accepts) is refused by name."""

    @dataclasses.dataclass(frozen=True)
    class Tuned(VardyBrownFriction):
        pass

    from compressor_control import ParameterError

    preset = van_helvoirt_2007()
    rig = dataclasses.replace(preset, pipeline=dataclasses.replace(
        preset.pipeline, friction=Tuned(1.81e-5, 1.5e5), resistance=None, omega_l=math.inf))
    with pytest.raises(ParameterError, match="^friction: a rig file's line takes the "
                                             "friction laws .* not Tuned"):
        save_rig(tmp_path / "tuned.toml", rig, RunSettings(1.0, 15723.0, 0.5, {}))
    assert not (tmp_path / "tuned.toml").exists()


@pytest.mark.parametrize(("new", "key"), [
    ('friction = "zielke"', "line.viscosity"),  # missing
    ('friction = "vardy_brown"\nviscosity = 1.8e-5', "line.reynolds"),  # missing
    ('friction = "zielke"\nviscosity = 1.8e-5\nreynolds = 1e5', "line.reynolds"),
    ("viscosity = 1.8e-5", "line.viscosity"),  # without a friction law
    ('friction = "zielke"\nviscosity = -1.8e-5', "line.viscosity"),
    ('friction = "vardy_brown"\nviscosity = 1.8e-5\nreynolds = 0.0', "line.reynolds"),
    ('friction = "darcy"', "line.friction"),
])
def test_line_friction_keys_are_checked_by_name(tmp_path, new, key):
    text = OPEN_LOOP.read_text()
    old = "area = 0.0707            # A_p"
    assert old in text
    config = tmp_path / "rig.toml"
    config.write_text(text.replace(old, f"{old}\n{new}", 1))
    with pytest.raises(ConfigError, match=f"^{re.escape(key)}:"):
        load_config(config)


def test_a_friction_law_supplies_the_resistance(tmp_path):
    text = OPEN_LOOP.read_text()
    old = "resistance_per_length = 0.674"
    config = tmp_path / "rig.toml"
    config.write_text(text.replace(old, 'friction = "vardy_brown"\nviscosity = 1.81e-5\n'
                                   "reynolds = 1.5e5\n#", 1))
    line = load_config(config)[0].pipeline
    assert line.resistance == pytest.approx(line.at_flow(
        line.friction.mean_flow(line.density, line.area)).resistance, rel=1e-12)
    config.write_text(text.replace(old, "#", 1))
    with pytest.raises(ConfigError, match="^line.resistance: give"):
        load_config(config)
