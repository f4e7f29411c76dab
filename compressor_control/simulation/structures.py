"""The simulator's named structures: what the compiled kernel steps, by name.

:mod:`~compressor_control.simulation.pack` fills them from a compression system and its run;
:mod:`~compressor_control.simulation.kernel` steps them. Every field is named here, with its
unit where it has one: nothing travels by position.
"""

from typing import NamedTuple

import numpy as np

from ..components.feedback import FeedbackLaw
from ..components.greitzer import GreitzerLaw
from ..components.rotor import RotorLaw
from ..signals import N_OUTPUTS, VALVE_INPUTS

# Status codes returned by run().
(OK, NONFINITE, BAD_PRESSURE, SHORT_DELAY, JUNCTION, LONG_DELAY, TOO_MANY_KINKS,
 LINE_PRESSURE, SPEED_RANGE) = range(9)
# Resumable statuses: run() stopped at a sample, before writing past the sample window
# (GRID_FULL) or the echo queue (QUEUE_FULL), and the caller grows that array and calls
# again; or at a sample instant of a controller the caller computes (SAMPLE_DUE), and the
# caller queues its command (sampler.queue_command) and calls again.
GRID_FULL, QUEUE_FULL, SAMPLE_DUE = 9, 10, 11

#: The most lines a system's chains may hold (suction and discharge together).
MAX_LINES = 8
#: Columns of the sample rows: the outputs, then per line ℓ the waves leaving its ends i and
#: j (columns WAVE_I + 2ℓ, WAVE_J + 2ℓ), then per line its end signals p_i, ṁ_i, p_j, ṁ_j
#: (from Model.end_columns + 4ℓ; ṁ in kg/s into the line at i and out of it at j).
WAVE_I, WAVE_J = N_OUTPUTS, N_OUTPUTS + 1
END_SIGNALS = 4


def n_columns(n_lines: int) -> int:
    """The sample rows' width for ``n_lines`` lines."""
    return N_OUTPUTS + (2 + END_SIGNALS) * n_lines
#: The tabulated inputs (Inputs.first): the speed (or the drive torque), then one command per
#: actuator slot (signals.VALVE_INPUTS).
N_SLOTS = len(VALVE_INPUTS)
#: The slots by valve.
THROTTLE_SLOT, BLEED_SLOT, CCV_SLOT, RECYCLE_SLOT = (VALVE_INPUTS.index(name) for name in (
    "throttle_opening", "bleed_opening", "ccv_opening", "recycle_opening"))
N_INPUTS = 1 + N_SLOTS
#: Event functions (Work.events): the relay's, then EVENTS_PER_SLOT per actuator slot.
RELAY_EVENT, EVENTS_PER_SLOT = 0, 4
N_EVENTS = 1 + EVENTS_PER_SLOT * N_SLOTS
#: Work.cursors: one per input schedule, then one per line's wave history from LINE_CURSORS.
LINE_CURSORS = N_INPUTS
#: Columns of Work.delay_cache, per line: the step time looked up, the waves c_i and c_j read
#: there, and the last sample then (-1: none).
CACHED_Q, CACHED_C_I, CACHED_C_J, CACHED_LAST = range(4)
#: Kinks are echoed while their order (the derivative that jumps) is at most this.
MAX_KINK_ORDER = 3
#: Fields of Progress.ints (SAMPLED, APPLIED: a sampled controller's samples taken and
#: commands applied).
(LAST, HEAD, TAIL, MODE, DECLARED, K1_VALID, NEXT_ROW, ROW_CURSOR, SAMPLES, KINKS, SAMPLED,
 APPLIED) = range(12)
N_PROGRESS = 12
#: Sources of the next kink (kinks.next_kink): none, declared, an echo, the sampled
#: controller's next sample or command.
NO_KINK, DECLARED_KINK, ECHO, CONTROLLER_INSTANT = -1, 0, 1, 2
#: Steps of history kept behind the last sample (twice the delay, for a line that follows the
#: pressure, and the stencils' reach).
KEEP_DELAYS, KEEP_MARGIN = 2.0, 16.0


class Relay(NamedTuple):
    """ω_l·τ switched by the sign of the compressor flow, with hysteresis (paper §4)."""

    enabled: bool
    positive: float
    negative: float
    hysteresis: float


class Actuators(NamedTuple):
    """The valves' actuators by slot (signals.VALVE_INPUTS): each slot's state index (-1 when
    the valve acts at once) and the fields of its :class:`ActuatorLaw`."""

    state: np.ndarray
    time_constant: np.ndarray
    opening_rate: np.ndarray
    closing_rate: np.ndarray


