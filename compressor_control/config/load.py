"""Reading rig files by the schema: checks of every key, then the objects they describe.

Every error is a :class:`~compressor_control.ConfigError` naming the key as written in the file
(``controller.kp``, ``actuators.bleed_opening.time_constant``) and the value given.
"""

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from .. import _atomic, _checks
from .. import surge_control as sc
from ..components.actuators import Actuator
from ..components.characteristic import CompressorMap
from ..components.friction import VardyBrownFriction, ZielkeFriction
from ..components.gas import Gas
from ..components.line import SwitchedCutoff, TransmissionLine
from ..components.piping import Volume
from ..components.rotor import Rotor
from ..components.valves import IECValve, SquareRootThrottle
from ..errors import ConfigError, ConvergenceError, ParameterError
from ..model.system import CompressionSystem
from ..signals import VALVE_INPUTS
from ..simulation.pack import piecewise_linear
from .schema import KINDS, REQUIRED, SCHEMA, Section

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["RunSettings", "load_config", "read_config"]

#: The valve sections and the inputs they add.
VALVE_SECTIONS = {"throttle_opening": "throttle", "bleed_opening": "bleed_valve",
                  "ccv_opening": "close_coupled_valve"}


@dataclass(frozen=True)
class RunSettings:
    """The ``[run]`` section (and a ``[controller]``), ready for
    :meth:`CompressionSystem.simulate`:
    ``system.simulate(run.t_final, run.speed, run.throttle_opening, **run.options)``.

    Parameters
    ----------
    t_final : float
        End time in s.
    speed : float or PiecewiseLinear
        Rotor speed in rev/min.
    throttle_opening : float or PiecewiseLinear
        The throttle command.
    options : mapping
        The other keyword arguments of ``simulate`` (``bleed_opening``, ``controller``, ...).
    """

    t_final: float
    speed: float
    throttle_opening: object
    options: Mapping

    def __post_init__(self):
        options = {key: _checks.read_only(value) for key, value in dict(self.options).items()}
        object.__setattr__(self, "options", MappingProxyType(options))


def load_config(path) -> tuple[CompressionSystem, RunSettings]:
    """Read a rig file: the :class:`CompressionSystem` and its run settings.

    Parameters
    ----------
    path : str or pathlib.Path
        The rig file.

    Raises
    ------
    ConfigError
        Naming the key as written, for a missing, unknown or invalid entry, a reference to
        a part the rig does not have, or a file that is not UTF-8 TOML.
    FileNotFoundError
        If ``path`` does not exist.
    """
    values = read_config(path)
    system = _system(values)
    return system, _run_settings(values, system)


def read_config(path) -> dict:
    """The file's values by section and key, checked and converted by the schema, with the
    defaults of the keys not given (``None`` for optional ones); ``actuators`` by valve
    input.

    Parameters
    ----------
    path : str or pathlib.Path
        The rig file.
    """
    path = Path(path)
    _atomic.complete_pending(path.parent)  # a killed save_rig's set, finished first
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark (Windows editors) is not content
    except UnicodeDecodeError as exc:
        raise ConfigError(str(path), f"is not UTF-8 text (byte {raw[exc.start]:#04x} at "
                                     f"position {exc.start})") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), f"is not valid TOML: {exc}") from exc
    names = [s.name for s in SCHEMA]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ConfigError(unknown[0], f"unknown section; expected one of {names}")
    values = {}
    for sec in SCHEMA:
        table = data.get(sec.name)
        if table is None:
            if sec.required:
                raise ConfigError(sec.name, "missing section")
            continue
        if sec.chain:
            if not isinstance(table, list) or not table:
                raise ConfigError(sec.name, f"must be an array of tables ([[{sec.name}]], one "
                                  f"per element), got {_checks.shown(table)}")
            values[sec.name] = []
            for k, sub in enumerate(table):
                if not isinstance(sub, dict):
                    raise ConfigError(f"{sec.name}[{k}]",
                                      f"must be a table, got {_checks.shown(sub)}")
                values[sec.name].append(_section_values(sec, sub, f"{sec.name}[{k}]"))
            continue
        if not isinstance(table, dict):
            raise ConfigError(sec.name, f"must be a table, got {_checks.shown(table)}")
        if sec.per_valve:
            values[sec.name] = {}
            for valve, sub in table.items():
                name = f"{sec.name}.{valve}"
                if valve not in VALVE_INPUTS:
                    raise ConfigError(name, f"unknown valve input; expected one of "
                                      f"{list(VALVE_INPUTS)}")
                if not isinstance(sub, dict):
                    raise ConfigError(name, f"must be a table, got {_checks.shown(sub)}")
                values[sec.name][valve] = _section_values(sec, sub, name)
        else:
            values[sec.name] = _section_values(sec, table, sec.name)
    return values


