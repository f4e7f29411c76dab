"""Writing rig files: a system and its run as the file that loads back to the same objects.

Values are written in the parameters' own form (c_2, ρ_0, c_0, R and ω_l, not the
temperatures and pressures they may have been derived from), floats as their shortest exact
decimal, so that :func:`load_config` of the file gives objects equal field by field
(:func:`same_rig`); a controller is written in its state-space form.
"""

import dataclasses
import json
import math
from collections.abc import Mapping
from pathlib import Path

import control as ct
import numpy as np

from .. import _atomic
from ..components.characteristic import CompressorMap, SpeedLine
from ..components.friction import RIG_FRICTION_LAWS
from ..components.line import TransmissionLine
from ..components.piping import Volume
from ..components.rig_form import rig_keys
from ..components.valves import VALVE_LAWS
from ..errors import ParameterError
from ..model.system import OPTIONAL_VALVES, CompressionSystem
from ..signals import ABSENT_VALVE_COMMANDS
from ..simulation.pack import PiecewiseLinear
from ..surge_control import FeedbackController
from .load import RunSettings
from .schema import SCHEMA

__all__ = ["same_rig", "save_rig"]


def save_rig(path, system: CompressionSystem, run: RunSettings) -> Path:
    """Write ``system`` and ``run`` as a rig file at ``path`` (atomically) and return the path.

    Parameters
    ----------
    path : str or pathlib.Path
        Where to write (its folder is created if needed).
    system : CompressionSystem
        The rig.
    run : RunSettings
        The run (and in its options the controller).

    Raises
    ------
    ParameterError
        For what a rig file cannot express: a map whose speed lines were not fitted to
        points (or are not one Moore–Greitzer cubic), valves of other types, an input given
        as a plain function of time (use :func:`~compressor_control.piecewise_linear`).
    """
    if not isinstance(system, CompressionSystem):
        raise ParameterError("system", f"must be a CompressionSystem, got {system!r}")
    if not isinstance(run, RunSettings):
        raise ParameterError("run", f"must be RunSettings, got {run!r}")
    path = Path(path)
    sections = _sections(system, run)
    order = [s.name for s in SCHEMA]
    lines = ["# Rig file written by compressor_control.config.save_rig: SI units, speeds in "
             "rev/min.", ""]
    for name in sorted(sections, key=lambda n: order.index(n.split(".")[0])):
        tables = sections[name] if isinstance(sections[name], list) else [sections[name]]
        for table in tables:  # a chain: one [[name]] table per element
            lines.append(f"[[{name}]]" if isinstance(sections[name], list) else f"[{name}]")
            for key, value in table.items():
                lines.append(f"{key} = {_toml(value)}")
            lines.append("")
    with _atomic.file_set(path.parent) as staging:
        (staging / path.name).write_text("\n".join(lines), encoding="utf-8")
    return path


def _sections(system, run):
    gas = system.gas
    out = {"gas": {"gas_constant": gas.gas_constant, "gamma": gas.gamma},
           "ambient": {"pressure": system.p_ambient},
           "duct": {"length": system.duct_length, "area": system.duct_area},
           "plenum": {**({"volume": system.plenum_volume} if system.has_plenum else {}),
                      "sound_speed": system.sound_speed},
           "compressor": _compressor(system.compressor, system.impeller_diameter),
           "throttle": _valve("throttle", system.throttle, gas)}
    for name in OPTIONAL_VALVES:
        if getattr(system, name) is not None:
            out[name] = _valve(name, getattr(system, name), gas)
    if isinstance(system.pipeline, TransmissionLine):
        out["line"] = _line(system.pipeline)
    elif system.pipeline is not None:
        out["pipeline"] = [_element(e) for e in system.discharge]
    if system.suction:
        out["suction_line"] = [_element(e) for e in system.suction]
    if system.rotor is not None:
        out["rotor"] = rig_keys(system.rotor)
    for valve, actuator in system.actuators.items():
        out[f"actuators.{valve}"] = rig_keys(actuator)
    options = dict(run.options)
    controller = options.pop("controller", None)
    if controller is not None:
        out["controller"] = _controller(controller)
    r = {"t_final": run.t_final, "speed": _schedule("speed", run.speed, "speed"),
         "throttle_opening": _schedule("throttle_opening", run.throttle_opening)}
    for valve in ABSENT_VALVE_COMMANDS:
        if valve in options:
            r[valve] = _schedule(valve, options.pop(valve))
    start = options.pop("initial_state", None)
    if start is not None:
        if not isinstance(start, np.ndarray | list | tuple):
            raise ParameterError("run.initial_state", "an OperatingPoint has no form in a rig "
                                 "file: omit it (the equilibrium at t = 0 is the default)")
        r["initial_state"] = [float(v) for v in start]
    torque = options.pop("drive_torque", None)
    if torque is not None:
        if callable(torque) or np.ndim(torque) != 0:
            raise ParameterError("run.drive_torque", "a rig file holds a constant drive torque")
        r["drive_torque"] = float(torque)
    r["output_rate"] = options.pop("output_rate", 256.0)
    r["max_step"] = options.pop("max_step", 2e-3)
    r["pressure_dependent"] = bool(options.pop("pressure_dependent", False))
    switched = options.pop("switched_cutoff", None)
    if switched is not None:
        r["switched_cutoff"] = {"positive": switched.positive, "negative": switched.negative,
                                "hysteresis": switched.hysteresis}
    if options:
        raise ParameterError("run", f"options {sorted(options)} have no key in a rig file")
    out["run"] = r
    return out


