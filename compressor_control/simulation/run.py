"""What a run is asked, checked once: the description ``simulate`` hands to a solver.

:func:`~compressor_control.simulate` validates its arguments into one :class:`Run` (the
times, each input as a constant, a function of time or its samples read linearly, and the
options that apply to the solver chosen), and the solver (the compiled exact-delay kernel,
or the line by the method of characteristics) takes only that. What only a solver knows (its
step, its records' size, the ranges its tabulated inputs reach) it checks itself.
"""

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _checks
from ..components.line import SwitchedCutoff
from ..errors import ParameterError
from . import pack

__all__: list[str] = []

#: The largest integration step and the output rate when none is given.
DEFAULT_MAX_STEP, DEFAULT_OUTPUT_RATE = 2e-3, 256.0


@dataclass(frozen=True)
class Run:
    """A checked run of ``system``: the arguments of ``simulate``, validated.

    ``T`` is the output times as given (None for every 1/``output_rate`` s to ``t_final``);
    ``values`` maps each input of the system (the speed or a rotor's drive torque, then the
    valve commands) to a constant, a function of time or a :class:`pack.PiecewiseLinear` of
    its samples at ``T``, the drive torque to None where the starting equilibrium's holds
    the speed; ``start_speed`` is a rotor's speed at t = 0 (None without a rotor).
    """

    system: Any
    T: np.ndarray | None
    t_final: float
    output_rate: float | None
    values: dict
    start_speed: float | None
    max_step: float
    controller: Any
    initial_state: Any
    pressure_dependent: bool
    switched_cutoff: SwitchedCutoff | None
    progress: bool | None
    line_model: str
    reaches: int | None
    friction: Any
    dry_run: bool


def describe(system, t_final, speed, throttle_opening, *, bleed_opening, ccv_opening,
             recycle_opening, controller, initial_state, output_rate, max_step, pressure_dependent,
             switched_cutoff, progress, line_model, reaches, friction, drive_torque,
             dry_run) -> Run:
    """The :class:`Run` of ``simulate``'s arguments (see there), each bad one refused by
    name."""
    T, t_final, output_rate = _times(t_final, output_rate)
    max_step = _checks.positive("max_step", max_step)
    dry_run = _checks.boolean("dry_run", dry_run)
    if switched_cutoff is not None and not isinstance(switched_cutoff, SwitchedCutoff):
        raise ParameterError("switched_cutoff", "must be a SwitchedCutoff or None")
    _checks.boolean("pressure_dependent", pressure_dependent)
    if progress is not None:
        _checks.boolean("progress", progress)
    _check_variants(system, pressure_dependent, switched_cutoff)
    start_speed = _start_speed(system, speed, drive_torque)
    first = system.inputs[0]  # speed, or a rotor's drive torque
    values = {name: pack.sampled(name, value, T) for name, value in (
        (first, speed if system.rotor is None else drive_torque),
        ("throttle_opening", throttle_opening), ("bleed_opening", bleed_opening),
        ("ccv_opening", ccv_opening), ("recycle_opening", recycle_opening))}
    system.check_valve_commands(bleed_opening=values["bleed_opening"],
                                ccv_opening=values["ccv_opening"],
                                recycle_opening=values["recycle_opening"])
    _checks.choice("line_model", line_model, {"krus", "moc"})
    if line_model == "moc":
        _check_moc(system, controller=controller, initial_state=initial_state,
                   switched_cutoff=switched_cutoff, pressure_dependent=pressure_dependent
                   or None, progress=progress,  # the step is τ/reaches, not max_step:
                   max_step=None if max_step == DEFAULT_MAX_STEP else max_step)
    else:
        for name, value in (("reaches", reaches), ("friction", friction)):
            if value is not None:
                raise ParameterError(name, 'applies to line_model="moc"')
    return Run(system=system, T=T, t_final=t_final, output_rate=output_rate, values=values,
               start_speed=start_speed, max_step=max_step, controller=controller,
               initial_state=initial_state, pressure_dependent=pressure_dependent,
               switched_cutoff=switched_cutoff, progress=progress, line_model=line_model,
               reaches=reaches, friction=friction, dry_run=dry_run)


def _times(t_final, output_rate):
    """(T or None, t_final, output_rate): python-control's ``T`` given as ``t_final``, or an
    end time and the rate to report at."""
    T = _checks.time_grid("t_final", t_final)
    if T is None:
        return None, _checks.positive("t_final", t_final), _checks.positive(
            "output_rate", DEFAULT_OUTPUT_RATE if output_rate is None else output_rate)
    if output_rate is not None:
        raise ParameterError("output_rate", "give the output times T (as t_final) or an "
                             "output_rate, not both")
    return T, float(T[-1]), None


def _check_variants(system, pressure_dependent, switched_cutoff):
    """The paper's §4 variants need its single line to a plenum, without fitted friction."""
    variant = "pressure_dependent" if pressure_dependent else "switched_cutoff"
    if (pressure_dependent or switched_cutoff is not None) and not system.discharge:
        raise ParameterError(variant, "needs a system with a pipeline")
    if (pressure_dependent or switched_cutoff is not None) and not system.single_line:
        raise ParameterError(variant, "applies to the paper's single discharge line to a "
                             "plenum, not to a chain")
    if pressure_dependent and system.pipeline.friction_count:
        raise ParameterError("pressure_dependent", "a line with frequency-dependent "
                             "friction has its filters fitted at one pressure")


def _start_speed(system, speed, drive_torque):
    """A rotor's speed at t = 0 (a number: the speed is its state), None without a rotor."""
    if system.rotor is None:
        if drive_torque is not None:
            raise ParameterError("drive_torque", "needs a system with a rotor (its speed is "
                                 "the input speed)")
        return None
    if callable(speed) or np.ndim(speed) != 0:
        raise ParameterError("speed", "with a rotor the speed is a state: give its value "
                             "at t = 0 in rev/min, and drive it by drive_torque")
    return system.compressor._check_speed(speed)


def _check_moc(system, **options):
    """The MOC line runs the single discharge line to a plenum, valves following their
    commands: refuse by name what it cannot run (``options``: those given that it refuses,
    None where not given)."""
    if system.rotor is not None:
        raise ParameterError("line_model", '"moc" runs without a rotor')
    if system.pipeline is None:
        raise ParameterError("line_model", '"moc" needs a system with a pipeline')
    if not system.single_line:
        raise ParameterError("line_model", '"moc" runs the paper\'s single discharge line '
                             "to a plenum, not a chain")
    for name, value in options.items():
        if value is not None:
            raise ParameterError(name, 'is not available with line_model="moc"')
    dynamic = [name for name in system.valve_inputs if system.actuator(name).is_dynamic]
    if dynamic:
        raise ParameterError("line_model", f'"moc" runs without valve actuators; the system '
                             f"has {dynamic}")
