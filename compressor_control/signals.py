"""Names and order of the compression system's states and signals, in one place.

The compiled kernel, :func:`~compressor_control.simulate`,
:meth:`~compressor_control.CompressionSystem.nonlinear_system` and
:meth:`~compressor_control.CompressionSystem.linearize` all take their state and signal
names and their order from here. A state has one name in all three models, and the states
they share come in the same order:

==========================  =================================  ==============================
states, in order            meaning (unit)                     present
==========================  =================================  ==============================
``m_c``                     compressor mass flow (kg/s)        always
``p_2``                     plenum pressure (Pa)               with a plenum
``line_G_ji_lowpass``       low-pass of G on the wave          with a line and a finite ω_l
                            arriving at the compressor end
                            (Pa)
``line_G_ji_leadlag``       lead-lag of G, same wave (Pa)      with a line
``line_H_i``                H on the inlet flow (Pa)           with a line
``line_G_ji_friction0``,    friction lead-lags of G, same      with frequency-dependent
...                         wave (Pa)                          friction
``line_G_ij_lowpass``       low-pass of G on the wave          with a line and a finite ω_l
                            arriving at the plenum end (Pa)
``line_G_ij_leadlag``       lead-lag of G, same wave (Pa)      with a line
``line_H_j``                H on the outlet flow (Pa)          with a line
``line_G_ij_friction0``,    friction lead-lags, same wave      with frequency-dependent
...                         (Pa)                               friction
``line_delay_ij_x0``, ...   Padé states of the delay i→j       Padé models only
``line_delay_ji_x0``, ...   Padé states of the delay j→i       Padé models only
``speed``                   rotor speed (rev/min)              with a :class:`Rotor`
``throttle_position``       throttle position (fraction of     with an :class:`Actuator` of
                            travel)                            ``time_constant > 0``
``bleed_position``          bleed valve position               the same
``ccv_position``            close-coupled valve position       the same
``recycle_position``        recycle valve position             the same
``controller_x0``, ...      feedback controller states         with a controller (simulate)
==========================  =================================  ==============================

Outputs: ``m_c``, ``p_c``, ``p_2`` (without a plenum the pressure upstream of the throttle,
at the discharge line's end), ``m_t``, with a bleed valve ``m_b``, with a recycle valve
``m_r`` and with a rotor
``speed`` in the python-control models; :func:`~compressor_control.simulate` adds ``m_p``
(flow into the plenum) after ``m_t``, ``omega_l`` with a line, the valve positions, with a
feedback controller every valve's command (``throttle_command``, ...) and with a rotor
``compressor_torque`` after ``speed`` (and ``torque_command``, the torque applied,
with a sampled controller on the drive torque). With a rotor the first input is ``drive_torque``
(N·m) instead of ``speed``.
"""

import re

__all__ = [
    "ABSENT_VALVE_COMMANDS",
    "COMMANDS",
    "GREITZER_STATES",
    "MEASUREMENTS",
    "POSITIONS",
    "ROTOR_STATE",
    "SIMULATION_OUTPUTS",
    "UNITS",
    "VALVE_INPUTS",
    "greitzer_states",
    "line_states",
    "state_names",
    "unit",
]

#: States of the Greitzer block.
GREITZER_STATES = ("m_c", "p_2")


def greitzer_states(plenum: bool = True) -> tuple:
    """The Greitzer block's states: ``m_c`` and, with a plenum, ``p_2`` (without one the
    discharge line ends in the throttle and p_2 is an output only).

    Parameters
    ----------
    plenum : bool, default True
        Whether the system has a plenum.
    """
    return GREITZER_STATES if plenum else GREITZER_STATES[:1]

#: The rotor's state (and output), rev/min.
ROTOR_STATE = "speed"

#: Valve inputs, in the order of the actuator slots.
VALVE_INPUTS = ("throttle_opening", "bleed_opening", "ccv_opening", "recycle_opening")
#: The command that stands for an absent valve, by input (the default where it is optional):
#: a bleed or recycle valve shut, a close-coupled valve open.
ABSENT_VALVE_COMMANDS = {"bleed_opening": 0.0, "ccv_opening": 1.0, "recycle_opening": 0.0}
#: The input a sampled controller may command besides the valves (a free rotor's), and its
#: slot in the controller's law (the valves' are their indices in VALVE_INPUTS).
DRIVE_TORQUE, DRIVE_TORQUE_SLOT = "drive_torque", -1

#: Valve positions (states of dynamic actuators, outputs of simulate), by slot.
POSITIONS = ("throttle_position", "bleed_position", "ccv_position", "recycle_position")

#: Valve commands as the actuators receive them (outputs of simulate with a controller: the
#: controlled valve's from the controller once it is active, the others' the inputs), by slot.
COMMANDS = ("throttle_command", "bleed_command", "ccv_command", "recycle_command")

#: Signals a feedback controller can measure; ``scl_deviation`` = ṁ_SCL(Δp_c) - ṁ_c needs a
#: surge control line.
MEASUREMENTS = ("m_c", "p_c", "p_2", "m_t", "m_b", "scl_deviation")

#: Every output the kernel computes, in the kernel's slots (simulate keeps those that apply).
SIMULATION_OUTPUTS = ("m_c", "p_c", "p_2", "m_t", "m_p", "omega_l", "m_b", "m_r", *POSITIONS,
                      *COMMANDS, ROTOR_STATE, "compressor_torque", "torque_command")