class Chains(NamedTuple):
    """The piping (:mod:`compressor_control.components.piping`): its lines (suction first;
    one null line for the Greitzer model) and nodes."""

    laws: tuple               #: LineLaw per line (MAX_LINES: null lines after n_lines)
    states: tuple             #: LineState per line at the reference state (likewise)
    n_lines: int
    first: np.ndarray         #: each line's first filter state
    delay: np.ndarray         #: each line's τ/h
    kind: np.ndarray          #: per node (piping.NODE_KINDS)
    upstream: np.ndarray      #: the line ending at the node (-1: none)
    downstream: np.ndarray    #: the line starting there (-1: none)
    volume: np.ndarray        #: the node's pressure state (-1: none)
    capacitance: np.ndarray   #: its c²/V in m⁻¹ s⁻²
    outlet: int               #: the compressor outlet's node (-1: no discharge chain)
    plenum: int               #: the discharge chain's end: its plenum or throttle node
    inlet: int                #: the compressor inlet's node (-1: no suction chain)
    end_columns: int          #: the first column of the end signals
    end_valve: tuple          #: the throttle's ValveLaw where a line ends in it, else NO_VALVE


class Model(NamedTuple):
    """Everything the kernel steps, by name."""

    greitzer: GreitzerLaw
    coupled: bool              #: the outlet joins a discharge chain
    chains: Chains
    relay: Relay
    actuators: Actuators
    feedback: FeedbackLaw
    first_controller_state: int
    delay_steps: float         #: the longest line's τ/h
    h: float                   #: the step in s
    rotor: RotorLaw
    rotor_state: int           #: the speed's state index; -1: the speed is input 0
    plenum_state: int          #: p_2's state index; -1: no plenum (a line ends in the throttle)
    speed_range: tuple         #: (lowest, highest) speed in rev/min the rotor may reach


class Inputs(NamedTuple):
    """The inputs tabulated in step units — speed (the drive torque with a rotor), then the
    valve commands — concatenated:
    input a is samples first[a] to first[a + 1] - 1, constant when that is one sample."""

    times: np.ndarray
    values: np.ndarray
    kinks: np.ndarray
    first: np.ndarray
    varying: np.ndarray  #: the inputs that are not constant (the others are read once)


class Grid(NamedTuple):
    """The recent samples (a window that slides): times (step units), kink flags, states and
    output rows (the outputs, then per line the waves leaving both ends and its end signals;
    see WAVE_I and :func:`n_columns`)."""

    T: np.ndarray
    K: np.ndarray
    X: np.ndarray
    Y: np.ndarray


class Record(NamedTuple):
    """The result, filled as the run goes: the chosen states and outputs at the output times,
    one row per signal (the layout of ``control.TimeResponseData``)."""

    times: np.ndarray           #: step units
    states: np.ndarray          #: (chosen states, times)
    outputs: np.ndarray         #: (chosen outputs, times)
    state_columns: np.ndarray   #: the kernel's state index of each row of ``states``
    output_columns: np.ndarray  #: the output slot of each row of ``outputs``


class Progress(NamedTuple):
    """The kernel's resumable state between calls."""

    ints: np.ndarray          #: LAST ... KINKS (see the constants)
    k1: np.ndarray            #: derivative at the last sample (right limit)
    events: np.ndarray        #: event functions at the last sample
    signs: np.ndarray         #: the side each event function is on (±1; 0: none yet)
    fifo_time: np.ndarray     #: echoes of kinks to come (step units), sorted
    fifo_order: np.ndarray
    declared_time: np.ndarray  #: declared kinks (step units), sorted
    declared_order: np.ndarray
    discrete: np.ndarray      #: a sampled controller's state x[k] (empty: none)
    pending: np.ndarray       #: its commands computed, not yet applied (a ring: sample k at
    #                           k % size)
    held: np.ndarray          #: [the command it holds]; NaN before its first one


class Work(NamedTuple):
    """Scratch space (no allocation while stepping)."""

    weights: np.ndarray    #: map weights c (row 0) and dc/dN (row 1)
    speed: np.ndarray      #: the speed the weights were computed for
    cursors: np.ndarray    #: search cursors: N_INPUTS schedules, then per line its waves
    nodes: np.ndarray
    w: np.ndarray
    errors: np.ndarray
    inputs: np.ndarray     #: the N_INPUTS inputs read: speed, then the valve commands
    commands: np.ndarray   #: per valve slot, the command its actuator receives
    positions: np.ndarray  #: per valve slot, the valve's position in [0, 1]
    delay_cache: np.ndarray  #: per line, its last delayed look-up (columns CACHED_*)
    ends: np.ndarray       #: per line: ψ_i, ψ_j, the arriving waves, q_i, q_j, p_i, p_j
    signals: np.ndarray    #: measured signals, in signals.MEASUREMENTS order
    events: np.ndarray
    scratch: np.ndarray    #: a sampled controller's next state while it is computed


class Stages(NamedTuple):
    """RK4 stage arrays."""

    x: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    xs: np.ndarray
    x_new: np.ndarray
    f_new: np.ndarray
    x_end: np.ndarray      #: the tentative step's end while an event is located
    f_end: np.ndarray
    x_h: np.ndarray        #: a state on the step's Hermite interpolant
