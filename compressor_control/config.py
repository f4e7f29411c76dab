"""TOML rig files for ``compressor-control simulate``.

Every error names the offending key (``section.key``) and what was expected.
A complete file for the paper's rig is ``examples/van_helvoirt_2007.toml``::

    [gas]        gas_constant = 287.05, gamma = 1.4           (optional)
    [ambient]    pressure = 101325.0                           (Pa)
    [duct]       length = 10.6, area = 0.0255                  (m, m²)
    [plenum]     volume = 7.62, temperature = 302.6            (m³, K: sets c_2)
    [compressor] points = [[speed, m_dot, dp], ...]            (rev/min, kg/s, Pa)
                 shutoff_pressure = 45000.0  or  [[speed, dp], ...]
                 degree = 3, extrapolate = false
    [throttle]   type = "iec", kv, x_t, temperature, characteristic, rangeability
                 type = "square_root", gain
    [line]       length, area, pressure, temperature, resistance_per_length
                 (or resistance), kappa = 1.25, omega_l_tau = 2.0 (or "inf")   (optional)
    [run]        t_final, speed, throttle_opening (number or {time = [...], opening = [...]},
                 piecewise linear), output_rate = 256.0, max_step = 2e-3,
                 pressure_dependent = false, switched_cutoff = {positive, negative, hysteresis}
"""

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from .components.characteristic import CompressorMap
from .components.gas import Gas
from .components.line import SwitchedCutoff, TransmissionLine
from .components.valves import IECValve, SquareRootThrottle
from .errors import ConfigError, ParameterError
from .model.system import CompressionSystem
from .simulation.pack import piecewise_linear

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["ConfigError", "RunSettings", "load_config"]

SECTIONS = {
    "gas": {"gas_constant", "gamma"},
    "ambient": {"pressure"},
    "duct": {"length", "area"},
    "plenum": {"volume", "temperature"},
    "compressor": {"points", "shutoff_pressure", "degree", "extrapolate"},
    "throttle": {"type", "kv", "x_t", "temperature", "characteristic", "rangeability", "gain"},
    "line": {"length", "area", "pressure", "temperature", "resistance_per_length", "resistance",
             "kappa", "omega_l_tau"},
    "run": {"t_final", "speed", "throttle_opening", "output_rate", "max_step",
            "pressure_dependent", "switched_cutoff"},
}
REQUIRED = ("ambient", "duct", "plenum", "compressor", "throttle", "run")
#: The keys of each throttle type (``type`` included).
THROTTLE_KEYS = {"iec": {"type", "kv", "x_t", "temperature", "characteristic", "rangeability"},
                 "square_root": {"type", "gain"}}
#: The keys of the run's inline tables.
INLINE_KEYS = {"throttle_opening": {"time", "opening"},
               "switched_cutoff": {"positive", "negative", "hysteresis"}}


@dataclass(frozen=True)
class RunSettings:
    """The ``[run]`` section, ready for :meth:`CompressionSystem.simulate`."""

    t_final: float
    speed: float
    throttle_opening: object
    options: Mapping

    def __post_init__(self):
        object.__setattr__(self, "options", MappingProxyType(dict(self.options)))


def load_config(path) -> tuple[CompressionSystem, RunSettings]:
    """Read a rig file: the :class:`CompressionSystem` and its run settings.

    Raises
    ------
    ConfigError
        Naming the key, for a missing, unknown or invalid entry, or a file
        that is not valid TOML.
    FileNotFoundError
        If ``path`` does not exist.
    """
    path = Path(path)
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(str(path), f"is not UTF-8 text (byte {raw[exc.start]:#04x} at "
                                     f"position {exc.start})") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), f"is not valid TOML: {exc}") from exc
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise ConfigError(unknown[0], f"unknown section; expected one of {sorted(SECTIONS)}")
    for name in REQUIRED:
        if not isinstance(data.get(name), dict):
            raise ConfigError(name, "missing section")
    for name, table in data.items():
        if not isinstance(table, dict):
            raise ConfigError(name, "must be a table")
        extra = sorted(set(table) - SECTIONS[name])
        if extra:
            raise ConfigError(f"{name}.{extra[0]}", f"unknown key; expected one of "
                              f"{sorted(SECTIONS[name])}")
    return _build(data)


