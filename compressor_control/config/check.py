"""What ``compressor-control check RIG.toml`` prints: the derived quantities a user checks
before running a rig file."""

import itertools
import math
import warnings

import control as ct
import numpy as np

from .. import surge_control as sc
from ..errors import ApproximationWarning, ConvergenceError, ParameterError
from ..signals import ABSENT_VALVE_COMMANDS
from ..simulation.pack import PiecewiseLinear

__all__ = ["check_report"]


def check_report(system, run) -> list[str]:
    """Lines describing ``system`` and ``run``: the rig's parts, its time scales, the surge
    line at the run's starting speed, and the operating points at the start and the end of
    the run's commands, each placed against the surge line at its speed.

    Parameters
    ----------
    system : CompressionSystem
        The rig, as :func:`load_config` read it.
    run : RunSettings
        Its run settings.
    """
    speed = _command(run.speed, 0)  # the run's speed at its start
    model = ("Greitzer + line" if system.single_line else "duct + piping to the throttle "
             "(no plenum)" if not system.has_plenum else "Greitzer + piping chains"
             if system.discharge or system.suction else "Greitzer")
    lines = [f"rig: {model} model"
             f"{' with a free spool' if system.rotor is not None else ''}; "
             f"valve inputs {list(system.valve_inputs)}"
             + (f"; actuators on {sorted(system.actuators)}" if system.actuators else "")]
    if system.has_plenum:
        w_h = system.helmholtz_frequency
        text = f"Helmholtz frequency ω_H = {w_h:.4g} rad/s ({w_h / (2 * math.pi):.4g} Hz)"
        if system.impeller_diameter is not None:
            text += f"; Greitzer B = {system.greitzer_b(speed):.4g} at {speed:g} rev/min"
    else:
        text = "no plenum: the discharge line ends in the throttle (no ω_H, no Greitzer B)"
    lines.append(text)
    for name, line in system.piping_nodes[0]:
        lines.append(f"{name}: τ = {1e3 * line.tau:.4g} ms, Z0 = {line.Z0:.5g} Pa·s/m³, "
                     f"R/Z0 = {line.resistance / line.Z0:.3g}, quarter-wave "
                     f"{1 / (4 * line.tau):.4g} Hz")
        lines.append(f"{name} filters: ω_n = {line.omega_n:.4g}, ω_d = {line.omega_d:.4g}, "
                     f"ω_l = {line.omega_l:.4g} rad/s (ω_l τ = {line.omega_l * line.tau:.3g})")
    for point in system.piping_nodes[1]:
        if point.volume is not None:
            lines.append(f"{point.volume}: volume, c²/V = {point.capacitance:.5g} Pa/kg")
    try:
        surge = system.surge_line([speed])
        m_surge = float(surge.m_dot[0])
        lines.append(f"surge line at {speed:g} rev/min: throttle opening "
                     f"{surge.throttle_opening[0]:.4g}, ṁ_c = {m_surge:.4g} kg/s, Δp_c = "
                     f"{surge.pressure_rise[0] / 1e3:.4g} kPa, {surge.frequency[0]:.4g} rad/s")
    except ConvergenceError as exc:
        m_surge = None
        lines.append(f"surge line at {speed:g} rev/min: not found ({exc})")
    surge_flows = {speed: m_surge}
    for when, pick in (("start", 0), ("end", -1)):
        lines.append(_operating_point(system, run, when, pick, surge_flows))
    if system.rotor is not None:
        op = system.equilibrium(speed, _command(run.throttle_opening, 0))
        torque = run.options.get("drive_torque", op.drive_torque)
        lines.append(f"rotor: J = {system.rotor.inertia:g} kg·m², drive torque {torque:.4g} N·m "
                     f"({'given' if 'drive_torque' in run.options else 'holds the start'}; "
                     f"{op.drive_torque:.4g} N·m holds {speed:g} rev/min at the start), "
                     f"shaft power there {op.drive_torque * speed * math.pi / 30.0 / 1e3:.4g} kW")
    controller = run.options.get("controller")
    if controller is not None and controller.actuator in system.actuators:
        lines += _rate_lines(system.actuator(controller.actuator), controller.actuator)
    if isinstance(controller, sc.SampledController):
        lines += _computed_lines(system, run, controller, speed)
    elif controller is not None:
        K = controller.system
        lines.append(f"controller: {list(K.input_labels)} → {controller.actuator}, "
                     f"{K.nstates} state(s), set-point {dict(controller.setpoint)}, bias "
                     f"{controller.bias:g}, from t = {controller.start_time:g} s"
                     + (f", control line {100 * controller.control_line.margin:g} % from the "
                        "surge line" if controller.control_line is not None else "")
                     + (f", sampled every {1e3 * controller.sample_time:g} ms with "
                        f"{1e3 * controller.computation_delay:g} ms of computation delay"
                        if controller.sample_time else ""))
        lines += _loop_lines(system, run, controller, speed)
    return lines


