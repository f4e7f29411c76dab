"""The ``[controller]`` section: the controller a rig file describes, built for its run."""

from .. import _checks
from .. import surge_control as sc
from ..errors import ConfigError, ConvergenceError, ParameterError
from ..model.system import VALVE_FIELDS
from ..signals import ABSENT_VALVE_COMMANDS
from .schema import CHAIN
from .values import checked, same

__all__: list[str] = []  # the loader's parts: compressor_control.config is the API

#: The estimator's keys of each type.
ESTIMATOR_KEYS = {"kalman": ("measurements", "process_noise", "sensor_noise"),
                  "mass_flow_observer": ("flow_noise", "line_noise", "p_c_noise",
                                         "p_2_rate_noise")}

#: The valve sections, by the input they add.
VALVE_SECTIONS = VALVE_FIELDS


def controller(c, system, run):
    """The controller of the ``[controller]`` values ``c`` for ``system`` and the ``[run]``
    values ``run``."""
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
    kind = c["type"]
    if kind in ("lqg", "mpc") or c.get("estimator") is not None:
        built = _computed(c, system, run)
        built.rig_file = dict(c)  # what save_rig writes back
        return built
    options = {"start_time": c["start_time"], "anti_windup": c["anti_windup"],
               "computation_delay": c["computation_delay"], "dt": c["sample_time"],
               **{name: c[name] for name in CHAIN}}
    if kind == "anti_surge" or "scl_deviation" in inputs:
        options["control_line"] = _control_line(c, system)
    keys = same("gain", "kp", "ki", "zero", "pole", "bias", "start_time", "anti_windup",
                "setpoint", "margin", "A", "B", "C", "D", "computation_delay", *CHAIN)
    keys["dt"] = keys["system.dt"] = "sample_time"
    keys["system"] = "A"
    if kind == "anti_surge":
        line = options.pop("control_line")
        return checked("controller", lambda: sc.anti_surge_controller(
            line, c["kp"], c["ki"], actuator=valve, **options), keys)
    setpoint = _setpoint(c["setpoint"], inputs, system, run)
    if kind == "state_space":
        return checked("controller", lambda: sc.state_space_controller(
            c["A"], c["B"], c["C"], c["D"], inputs=inputs, actuator=valve, setpoint=setpoint,
            bias=c["bias"], **options), keys)
    build = {"proportional": lambda: sc.proportional(c["gain"], **common),
             "pi": lambda: sc.pi_controller(c["kp"], c["ki"], **common),
             "lead_lag": lambda: sc.lead_lag(c["gain"], c["zero"], c["pole"], **common)}[kind]
    common = {"measurement": c["measurement"], "actuator": valve,
              "setpoint": setpoint[c["measurement"]], "bias": c["bias"], **options}
    return checked("controller", build, keys)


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
    at_op = sc.operating_values(_equilibrium(system, run, "controller.setpoint"), inputs)
    return {name: at_op[name] if value == "equilibrium" else value
            for name, value in given.items()}


def _equilibrium(system, run, key, throttle=None):
    """The equilibrium of the run's speed and valve commands at t = 0 (the throttle's, or
    ``throttle``); a failure is a ConfigError naming ``key``."""
    commands = {}
    for name, default in (("throttle_opening", None), *ABSENT_VALVE_COMMANDS.items()):
        value = default if run[name] is None else run[name]
        commands[name] = float(value(0.0)) if callable(value) else value
    if throttle is not None:
        commands["throttle_opening"] = throttle
    try:
        speed = run["speed"](0.0) if callable(run["speed"]) else run["speed"]
        return system.equilibrium(float(speed), commands["throttle_opening"],
                                  **{k: commands[k] for k in system.valve_inputs[1:]})
    except (ParameterError, ConvergenceError) as exc:
        value = "equilibrium" if key.endswith("setpoint") else throttle
        raise ConfigError(key, f"{_checks.shown(value)}: {exc}") from exc


