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
from .errors import ParameterError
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


class ConfigError(ParameterError):
    """An invalid rig file; ``name`` is the dotted key."""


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
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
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


def _checked(name, build):
    """Call ``build``; re-raise a ParameterError under the config key ``name``."""
    try:
        return build()
    except ConfigError:
        raise
    except ParameterError as exc:
        raise ConfigError(name, str(exc)) from exc


def _build(data):
    gas = _checked("gas", lambda: Gas(
        gas_constant=_number(data, "gas", "gas_constant", 287.05),
        gamma=_number(data, "gas", "gamma", 1.4)))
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
    extrapolate = table.get("extrapolate", False)
    if not isinstance(extrapolate, bool):
        raise ConfigError("compressor.extrapolate", "expected true or false")
    return _checked("compressor", lambda: CompressorMap.from_points(
        points, shutoff_pressure=shutoff, degree=degree, extrapolate=extrapolate))


def _throttle(table, gas):
    kind = table.get("type")
    if kind == "square_root":
        return _checked("throttle", lambda: SquareRootThrottle(
            gain=_number({"throttle": table}, "throttle", "gain")))
    if kind == "iec":
        return _checked("throttle", lambda: IECValve(
            kv=_number({"throttle": table}, "throttle", "kv"),
            x_t=_number({"throttle": table}, "throttle", "x_t", 0.7),
            temperature=_number({"throttle": table}, "throttle", "temperature", 293.15),
            characteristic=table.get("characteristic", "linear"),
            rangeability=_number({"throttle": table}, "throttle", "rangeability", 50.0),
            gas=gas))
    raise ConfigError("throttle.type", f'expected "iec" or "square_root", got {kind!r}')


def _line(table, gas):
    if table is None:
        return None
    d = {"line": table}
    omega_l_tau = table.get("omega_l_tau", 2.0)
    if omega_l_tau == "inf":
        omega_l_tau = math.inf
    elif isinstance(omega_l_tau, bool) or not isinstance(omega_l_tau, int | float):
        raise ConfigError("line.omega_l_tau", f'expected a number > 0 or "inf", got '
                          f"{omega_l_tau!r}")
    if ("resistance" in table) == ("resistance_per_length" in table):
        raise ConfigError("line.resistance", "give exactly one of resistance (Pa·s/m³, total) "
                          "and resistance_per_length (Table 2's R', kg/(m³ s))")
    length, area = _number(d, "line", "length"), _number(d, "line", "area")
    p, t = _number(d, "line", "pressure"), _number(d, "line", "temperature")
    if "resistance" in table:
        resistance = _number(d, "line", "resistance", positive=False)
    else:
        resistance = _number(d, "line", "resistance_per_length", positive=False) * length / area
    c0 = gas.speed_of_sound(t)
    return _checked("line", lambda: TransmissionLine(
        length=length, area=area, density=gas.density(p, t), speed_of_sound=c0,
        resistance=resistance, kappa=_number(d, "line", "kappa", 1.25),
        omega_l=omega_l_tau * c0 / length))


def _run_settings(data, system):
    run = data["run"]
    t_final = _number(data, "run", "t_final")
    speed = _number(data, "run", "speed")
    _checked("run.speed", lambda: system.compressor.pressure_rise(0.0, speed))  # inside the map
    opening = run.get("throttle_opening")
    if isinstance(opening, dict):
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
        raise ConfigError("run.pressure_dependent", "expected true or false")
    if dependent:
        options["pressure_dependent"] = True
    switched = run.get("switched_cutoff")
    if switched is not None:
        if not isinstance(switched, dict) or set(switched) - {"positive", "negative",
                                                               "hysteresis"}:
            raise ConfigError("run.switched_cutoff", "expected {positive = ..., negative = ..., "
                              "hysteresis = ...} (ω_l·τ values and kg/s)")
        sw = {"switched_cutoff": switched}
        options["switched_cutoff"] = _checked("run.switched_cutoff", lambda: SwitchedCutoff(
            positive=_number(sw, "switched_cutoff", "positive"),
            negative=_number(sw, "switched_cutoff", "negative"),
            hysteresis=_number(sw, "switched_cutoff", "hysteresis", 0.05, positive=False)))
    if (dependent or switched is not None) and system.pipeline is None:
        raise ConfigError("run.pressure_dependent" if dependent else "run.switched_cutoff",
                          "needs a [line] section")
    return RunSettings(t_final, speed, opening, options)