# -- values ----------------------------------------------------------------------------------

def _section_values(sec: Section, table, name):
    allowed = sec.names
    kind = None
    if sec.variants:
        type_key = sec.key("type")
        if "type" not in table and type_key.default == REQUIRED:
            raise ConfigError(f"{name}.type", f"missing (one of {list(type_key.choices)})")
        kind = _value(type_key, table.get("type", type_key.default), f"{name}.type")
        allowed = sec.variants[kind]
    extra = sorted(set(table) - set(sec.names))
    if extra:
        raise ConfigError(f"{name}.{extra[0]}", f"unknown key; expected one of "
                          f"{sorted(allowed)}")
    foreign = sorted(set(table) - set(allowed))
    if foreign:
        raise ConfigError(f"{name}.{foreign[0]}", f"not a key of a {kind!r} {sec.name}; "
                          f"expected one of {sorted(allowed)}")
    for group in sec.one_of:
        group = tuple(key for key in group if key in allowed)
        if len(group) < 2:  # a group of another variant's keys
            continue
        given = [key for key in group if key in table]
        optional = any(sec.key(key).default is not None for key in group)
        if len(given) > 1 or (not given and not optional):
            raise ConfigError(f"{name}.{(given or group)[-1]}", f"give exactly one of "
                              f"{' and '.join(group)}")
    out = {}
    for key in sec.keys:
        if key.name not in allowed:
            continue
        full = f"{name}.{key.name}"
        if key.name in table:
            out[key.name] = _value(key, table[key.name], full)
        elif key.default == REQUIRED and not any(key.name in g for g in sec.one_of):
            raise ConfigError(full, f"missing ({_kind_text(key)} expected)")
        else:
            out[key.name] = None if key.default == REQUIRED else key.default
    return out


def _kind_text(key):
    return f"a {KINDS[key.kind]}" if key.kind != "inline" else "an inline table"


def _value(key, value, name):
    """``value`` of ``key`` checked and converted by its kind."""
    kind = key.kind
    if kind in ("number", "positive", "nonnegative", "fraction", "positive_or_inf"):
        return _number(value, name, kind)
    if kind == "integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(name, f"expected an integer, got {_checks.shown(value)}")
        return value
    if kind == "boolean":
        if not isinstance(value, bool):
            raise ConfigError(name, f"expected true or false, got {_checks.shown(value)}")
        return value
    if kind == "choice":
        if not isinstance(value, str) or value not in key.choices:
            raise ConfigError(name, f"expected one of {list(key.choices)}, got "
                              f"{_checks.shown(value)}")
        return value
    if kind == "points":
        return _array(value, name, "a list of [speed, m_dot, pressure_rise] rows of numbers",
                      columns=3)
    if kind == "pairs":
        if isinstance(value, list):
            rows = _array(value, name, "a number or a list of [speed, value] pairs", columns=2)
            return {float(s): float(v) for s, v in rows}
        return _number(value, name, "positive")
    if kind == "numbers":
        rows = _array(value, name, "a list of numbers")
        if rows.ndim != 1 or rows.size == 0:
            raise ConfigError(name, "expected a non-empty list of numbers, got "
                              f"{_checks.shown(value)}")
        return rows
    if kind == "matrix":
        return _matrix(value, name)
    if kind == "names":
        if not isinstance(value, list) or not value or not all(
                isinstance(v, str) and v in key.choices for v in value):
            raise ConfigError(name, f"expected a list of names from {list(key.choices)}, got "
                              f"{_checks.shown(value)}")
        return list(value)
    if kind == "schedule":
        return _schedule(value, name)
    if kind == "speed_schedule":
        return _schedule(value, name, "speed")
    if kind == "setpoint":
        if value == "equilibrium":
            return value
        if isinstance(value, dict):
            return {k: v if v == "equilibrium" else _number(v, f"{name}.{k}", "number")
                    for k, v in value.items()}
        return _number(value, name, "number")
    if kind == "inline":
        if not isinstance(value, dict):
            raise ConfigError(name, f"expected {{{', '.join(k.name + ' = ...' for k in key.keys)}"
                              f"}}, got {_checks.shown(value)}")
        sub = Section(key.name, "", (), key.keys)
        return _section_values(sub, value, name)
    raise AssertionError(kind)  # pragma: no cover - the schema names only these kinds