def _computed(c, system, run):
    """A controller computed at its samples: a P law on an estimate, LQG or MPC, designed at
    the equilibrium of ``design_throttle``."""
    kind, valve, est = c["type"], c["actuator"], c["estimator"]
    what = "a P law on an estimate" if kind == "proportional" else kind
    if c["sample_time"] is None:
        raise ConfigError("controller.sample_time", f"missing: {what} runs at its samples")
    if est is None:
        raise ConfigError("controller.estimator", f"missing: {kind} needs its Kalman "
                          "estimator ({type = \"kalman\", measurements = [...], ...})")
    given = [k for keys in ESTIMATOR_KEYS.values() for k in keys
             if est[k] is not None and k not in ESTIMATOR_KEYS[est["type"]]]
    if given:
        raise ConfigError(f"controller.estimator.{given[0]}", f"not a key of a "
                          f"{est['type']!r} estimator")
    ignored = [k for k, default in (("computation_delay", 0.0), ("antialias", 0.0),
                                    ("quantization", None), ("sensor_noise", None),
                                    ("seed", 0)) if c.get(k, default) != default]
    if ignored:
        raise ConfigError(f"controller.{ignored[0]}", "not with an estimator: it reads the "
                          "simulation's signals at each sample and commands at once")
    if kind != "proportional" and est["type"] != "kalman":
        raise ConfigError("controller.estimator.type", f"{kind} takes a kalman estimator")
    op = _equilibrium(system, run, "controller.design_throttle", c["design_throttle"])
    dt = c["sample_time"]
    keys = {"dt": "sample_time", "actuator": "actuator", "weights": "weights",
            "valve_weight": "valve_weight", "measurement": "measurement",
            "setpoint": "setpoint", "start_time": "start_time", "bias": "bias",
            "gains": "measurement", **{k: f"controller.estimator.{k}"
                                       for keys in ESTIMATOR_KEYS.values() for k in keys},
            **{k: f"controller.mpc.{k}" for k in ("horizon", "bounds", "rate_limit",
                                                   "offset_noise")}}
    if est["type"] == "kalman":
        missing = [k for k in ESTIMATOR_KEYS["kalman"] if est[k] is None]
        if missing:
            raise ConfigError(f"controller.estimator.{missing[0]}", "missing: a kalman "
                              "estimator needs measurements, process_noise and sensor_noise")
        noise = {k: est[k] for k in ("process_noise", "sensor_noise")}
    if kind == "lqg":
        built = checked("controller", lambda: sc.lqg_controller(
            system, op, actuator=valve, measurements=est["measurements"], dt=dt,
            weights=c["weights"], valve_weight=c["valve_weight"], **noise), keys)
    elif kind == "mpc":
        built = checked("controller", lambda: _mpc(c, system, op, noise), keys)
    else:
        built = checked("controller", lambda: _on_estimate(c, system, op, est), keys)
    built.start_time = checked("controller", lambda: _checks.nonnegative(
        "start_time", c["start_time"]), keys)
    return built


def _mpc(c, system, op, noise):
    m = c["mpc"]
    setpoint = None if c["setpoint"] == "equilibrium" else c["setpoint"]
    if isinstance(setpoint, dict):
        raise ConfigError("controller.setpoint", "mpc takes one number or \"equilibrium\"")
    bounds = (0.0, 1.0) if m["bounds"] is None else tuple(float(b) for b in m["bounds"])
    return sc.mpc_controller(system, op, actuator=c["actuator"], measurement=c["measurement"],
                             dt=c["sample_time"], horizon=m["horizon"], bounds=bounds,
                             rate_limit=m["rate_limit"], offset_noise=m["offset_noise"],
                             setpoint=setpoint, weights={"output": m["output_weight"],
                                                         "input": m["input_weight"]}, **noise)


def _on_estimate(c, system, op, est):
    """P on the estimate of ``measurement``: an ObserverController."""
    name = c["measurement"]
    if est["type"] == "kalman":
        estimator = sc.kalman_estimator(system, op, measurements=est["measurements"],
                                        dt=c["sample_time"], process_noise=est["process_noise"],
                                        sensor_noise=est["sensor_noise"])
    else:
        options = {k: est[k] for k in ESTIMATOR_KEYS["mass_flow_observer"] if est[k]}
        estimator = sc.mass_flow_observer(system, op, dt=c["sample_time"], **options)
    if name not in estimator.estimates:
        raise ConfigError("controller.measurement", f"{name!r} is not estimated; the "
                          f"{est['type']} estimator gives {list(estimator.estimates)}")
    given = c["setpoint"]
    if isinstance(given, dict):
        given = given.get(name, "equilibrium")
    setpoint = {} if given == "equilibrium" else {name: given}
    return sc.ObserverController(estimator, {name: c["gain"]}, actuator=c["actuator"],
                                 bias=c["bias"], setpoint=setpoint)


def _control_line(c, system):
    speeds = c["surge_line_speeds"]
    if speeds is None:
        speeds = system.compressor.speeds
    try:
        surge_line = system.surge_line(speeds)
    except (ParameterError, ConvergenceError) as exc:
        raise ConfigError("controller.surge_line_speeds", f"{_checks.shown(list(speeds))}: "
                          f"{exc}") from exc
    return checked("controller", lambda: sc.SurgeControlLine(surge_line, c["margin"]),
                    same("margin"))