def _rate_lines(actuator, name):
    """Where the driven valve's rate limits take hold: a command that far from the position
    moves it at the limit (rate x lag), which no linear loop analysis sees."""
    limits = [(what, rate) for what, rate in (("opening", actuator.opening_rate),
                                                ("closing", actuator.closing_rate))
              if math.isfinite(rate)]
    if not limits:
        return []
    side = {"opening": "above", "closing": "below"}
    reach = ", ".join(f"{what} at {rate:g}/s once the command is "
                      f"{rate * actuator.time_constant:.3g} {side[what]} the position"
                      for what, rate in limits)
    return [f"the controlled valve {name} is rate limited ({reach}): a linear loop analysis "
            "holds for smaller excursions only; beyond them a fast loop may end in a limit "
            "cycle"]


def _computed_lines(system, run, controller, speed):
    """A controller computed at its samples: what it is, and its loop where it has one
    before the run."""
    T, est = controller.sample_time, getattr(controller, "estimator", None)
    head = (f"controller: {type(controller).__name__} → {controller.actuator}, sampled every "
            f"{1e3 * T:g} ms, from t = {controller.start_time:g} s")
    if isinstance(controller, sc.MPCController):
        return [f"{head}; MPC of {controller.measurement} (horizon {controller.horizon}, "
                f"command in {list(controller.bounds)}) on a Kalman estimate",
                "controller loop: not analysed before the run (a constrained QP each sample; "
                "without active bounds its move is the LQR's of its weights)"]
    if isinstance(est, sc.MassFlowObserver):
        (name, gain), = controller.gain.items()
        lines = [f"{head}; P on the mass-flow observer's {name}_hat, gain {gain:g}, bias "
                 f"{controller.bias:g}; the observer passes the circle criterion (its error's "
                 f"slowest mode {est.slowest:.3g}/s at the design point)"]
        measured = sc.proportional(gain, measurement=name, actuator=controller.actuator,
                                   setpoint=est.operating_values[name], bias=controller.bias,
                                   dt=T)
        return lines + [line.replace("controller loop", "controller loop (as the law on a "
                                     f"measured {name})") for line in
                        _loop_lines(system, run, measured, speed)]
    M = est.model
    b = np.asarray(M.B)[:, [M.input_labels.index(controller.actuator)]]
    rows = [M.output_labels.index(k) for k in est.measurements]
    K = np.asarray(controller.gain, dtype=float)[None, :]
    radius = max(np.abs(np.linalg.eigvals(np.asarray(M.A) + b @ K)).max(),
                 np.abs(np.linalg.eigvals(np.asarray(M.A) - est.gain @ np.asarray(M.C)[rows]))
                 .max())
    return [f"{head}; state feedback on a Kalman estimate from {list(est.measurements)}",
            f"controller loop at its design point (the Padé model, law and estimator "
            f"separate): {'stable' if radius < 1 else 'UNSTABLE'}, max |z| = {radius:.6g}"]