def _number(value, name, kind):
    if kind == "positive_or_inf" and value == "inf":
        return math.inf
    finite = kind != "positive_or_inf" or not (isinstance(value, float) and value == math.inf)
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 2**1023:
        raise ConfigError(name, f"expected a finite number, got an integer of "
                          f"{len(str(abs(value)))} digits (no float holds it)")
    if isinstance(value, bool) or not isinstance(value, int | float) or (
            finite and not math.isfinite(value)):
        expected = 'a number > 0 or "inf"' if kind == "positive_or_inf" else "a finite number"
        raise ConfigError(name, f"expected {expected}, got {_checks.shown(value)}")
    value = float(value)
    bad = {"positive": value <= 0, "positive_or_inf": value <= 0, "nonnegative": value < 0,
           "fraction": not 0 <= value <= 1}.get(kind, False)
    if bad:
        expected = {"positive": "a number > 0", "positive_or_inf": 'a number > 0 or "inf"',
                    "nonnegative": "a number >= 0", "fraction": "a number in [0, 1]"}[kind]
        raise ConfigError(name, f"expected {expected}, got {_checks.shown(value)}")
    return value


def _numbers(value, name, expected):  # strings ("3.1" too), booleans, ragged rows refused
    try:
        return _checks.numbers_array(name, value)
    except ParameterError:
        raise ConfigError(name, f"expected {expected}, got {_checks.shown(value)}") from None


def _array(value, name, expected, *, columns=None):
    arr = _numbers(value, name, expected)
    if isinstance(value, bool) or not isinstance(value, list) or (
            columns is not None and (arr.ndim != 2 or arr.shape[1] != columns)) or (
            not np.all(np.isfinite(arr))):
        raise ConfigError(name, f"expected {expected}, got {_checks.shown(value)}")
    return arr


def _matrix(value, name):
    if not isinstance(value, list) or not all(isinstance(row, list) for row in value):
        raise ConfigError(name, f"expected a list of rows of numbers ([] for none), got "
                          f"{_checks.shown(value)}")
    if not value or not value[0]:
        return np.zeros((len(value), 0))
    return _array(value, name, "a list of equal rows of numbers", columns=len(value[0]))


def _schedule(value, name, quantity="opening"):
    """A command: a number (an opening in [0, 1], a speed > 0), or {time = [...],
    <quantity> = [...]} piecewise linear (its corners declared, so tracked)."""
    kind = "fraction" if quantity == "opening" else "positive"
    if not isinstance(value, dict):
        return _number(value, name, kind)
    extra = sorted(set(value) - {"time", quantity})
    if extra:
        raise ConfigError(f"{name}.{extra[0]}", f"unknown key; expected one of "
                          f"{sorted(['time', quantity])}")
    expected = f"{{time = [...], {quantity} = [...]}} of numbers"
    times, values = (_numbers(value.get(key, f"no {key}"), name, expected)
                     for key in ("time", quantity))
    if times.shape != values.shape or times.ndim != 1 or times.size == 0 or np.any(
            np.diff(times) <= 0) or not np.all(np.isfinite(times)):
        raise ConfigError(name, f"time and {quantity} must be equal-length lists with "
                          f"strictly increasing times, got {_checks.shown(value)}")
    bad = (values < 0) | (values > 1) if quantity == "opening" else ~(values > 0)
    if np.any(bad) or not np.all(np.isfinite(values)):
        raise ConfigError(name, f"{quantity} values must lie in "
                          f"{'[0, 1]' if quantity == 'opening' else '(0, inf)'}, got "
                          f"{_checks.shown(value)}")
    return piecewise_linear(times, values)


# -- objects ---------------------------------------------------------------------------------

def _friction(t, name="line"):
    """A builder of the line's friction law (None: steady), its keys checked for the law."""
    kind = t["friction"]
    needs = {"steady": (), "zielke": ("viscosity",), "vardy_brown": ("viscosity", "reynolds")}
    for key in ("viscosity", "reynolds", "diameter"):
        if key in needs[kind] and t[key] is None:
            raise ConfigError(f"{name}.{key}", f"missing: friction = {kind!r} needs it")
        if t[key] is not None and not needs[kind]:
            raise ConfigError(f"{name}.{key}", "only with friction = 'zielke' or 'vardy_brown'")
        if key == "reynolds" and t[key] is not None and kind == "zielke":
            raise ConfigError(f"{name}.reynolds", "only with friction = 'vardy_brown'")
    if kind == "steady":
        if t["resistance"] is None and t["resistance_per_length"] is None:
            raise ConfigError(f"{name}.resistance", "give resistance_per_length or resistance "
                              "(or a friction law)")
        return None
    if kind == "zielke":
        return lambda: ZielkeFriction(t["viscosity"], t["diameter"])
    return lambda: VardyBrownFriction(t["viscosity"], t["reynolds"], t["diameter"])