def _compressor(cmap: CompressorMap, impeller_diameter):
    lines = cmap.lines
    extra = {} if impeller_diameter is None else {"impeller_diameter": impeller_diameter}
    if len(lines) == 1 and lines[0].cubic_stable:
        return {"type": "moore_greitzer", **_moore_greitzer(lines[0]), **extra}
    if any(line.cubic_stable or len(line.points) == 0 for line in lines):
        raise ParameterError("system", "its compressor map has speed lines not fitted to "
                             "points: a rig file holds points or one Moore–Greitzer cubic")
    degrees = {len(line.stable) - 1 for line in lines}
    if len(degrees) != 1:
        raise ParameterError("system", f"its speed lines have polynomials of degrees "
                             f"{sorted(degrees)}: a rig file holds one degree")
    points = [[line.speed, float(m), float(dp)] for line in lines for m, dp in line.points]
    out = {"type": "points", "points": points,
           "shutoff_pressure": [[line.speed, line.shutoff_pressure] for line in lines],
           "degree": degrees.pop()}
    default = SpeedLine.fit  # the k_r it gives unless told: the cubic's curvature at zero flow
    reverse = [[line.speed, line.reverse_coefficient] for line in lines
               if line.reverse_coefficient != default(
                   line.speed, line.points[:, 0], line.points[:, 1],
                   shutoff_pressure=line.shutoff_pressure,
                   degree=len(line.stable) - 1).reverse_coefficient]
    if reverse:
        out["reverse_coefficient"] = reverse
    out["extrapolate"] = cmap.extrapolate
    return {**out, **extra}


def _moore_greitzer(line):
    """(speed, shutoff_pressure, semi_height, semi_width) that rebuild ``line`` exactly: H and
    W from the peak, nudged by an ulp or two where the division rounded."""
    w0, h0 = line.peak_flow / 2.0, (line.peak_pressure - line.shutoff_pressure) / 2.0
    for h in _neighbours(h0):
        for w in _neighbours(w0):
            again = SpeedLine.moore_greitzer(line.speed, shutoff_pressure=line.shutoff_pressure,
                                             semi_height=h, semi_width=w)
            if np.array_equal(again.stable, line.stable) and again.peak_pressure == \
                    line.peak_pressure:
                return {"speed": line.speed, "shutoff_pressure": line.shutoff_pressure,
                        "semi_height": h, "semi_width": w}
    raise ParameterError("system", "its Moore–Greitzer line cannot be written exactly")


def _neighbours(x, reach=4):
    out, up, down = [x], x, x
    for _ in range(reach):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        out += [up, down]
    return out


def _valve(name, valve, gas):
    """A valve's section, from its law's own rig-file form."""
    if type(valve) not in VALVE_LAWS:
        raise ParameterError(name, f"a rig file holds the valve laws "
                             f"{[law.__name__ for law in VALVE_LAWS]}, not "
                             f"{type(valve).__name__}")
    if getattr(valve, "gas", gas) != gas:
        raise ParameterError(name, "its gas differs from the system's: a rig file has one "
                             "[gas]")
    return {"type": valve.rig_form.kind, **rig_keys(valve)}


def _line(line):
    return {"length": line.length, "area": line.area, "density": line.density,
            "speed_of_sound": line.speed_of_sound, "resistance": line.resistance,
            "kappa": line.kappa, "omega_l": line.omega_l, **_friction(line.friction)}