def _number(data, section, key, default=None, *, positive=True):
    value = data.get(section, {}).get(key, default)
    name = f"{section}.{key}"
    if value is None:
        raise ConfigError(name, "missing (a number expected)")
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(name, f"expected a finite number, got {value!r}")
    if positive and value <= 0:
        raise ConfigError(name, f"expected a number > 0, got {value!r}")
    return float(value)


def _checked(name, build, keys=()):
    """Call ``build``; re-raise a ParameterError under the config key it concerns: ``name``
    (a section, or a key) or, for an argument of the object built that is one of ``keys``
    (a mapping from argument names to keys of the section), that key."""
    try:
        return build()
    except ConfigError:
        raise
    except ParameterError as exc:
        keys = dict(keys)
        if exc.name in keys:
            raise ConfigError(f"{name}.{keys[exc.name]}", exc.message) from exc
        raise ConfigError(name, str(exc)) from exc


def _same(*names):
    """Arguments named as their keys."""
    return {name: name for name in names}


def _build(data):
    gas = _checked("gas", lambda: Gas(
        gas_constant=_number(data, "gas", "gas_constant", 287.05),
        gamma=_number(data, "gas", "gamma", 1.4)), _same("gas_constant", "gamma"))
    p1 = _number(data, "ambient", "pressure")
    t2 = _number(data, "plenum", "temperature")
    system = _checked("rig", lambda: CompressionSystem(
        duct_length=_number(data, "duct", "length"), duct_area=_number(data, "duct", "area"),
        plenum_volume=_number(data, "plenum", "volume"), sound_speed=gas.speed_of_sound(t2),
        p_ambient=p1, compressor=_compressor(data["compressor"]),
        throttle=_throttle(data["throttle"], gas), pipeline=_line(data.get("line"), gas),
        gas=gas))
    return system, _run_settings(data, system)