def _checked(name, build, keys=()):
    """Call ``build``; re-raise a ParameterError under the key it concerns: for an argument
    of the object built that ``keys`` maps (to a key of section ``name``, or a dotted key),
    that key; else ``name``."""
    try:
        return build()
    except ConfigError:
        raise
    except ParameterError as exc:
        keys = dict(keys)
        if exc.name in keys:
            key = keys[exc.name]
            raise ConfigError(key if "." in key else f"{name}.{key}", exc.message) from exc
        raise ConfigError(name, str(exc)) from exc


def _same(*names):
    return {name: name for name in names}


def _system(v):
    gas = _checked("gas", lambda: Gas(**(v.get("gas") or {})), _same("gas_constant", "gamma"))
    plenum = v["plenum"]
    sound_speed = plenum["sound_speed"]
    if sound_speed is None:
        sound_speed = _checked("plenum.temperature",
                               lambda: gas.speed_of_sound(plenum["temperature"]))
    actuators = v.get("actuators", {})
    for valve in actuators:
        if VALVE_SECTIONS[valve] not in v:
            raise ConfigError(f"actuators.{valve}", f"the rig has no [{VALVE_SECTIONS[valve]}]")
    parts = {"compressor": _compressor(v["compressor"]),
             "throttle": _valve("throttle", v["throttle"], gas),
             "pipeline": _piping(v, "pipeline", gas),
             "suction_line": _piping(v, "suction_line", gas),
             "bleed_valve": _valve("bleed_valve", v["bleed_valve"], gas)
             if "bleed_valve" in v else None,
             "close_coupled_valve": _valve("close_coupled_valve", v["close_coupled_valve"], gas)
             if "close_coupled_valve" in v else None,
             "actuators": {valve: _checked(f"actuators.{valve}", lambda a=a: Actuator(**a),
                                           _same(*a)) for valve, a in actuators.items()},
             "rotor": _checked("rotor", lambda: Rotor(**v["rotor"]), _same(*v["rotor"]))
             if "rotor" in v else None}
    return _checked("rig", lambda: CompressionSystem(
        duct_length=v["duct"]["length"], duct_area=v["duct"]["area"],
        plenum_volume=plenum["volume"], sound_speed=sound_speed,
        p_ambient=v["ambient"]["pressure"], impeller_diameter=v["compressor"].get(
            "impeller_diameter"), gas=gas, **parts),
        {"duct_length": "duct.length", "duct_area": "duct.area",
         "plenum_volume": "plenum.volume", "sound_speed": "plenum.sound_speed",
         "p_ambient": "ambient.pressure", "impeller_diameter": "compressor.impeller_diameter",
         "rotor": "rotor.tip_radius"})


def _compressor(c):
    if c["type"] == "moore_greitzer":
        if isinstance(c["shutoff_pressure"], dict):
            raise ConfigError("compressor.shutoff_pressure", "a Moore–Greitzer cubic takes one "
                              f"number, got {_checks.shown(c['shutoff_pressure'])}")
        return _checked("compressor", lambda: CompressorMap.moore_greitzer(
            speed=c["speed"], shutoff_pressure=c["shutoff_pressure"],
            semi_height=c["semi_height"], semi_width=c["semi_width"]),
            _same("speed", "shutoff_pressure", "semi_height", "semi_width"))
    return _checked("compressor", lambda: CompressorMap.from_points(
        c["points"], shutoff_pressure=c["shutoff_pressure"], degree=c["degree"],
        extrapolate=c["extrapolate"], reverse_coefficient=c["reverse_coefficient"]),
        _same("points", "shutoff_pressure", "degree", "reverse_coefficient"))


def _valve(name, t, gas):
    if t["type"] == "square_root":
        return _checked(name, lambda: SquareRootThrottle(gain=t["gain"]), _same("gain"))
    keys = ("kv", "x_t", "temperature", "characteristic", "rangeability")
    return _checked(name, lambda: IECValve(**{k: t[k] for k in keys}, gas=gas), _same(*keys))