def _element(element):
    """A chain element's [[pipeline]] table."""
    if isinstance(element, Volume):
        return {"type": "volume", "volume": element.volume, "sound_speed": element.sound_speed}
    return {"type": "line", **_line(element)}


def _friction(law):
    """The [line] keys of a friction law (none for steady friction)."""
    if law is None:
        return {}
    if type(law) not in RIG_FRICTION_LAWS:
        raise ParameterError("friction", f"a rig file's line takes the friction laws "
                             f"{[k.__name__ for k in RIG_FRICTION_LAWS]}, not "
                             f"{type(law).__name__}")
    return {"friction": law.rig_form.kind, **rig_keys(law)}


def _controller(controller):
    described = getattr(controller, "rig_file", None)
    if described is not None:  # read from a rig file: its description, as given
        return {key: _plain(value) for key, value in described.items() if value is not None}
    if not isinstance(controller, FeedbackController):
        raise ParameterError("controller", f"a {type(controller).__name__} built in Python "
                             "has no rig-file form (one read from a rig file is written back "
                             "as it was given)")
    K = controller.system
    out = {"type": "state_space", "actuator": controller.actuator,
           "inputs": list(K.input_labels), "A": _rows(K.A), "B": _rows(K.B), "C": _rows(K.C),
           "D": _rows(K.D), "setpoint": dict(controller.setpoint), "bias": controller.bias,
           "start_time": controller.start_time, "anti_windup": controller.anti_windup}
    if controller.sample_time > 0.0:  # the matrices are the discrete ones
        out["sample_time"] = controller.sample_time
        out["computation_delay"] = controller.computation_delay
        out["antialias"] = controller.antialias
        out |= {name: dict(getattr(controller, name)) for name in ("quantization",
                                                                   "sensor_noise")
                if getattr(controller, name)}
        out["seed"] = controller.seed
    if controller.control_line is not None:
        out["margin"] = controller.control_line.margin
        out["surge_line_speeds"] = [float(s) for s in controller.control_line.surge_line.speed]
    return out


def _plain(value):
    """A read value as TOML writes it: inline tables without their unset keys, arrays as
    lists."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items() if v is not None}
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _rows(matrix):
    matrix = np.asarray(matrix, dtype=float)
    return [[float(v) for v in row] for row in matrix] if matrix.shape[0] else []


def _schedule(name, value, quantity="opening"):
    if isinstance(value, PiecewiseLinear):
        return {"time": value.times.tolist(), quantity: value.values.tolist()}
    if callable(value):
        raise ParameterError(f"run.{name}", "a function of time has no form in a rig file: "
                             "give a number or a piecewise_linear schedule")
    return float(value)


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float | np.floating | np.integer):
        value = float(value) if not isinstance(value, int) else value
        if isinstance(value, float) and math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_toml(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        if value and all(isinstance(v, list) for v in value):
            return "[\n" + "".join(f"    {_toml(v)},\n" for v in value) + "]"
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")  # pragma: no cover - values above only


def _key(name) -> str:
    return name if name.replace("_", "").isalnum() else json.dumps(name)


# -- comparison ----------------------------------------------------------------------------

def same_rig(a, b) -> bool:
    """True when ``a`` and ``b`` (systems, run settings, controllers, ...) are equal field by
    field, arrays element by element exactly: what a round trip through a file keeps.

    Parameters
    ----------
    a, b : object
        What to compare.
    """
    if isinstance(a, ct.StateSpace) and isinstance(b, ct.StateSpace):
        return all(np.array_equal(np.asarray(getattr(a, m)), np.asarray(getattr(b, m)))
                   for m in "ABCD") and a.input_labels == b.input_labels and \
            a.output_labels == b.output_labels
    if hasattr(a, "rig_file") or hasattr(b, "rig_file"):  # computed controllers: their files
        return type(a) is type(b) and same_rig(getattr(a, "rig_file", None),
                                               getattr(b, "rig_file", None))
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return type(a) is type(b) and all(
            same_rig(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, Mapping):
        return isinstance(b, Mapping) and set(a) == set(b) and all(
            same_rig(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(np.asarray(a), np.asarray(b))
    if isinstance(a, tuple | list):
        return isinstance(b, tuple | list) and len(a) == len(b) and all(
            same_rig(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, PiecewiseLinear):
        return isinstance(b, PiecewiseLinear) and np.array_equal(a.times, b.times) and \
            np.array_equal(a.values, b.values)
    return type(a) is type(b) and a == b