# Kernel output slots (indices into SIMULATION_OUTPUTS; the positions and commands from their
# first, by valve slot) and measurement codes.
(OUT_M_C, OUT_P_C, OUT_P_2, OUT_M_T, OUT_M_P, OUT_OMEGA_L, OUT_M_B, OUT_M_R, OUT_POSITION,
 OUT_COMMAND, OUT_SPEED, OUT_TORQUE, OUT_DRIVE) = (SIMULATION_OUTPUTS.index(name) for name in (
    "m_c", "p_c", "p_2", "m_t", "m_p", "omega_l", "m_b", "m_r", POSITIONS[0], COMMANDS[0],
    ROTOR_STATE, "compressor_torque", "torque_command"))
N_OUTPUTS = len(SIMULATION_OUTPUTS)
SCL_DEVIATION = MEASUREMENTS.index("scl_deviation")

#: SI unit of every signal and state, as the CSV headers write them (``p_c [Pa]``; ``1`` for
#: fractions: openings, positions, commands). Prefixed names (``line_...``, ``controller_x...``)
#: are looked up by :func:`unit`.
UNITS = {
    "time": "s", "m_c": "kg/s", "p_c": "Pa", "p_2": "Pa", "m_t": "kg/s", "m_p": "kg/s",
    "m_b": "kg/s", "m_r": "kg/s", "omega_l": "rad/s", "speed": "rev/min", "scl_deviation": "kg/s",
    "drive_torque": "N·m", "compressor_torque": "N·m", "torque_command": "N·m",
    **{name: "1" for name in (*VALVE_INPUTS, *POSITIONS, *COMMANDS)},
}


def unit(name: str) -> str:
    """The SI unit of signal or state ``name``: line filter and Padé states, and the pressures
    at a piping element's ends and in its volumes, are in Pa, the flows at its ends
    (``<element>_m_i``, ``_m_j``) in kg/s; a controller's states are in its own units,
    given as ``1``.

    Parameters
    ----------
    name : str
        A signal or state name.
    """
    if name in UNITS:
        return UNITS[name]
    element = re.fullmatch(r"(line|pipeline\d+|suction\d+)_(.+)", name)
    if element:  # a piping element's signal or state: a mass flow, else a pressure
        return "kg/s" if element.group(2) in ("m_i", "m_j") else "Pa"
    if name.startswith("controller_x"):
        return "1"
    raise KeyError(f"no unit known for signal {name!r}")


#: Line filter states at each end, in order: at the compressor end i the wave arriving from j
#: (its low-pass and lead-lag), H; the same at the plenum end j; the friction lead-lags of a
#: line with frequency-dependent friction follow each end's three.
_LINE_ENDS = (("G_ji", "H_i"), ("G_ij", "H_j"))


def line_states(prefix: str = "line", *, lowpass: bool = True, friction: int = 0) -> tuple:
    """Names of a line's filter states (without its delays), in the kernel's order.

    Parameters
    ----------
    prefix : str, default "line"
        Prefix of the names.
    lowpass : bool, default True
        Include the low-pass states (a line with a finite ω_l).
    friction : int, default 0
        The number of friction lead-lags per end (``<prefix>_G_ji_friction0``, ...).
    """
    names = []
    for g, h in _LINE_ENDS:
        names += [f"{g}_lowpass"] if lowpass else []
        names += [f"{g}_leadlag", h, *(f"{g}_friction{k}" for k in range(friction))]
    return tuple(f"{prefix}_{name}" for name in names)


def state_names(*, plenum: bool, lines, volumes, rotor: bool, positions,
                pade_order: int = 0) -> list:
    """A system's states in their one order, for the kernel and the python-control models:
    the Greitzer block's, each line's filters (with its Padé delay states), the volumes'
    pressures, the rotor's speed, the dynamic actuators' positions.

    Parameters
    ----------
    plenum : bool
        Whether the system has a plenum.
    lines : sequence of (str, bool, int)
        Each line's name, whether its low-pass states are kept, and its friction lead-lags
        per end.
    volumes : sequence of str
        The volumes' names (a state ``<name>_p`` each).
    rotor : bool
        Whether the speed is a state.
    positions : sequence of str
        The position states of the dynamic actuators, in slot order.
    pade_order : int, default 0
        Padé states per delay of each line (0: the delays exact, no states).
    """
    names = list(greitzer_states(plenum))
    for name, lowpass, friction in lines:
        names += line_states(name, lowpass=lowpass, friction=friction)
        names += [f"{name}_delay_{d}_x{k}" for d in ("ij", "ji") for k in range(pade_order)]
    names += [f"{volume}_p" for volume in volumes]
    return names + ([ROTOR_STATE] if rotor else []) + list(positions)


# The kernel writes the positions and commands by slot from their first, and the first four
# measurement codes are the output slots of the same signals.
if (SIMULATION_OUTPUTS[OUT_POSITION:OUT_POSITION + len(POSITIONS)] != POSITIONS
        or SIMULATION_OUTPUTS[OUT_COMMAND:OUT_COMMAND + len(COMMANDS)] != COMMANDS
        or MEASUREMENTS[:4] != SIMULATION_OUTPUTS[:4]):
    raise ImportError("signals: the kernel's output slots and measurement codes disagree")