def _loop_lines(system, run, controller, speed):
    """The controller's loop at the run's first and last throttle commands, and where the
    plant's static gain changes sign along the throttle path (integral action whose stable
    sign flips there winds up: said before the run)."""
    K = controller.system
    measurement, actuator = K.input_labels[0], controller.actuator
    if K.ninputs != 1 or measurement not in system.outputs:
        return [f"controller loop: not analysed ({list(K.input_labels)} is not one plant "
                "output; scl_deviation is a distance to the control line)"]
    path = _command_path(run.throttle_opening)
    lines, gains = [], []
    for throttle in path:
        try:
            op = system.equilibrium(speed, throttle, **{actuator: controller.bias})
            G = sc.plant(system, op, actuator=actuator, measurement=measurement)
            gains.append((throttle, float(np.real(ct.dcgain(G)))))
            if throttle in (path[0], path[-1]):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ApproximationWarning)
                    verdict = sc.analyse_loop(system, op, controller).stable
                lines.append(f"controller loop at throttle {throttle:.4g} ({actuator} "
                             f"{controller.bias:g}): {'stable' if verdict else 'UNSTABLE'}")
        except (ParameterError, ConvergenceError) as exc:
            lines.append(f"controller loop at throttle {throttle:.4g}: not analysed ({exc})")
    flips = [(a, b) for (a, ga), (b, gb) in itertools.pairwise(gains)
             if ga * gb < 0]
    integrating = _integrates(K)
    for a, b in flips:
        lines.append(f"the static gain from {actuator} to {measurement} changes sign between "
                     f"throttle {a:.4g} and {b:.4g}"
                     + ("; the controller integrates: the sign of integral action that is "
                        "stable flips there, and it winds up on the other side"
                        if integrating else ""))
    return lines


def _command_path(value, points=9):
    """Throttle openings along the run's command, from its first to its last value."""
    start, end = _command(value, 0), _command(value, -1)
    if isinstance(value, PiecewiseLinear):
        values = np.asarray(value.values, dtype=float)
        fine = np.linspace(0.0, 1.0, points)
        return list(np.interp(fine * (values.size - 1), np.arange(values.size), values))
    return [start] if start == end else list(np.linspace(start, end, points))


def _integrates(K):
    """Whether the controller has integral action (a pole at s = 0, or at z = 1)."""
    poles = np.linalg.eigvals(np.asarray(K.A)) if K.nstates else np.zeros(0)
    target = 1.0 if K.isdtime(strict=True) else 0.0
    return bool(np.any(np.abs(poles - target) < 1e-9))


def _command(value, pick):
    if isinstance(value, PiecewiseLinear):
        return float(value.values[pick])
    return float(value(0.0)) if callable(value) else float(value)


def _operating_point(system, run, when, pick, surge_flows):
    commands = {"throttle_opening": _command(run.throttle_opening, pick)}
    for name, default in ABSENT_VALVE_COMMANDS.items():
        if name in system.valve_inputs:
            commands[name] = _command(run.options.get(name, default), pick)
    given = ", ".join(f"{k} {v:g}" for k, v in commands.items())
    try:
        op = system.equilibrium(_command(run.speed, pick), commands.pop("throttle_opening"),
                                **commands)
    except (ParameterError, ConvergenceError) as exc:
        return f"operating point at the {when} ({given}): none ({exc})"
    text = (f"operating point at the {when} ({given}): ṁ_c = {op.m_dot:.4g} kg/s, p_c = "
            f"{op.p_c / 1e3:.5g} kPa, p_2 = {op.p_2 / 1e3:.5g} kPa")
    if op.speed not in surge_flows:  # a speed schedule ends elsewhere
        try:
            surge_flows[op.speed] = float(system.surge_line([op.speed]).m_dot[0])
        except ConvergenceError:
            surge_flows[op.speed] = None
    m_surge = surge_flows[op.speed]
    if m_surge is not None:
        side = op.m_dot / m_surge - 1.0
        text += (f"; {100 * abs(side):.3g} % "
                 f"{'right of' if side >= 0 else 'BEYOND'} the surge line at {op.speed:g} "
                 "rev/min")
    return text