def _compressor(table):
    try:
        points = np.asarray(table["points"], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError("compressor.points", "expected a list of [speed, m_dot, "
                          "pressure_rise] rows of numbers") from exc
    shutoff = table.get("shutoff_pressure")
    if isinstance(shutoff, list):
        try:
            shutoff = {float(s): float(v) for s, v in shutoff}
        except (TypeError, ValueError) as exc:
            raise ConfigError("compressor.shutoff_pressure", "expected a number or a list of "
                              "[speed, pressure] pairs") from exc
    elif shutoff is None or isinstance(shutoff, bool) or not isinstance(shutoff, int | float):
        raise ConfigError("compressor.shutoff_pressure", "expected a number (Pa) or a list of "
                          "[speed, pressure] pairs")
    degree = table.get("degree", 3)
    if isinstance(degree, bool) or not isinstance(degree, int):
        raise ConfigError("compressor.degree", f"expected an integer, got {degree!r}")
    extrapolate = table.get("extrapolate", False)
    if not isinstance(extrapolate, bool):
        raise ConfigError("compressor.extrapolate", f"expected true or false, got "
                          f"{extrapolate!r}")
    return _checked("compressor", lambda: CompressorMap.from_points(
        points, shutoff_pressure=shutoff, degree=degree, extrapolate=extrapolate),
        _same("points", "shutoff_pressure", "degree"))


def _throttle(table, gas):
    kind = table.get("type")
    if not isinstance(kind, str) or kind not in THROTTLE_KEYS:
        raise ConfigError("throttle.type", f'expected "iec" or "square_root", got {kind!r}')
    extra = sorted(set(table) - THROTTLE_KEYS[kind])
    if extra:
        raise ConfigError(f"throttle.{extra[0]}", f"not a key of a {kind!r} throttle; expected "
                          f"one of {sorted(THROTTLE_KEYS[kind])}")
    d = {"throttle": table}
    if kind == "square_root":
        return _checked("throttle", lambda: SquareRootThrottle(
            gain=_number(d, "throttle", "gain")), _same("gain"))
    return _checked("throttle", lambda: IECValve(
        kv=_number(d, "throttle", "kv"), x_t=_number(d, "throttle", "x_t", 0.7),
        temperature=_number(d, "throttle", "temperature", 293.15),
        characteristic=table.get("characteristic", "linear"),
        rangeability=_number(d, "throttle", "rangeability", 50.0), gas=gas),
        _same("kv", "x_t", "temperature", "characteristic", "rangeability"))


def _line(table, gas):
    if table is None:
        return None
    d = {"line": table}
    omega_l_tau = table.get("omega_l_tau", 2.0)
    if omega_l_tau == "inf":
        omega_l_tau = math.inf
    elif (isinstance(omega_l_tau, bool) or not isinstance(omega_l_tau, int | float)
          or not 0 < omega_l_tau < math.inf):
        raise ConfigError("line.omega_l_tau", f'expected a number > 0 or "inf", got '
                          f"{omega_l_tau!r}")
    if ("resistance" in table) == ("resistance_per_length" in table):
        raise ConfigError("line.resistance", "give exactly one of resistance (Pa·s/m³, total) "
                          "and resistance_per_length (Table 2's R', kg/(m³ s))")
    length, area = _number(d, "line", "length"), _number(d, "line", "area")
    p, t = _number(d, "line", "pressure"), _number(d, "line", "temperature")
    key = "resistance" if "resistance" in table else "resistance_per_length"
    given = _number(d, "line", key, positive=False)
    if given < 0:
        raise ConfigError(f"line.{key}", f"expected a number >= 0, got {given!r}")
    resistance = given if key == "resistance" else given * length / area
    c0 = gas.speed_of_sound(t)
    return _checked("line", lambda: TransmissionLine(
        length=length, area=area, density=gas.density(p, t), speed_of_sound=c0,
        resistance=resistance, kappa=_number(d, "line", "kappa", 1.25),
        omega_l=omega_l_tau * c0 / length),
        {"length": "length", "area": "area", "kappa": "kappa", "resistance": key,
         "density": "pressure", "speed_of_sound": "temperature", "omega_l": "omega_l_tau"})


def _inline_keys(key, table):
    extra = sorted(set(table) - INLINE_KEYS[key])
    if extra:
        raise ConfigError(f"run.{key}.{extra[0]}", f"unknown key; expected one of "
                          f"{sorted(INLINE_KEYS[key])}")


def _run_settings(data, system):
    run = data["run"]
    t_final = _number(data, "run", "t_final")
    speed = _number(data, "run", "speed")
    _checked("run.speed", lambda: system.compressor.pressure_rise(0.0, speed))  # inside the map
    opening = run.get("throttle_opening")
    if isinstance(opening, dict):
        _inline_keys("throttle_opening", opening)
        try:
            times = np.asarray(opening["time"], dtype=float)
            values = np.asarray(opening["opening"], dtype=float)
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError("run.throttle_opening", "expected {time = [...], opening = [...]}"
                              " of numbers") from exc
        if times.shape != values.shape or times.ndim != 1 or np.any(np.diff(times) <= 0):
            raise ConfigError("run.throttle_opening", "time and opening must be equal-length "
                              "lists with strictly increasing times")
        if np.any((values < 0) | (values > 1)):
            raise ConfigError("run.throttle_opening", "openings must lie in [0, 1]")
        opening = piecewise_linear(times, values)  # corners declared: tracked
    else:
        opening = _number(data, "run", "throttle_opening", positive=False)
        if not 0 <= opening <= 1:
            raise ConfigError("run.throttle_opening", f"must lie in [0, 1], got {opening!r}")
    options = {"output_rate": _number(data, "run", "output_rate", 256.0),
               "max_step": _number(data, "run", "max_step", 2e-3)}
    dependent = run.get("pressure_dependent", False)
    if not isinstance(dependent, bool):
        raise ConfigError("run.pressure_dependent", f"expected true or false, got {dependent!r}")
    if dependent:
        options["pressure_dependent"] = True
    switched = run.get("switched_cutoff")
    if switched is not None:
        if not isinstance(switched, dict):
            raise ConfigError("run.switched_cutoff", f"expected {{positive = ..., negative = "
                              f"..., hysteresis = ...}} (ω_l·τ values and kg/s), got "
                              f"{switched!r}")
        _inline_keys("switched_cutoff", switched)
        sw = {"run.switched_cutoff": switched}
        options["switched_cutoff"] = _checked("run.switched_cutoff", lambda: SwitchedCutoff(
            positive=_number(sw, "run.switched_cutoff", "positive"),
            negative=_number(sw, "run.switched_cutoff", "negative"),
            hysteresis=_number(sw, "run.switched_cutoff", "hysteresis", 0.05,
                               positive=False)), _same("positive", "negative", "hysteresis"))
    if (dependent or switched is not None) and system.pipeline is None:
        raise ConfigError("run.pressure_dependent" if dependent else "run.switched_cutoff",
                          "needs a [line] section")
    return RunSettings(t_final, speed, opening, options)