def _piping(v, name, gas):
    """The [line] section, or the chain [[pipeline]] / [[suction_line]]."""
    if name == "pipeline" and "line" in v:
        if "pipeline" in v:
            raise ConfigError("pipeline", "give [line] or [[pipeline]], not both")
        return _line(v["line"], gas)
    if name not in v:
        return None
    elements = []
    for k, t in enumerate(v[name]):
        where = f"{name}[{k}]"
        if t["type"] == "line":
            elements.append(_line(t, gas, where))
            continue
        sound_speed = t["sound_speed"]
        if sound_speed is None:
            if t["temperature"] is None:
                raise ConfigError(f"{where}.sound_speed", "give exactly one of temperature "
                                  "and sound_speed")
            sound_speed = _checked(f"{where}.temperature",
                                   lambda t=t: gas.speed_of_sound(t["temperature"]))
        elements.append(_checked(where, lambda t=t, c=sound_speed: Volume(t["volume"], c),
                                 {"volume": "volume", "sound_speed": "sound_speed"}))
    return elements


def _line(t, gas, name="line"):
    pressure_given = t["density"] is None
    temperature_given = t["speed_of_sound"] is None
    length, area = t["length"], t["area"]
    c0 = _checked(f"{name}.temperature", lambda: gas.speed_of_sound(t["temperature"])) \
        if temperature_given else t["speed_of_sound"]
    density = _checked(name, lambda: gas.density(t["pressure"], t["temperature"])) \
        if pressure_given else t["density"]
    resistance = t["resistance"]
    if resistance is not None and t["resistance_per_length"] is not None:
        raise ConfigError(f"{name}.resistance", "give exactly one of resistance_per_length and "
                          "resistance")
    if resistance is None and t["resistance_per_length"] is not None:
        resistance = t["resistance_per_length"] * length / area
    omega_l = t["omega_l"]
    if omega_l is None:
        omega_l = t["omega_l_tau"] * c0 / length
    friction = _friction(t, name)
    return _checked(name, lambda: TransmissionLine(
        length=length, area=area, density=density, speed_of_sound=c0, resistance=resistance,
        kappa=t["kappa"], omega_l=omega_l, friction=friction() if friction else None),
        {"length": "length", "area": "area", "kappa": "kappa", "viscosity": "viscosity",
         "reynolds": "reynolds", "diameter": "diameter",
         "resistance": "resistance" if t["resistance"] is not None else "resistance_per_length",
         "density": "pressure" if pressure_given else "density",
         "speed_of_sound": "temperature" if temperature_given else "speed_of_sound",
         "omega_l": "omega_l" if t["omega_l"] is not None else "omega_l_tau"})


def _run_settings(v, system):
    run = v["run"]
    speeds = run["speed"].values if callable(run["speed"]) else [run["speed"]]
    for speed in (min(speeds), max(speeds)):  # inside the map
        _checked("run.speed", lambda speed=speed: system.compressor.pressure_rise(0.0, speed))
    options = {"output_rate": run["output_rate"], "max_step": run["max_step"]}
    if system.rotor is not None and callable(run["speed"]):
        raise ConfigError("run.speed", "with a [rotor] the speed is a state: give its value at "
                          "t = 0 (a number), and set drive_torque")
    if run["drive_torque"] is not None:
        if system.rotor is None:
            raise ConfigError("run.drive_torque", "the rig has no [rotor]")
        options["drive_torque"] = run["drive_torque"]
    for valve in ("bleed_opening", "ccv_opening"):
        if run[valve] is not None:
            if valve not in system.valve_inputs:
                raise ConfigError(f"run.{valve}", f"the rig has no [{VALVE_SECTIONS[valve]}], "
                                  f"got {_checks.shown(run[valve])}")
            options[valve] = run[valve]
    if run["initial_state"] is not None:
        if run["initial_state"].shape != (2,) or run["initial_state"][1] <= 0:
            raise ConfigError("run.initial_state", f"expected [m_c (kg/s), p_2 (Pa > 0)], got "
                              f"{_checks.shown(run['initial_state'].tolist())}")
        options["initial_state"] = run["initial_state"]
    if run["pressure_dependent"]:
        options["pressure_dependent"] = True
    switched = run["switched_cutoff"]
    if switched is not None:
        options["switched_cutoff"] = _checked("run.switched_cutoff",
                                              lambda: SwitchedCutoff(**switched),
                                              _same(*switched))
    if (run["pressure_dependent"] or switched is not None) and system.pipeline is None:
        raise ConfigError("run.pressure_dependent" if run["pressure_dependent"] else
                          "run.switched_cutoff", "needs a [line] section")
    if "controller" in v:
        options["controller"] = _controller(v["controller"], system, run)
    return RunSettings(run["t_final"], run["speed"], run["throttle_opening"], options)


