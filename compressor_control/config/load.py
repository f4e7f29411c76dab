"""Reading rig files by the schema: checks of every key, then the objects they describe.

Every error is a :class:`~compressor_control.ConfigError` naming the key as written in the file
(``controller.kp``, ``actuators.bleed_opening.time_constant``) and the value given.
"""

import dataclasses
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from .. import _atomic, _checks
from ..components.actuators import Actuator
from ..components.characteristic import CompressorMap
from ..components.friction import RIG_FRICTION_LAWS
from ..components.gas import Gas
from ..components.line import SwitchedCutoff, TransmissionLine
from ..components.piping import Volume
from ..components.rig_form import from_rig_keys
from ..components.rotor import Rotor
from ..components.valves import VALVE_LAWS
from ..errors import ConfigError
from ..model.system import OPTIONAL_VALVES, CompressionSystem
from ..signals import ABSENT_VALVE_COMMANDS, VALVE_INPUTS
from .controllers import VALVE_SECTIONS, controller
from .schema import SCHEMA
from .values import checked, same, section_values

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["RunSettings", "load_config", "read_config"]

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
                values[sec.name].append(section_values(sec, sub, f"{sec.name}[{k}]"))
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
                values[sec.name][valve] = section_values(sec, sub, name)
        else:
            values[sec.name] = section_values(sec, table, sec.name)
    return values


# -- objects ---------------------------------------------------------------------------------

def _friction(t, name="line"):
    """A builder of the line's friction law (None: steady), its keys checked for the law."""
    laws = {law.rig_form.kind: law for law in RIG_FRICTION_LAWS}
    law = laws.get(t["friction"])  # None: steady
    taken = {key.name: key for key in law.rig_form.keys} if law else {}
    for key in dict.fromkeys(k.name for other in laws.values() for k in other.rig_form.keys):
        if key in taken and taken[key].required and t[key] is None:
            raise ConfigError(f"{name}.{key}", f"missing: friction = {t['friction']!r} needs it")
        if t[key] is not None and key not in taken:
            users = [kind for kind, other in laws.items()
                     if key in {k.name for k in other.rig_form.keys}]
            raise ConfigError(f"{name}.{key}", "only with friction = "
                              + " or ".join(repr(kind) for kind in users))
    if law is None:
        if t["resistance"] is None and t["resistance_per_length"] is None:
            raise ConfigError(f"{name}.resistance", "give resistance_per_length or resistance "
                              "(or a friction law)")
        return None
    return lambda: from_rig_keys(law, t)


def _system(v):
    gas = checked("gas", lambda: Gas(**(v.get("gas") or {})), same("gas_constant", "gamma"))
    plenum = v["plenum"]
    sound_speed = plenum["sound_speed"]
    if sound_speed is None:
        sound_speed = checked("plenum.temperature",
                               lambda: gas.speed_of_sound(plenum["temperature"]))
    actuators = v.get("actuators", {})
    for valve in actuators:
        if VALVE_SECTIONS[valve] not in v:
            raise ConfigError(f"actuators.{valve}", f"the rig has no [{VALVE_SECTIONS[valve]}]")
    parts = {"compressor": _compressor(v["compressor"]),
             "throttle": _valve("throttle", v["throttle"], gas),
             "pipeline": _piping(v, "pipeline", gas),
             "suction_line": _piping(v, "suction_line", gas),
             **{name: _valve(name, v[name], gas) if name in v else None
                for name in OPTIONAL_VALVES},
             "actuators": {valve: checked(f"actuators.{valve}",
                                           lambda a=a: from_rig_keys(Actuator, a), same(*a))
                           for valve, a in actuators.items()},
             "rotor": checked("rotor", lambda: from_rig_keys(Rotor, v["rotor"]),
                              same(*v["rotor"]))
             if "rotor" in v else None}
    return checked("rig", lambda: CompressionSystem(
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
        return checked("compressor", lambda: CompressorMap.moore_greitzer(
            speed=c["speed"], shutoff_pressure=c["shutoff_pressure"],
            semi_height=c["semi_height"], semi_width=c["semi_width"]),
            same("speed", "shutoff_pressure", "semi_height", "semi_width"))
    return checked("compressor", lambda: CompressorMap.from_points(
        c["points"], shutoff_pressure=c["shutoff_pressure"], degree=c["degree"],
        extrapolate=c["extrapolate"], reverse_coefficient=c["reverse_coefficient"]),
        same("points", "shutoff_pressure", "degree", "reverse_coefficient"))


def _valve(name, t, gas):
    """The valve law ``t["type"]`` names, from its own rig-file form (the file's gas where
    the law has one)."""
    law = next(law for law in VALVE_LAWS if law.rig_form.kind == t["type"])
    given = {"gas": gas} if "gas" in {f.name for f in dataclasses.fields(law)} else {}
    return checked(name, lambda: from_rig_keys(law, t, **given),
                   same(*(key.name for key in law.rig_form.keys)))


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
            sound_speed = checked(f"{where}.temperature",
                                   lambda t=t: gas.speed_of_sound(t["temperature"]))
        elements.append(checked(where, lambda t=t, c=sound_speed: Volume(t["volume"], c),
                                 {"volume": "volume", "sound_speed": "sound_speed"}))
    return elements


def _line(t, gas, name="line"):
    pressure_given = t["density"] is None
    temperature_given = t["speed_of_sound"] is None
    length, area = t["length"], t["area"]
    c0 = checked(f"{name}.temperature", lambda: gas.speed_of_sound(t["temperature"])) \
        if temperature_given else t["speed_of_sound"]
    density = checked(name, lambda: gas.density(t["pressure"], t["temperature"])) \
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
    return checked(name, lambda: TransmissionLine(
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
        checked("run.speed", lambda speed=speed: system.compressor.pressure_rise(0.0, speed))
    options = {"output_rate": run["output_rate"], "max_step": run["max_step"]}
    if system.rotor is not None and callable(run["speed"]):
        raise ConfigError("run.speed", "with a [rotor] the speed is a state: give its value at "
                          "t = 0 (a number), and set drive_torque")
    if run["drive_torque"] is not None:
        if system.rotor is None:
            raise ConfigError("run.drive_torque", "the rig has no [rotor]")
        options["drive_torque"] = run["drive_torque"]
    for valve in ABSENT_VALVE_COMMANDS:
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
        options["switched_cutoff"] = checked("run.switched_cutoff",
                                              lambda: SwitchedCutoff(**switched),
                                              same(*switched))
    if (run["pressure_dependent"] or switched is not None) and system.pipeline is None:
        raise ConfigError("run.pressure_dependent" if run["pressure_dependent"] else
                          "run.switched_cutoff", "needs a [line] section")
    if "controller" in v:
        options["controller"] = controller(v["controller"], system, run)
    return RunSettings(run["t_final"], run["speed"], run["throttle_opening"], options)