def _controller(c, system, run):
    valve = c["actuator"]
    if valve not in system.valve_inputs:
        raise ConfigError("controller.actuator", f"{valve!r}: the rig has no "
                          f"[{VALVE_SECTIONS[valve]}]")
    if not system.actuator(valve).is_dynamic:
        raise ConfigError("controller.actuator", f"{valve!r} needs [actuators.{valve}] with "
                          "time_constant > 0 to be driven by feedback")
    inputs = c.get("inputs") or ([c["measurement"]] if c.get("measurement") else [])
    if "m_b" in inputs and system.bleed_valve is None:
        raise ConfigError("controller.measurement" if c.get("measurement") else
                          "controller.inputs", "m_b needs a [bleed_valve]")
    options = {"start_time": c["start_time"], "anti_windup": c["anti_windup"],
               "computation_delay": c["computation_delay"], "dt": c["sample_time"]}
    kind = c["type"]
    if kind == "anti_surge" or "scl_deviation" in inputs:
        options["control_line"] = _control_line(c, system)
    keys = _same("gain", "kp", "ki", "zero", "pole", "bias", "start_time", "anti_windup",
                 "setpoint", "margin", "A", "B", "C", "D", "computation_delay")
    keys["dt"] = keys["system.dt"] = "sample_time"
    keys["system"] = "A"
    if kind == "anti_surge":
        line = options.pop("control_line")
        return _checked("controller", lambda: sc.anti_surge_controller(
            line, c["kp"], c["ki"], actuator=valve, **options), keys)
    setpoint = _setpoint(c["setpoint"], inputs, system, run)
    if kind == "state_space":
        return _checked("controller", lambda: sc.state_space_controller(
            c["A"], c["B"], c["C"], c["D"], inputs=inputs, actuator=valve, setpoint=setpoint,
            bias=c["bias"], **options), keys)
    build = {"proportional": lambda: sc.proportional(c["gain"], **common),
             "pi": lambda: sc.pi_controller(c["kp"], c["ki"], **common),
             "lead_lag": lambda: sc.lead_lag(c["gain"], c["zero"], c["pole"], **common)}[kind]
    common = {"measurement": c["measurement"], "actuator": valve,
              "setpoint": setpoint[c["measurement"]], "bias": c["bias"], **options}
    return _checked("controller", build, keys)


def _setpoint(given, inputs, system, run):
    """The set-point of every input: as given, or "equilibrium" (the measurement at the
    equilibrium of the run's speed and commands at t = 0; 0 for scl_deviation)."""
    if not isinstance(given, dict):
        given = {name: given for name in inputs}
    missing = [name for name in inputs if name not in given]
    if missing or set(given) - set(inputs):
        raise ConfigError("controller.setpoint", f"needs one value for each input {inputs}, "
                          f"got {_checks.shown(given)}")
    if "equilibrium" not in given.values():
        return given
    commands = {}
    for name, default in (("throttle_opening", None), ("bleed_opening", 0.0),
                          ("ccv_opening", 1.0)):
        value = default if run[name] is None else run[name]
        commands[name] = float(value(0.0)) if callable(value) else value
    try:
        speed = run["speed"](0.0) if callable(run["speed"]) else run["speed"]
        op = system.equilibrium(float(speed), commands["throttle_opening"],
                                **{k: commands[k] for k in system.valve_inputs[1:]})
    except (ParameterError, ConvergenceError) as exc:
        raise ConfigError("controller.setpoint", f'"equilibrium": {exc}') from exc
    at_op = sc.operating_values(op, inputs)
    return {name: at_op[name] if value == "equilibrium" else value
            for name, value in given.items()}


def _control_line(c, system):
    speeds = c["surge_line_speeds"]
    if speeds is None:
        speeds = system.compressor.speeds
    try:
        surge_line = system.surge_line(speeds)
    except (ParameterError, ConvergenceError) as exc:
        raise ConfigError("controller.surge_line_speeds", f"{_checks.shown(list(speeds))}: "
                          f"{exc}") from exc
    return _checked("controller", lambda: sc.SurgeControlLine(surge_line, c["margin"]),
                    _same("margin"))

