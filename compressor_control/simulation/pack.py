"""Packing a compression system and its run into the kernel's named structures.

Nothing here is physics: every law's parameters come from the component that owns the law
(``system.law()``, ``pipeline.law()``, ``actuator.law()``, ``controller.law(system)``); this
module lays them out by name, tabulates the inputs and allocates the samples.
"""

import math
import numbers
from collections.abc import Sequence

import numpy as np

from .. import _checks
from ..components.feedback import no_feedback
from ..components.line.law import LineLaw, line_state
from ..components.piping import INLET, OUTLET, PLENUM, THROTTLE
from ..components.valves import NO_VALVE
from ..errors import ParameterError
from ..signals import (
    POSITIONS,
    VALVE_INPUTS,
    greitzer_states,
    line_states,
    state_names,
)
from . import sampler
from .structures import (
    CACHED_LAST,
    CACHED_Q,
    DECLARED,
    K1_VALID,
    LAST,
    LINE_CURSORS,
    MAX_LINES,
    MODE,
    N_EVENTS,
    N_INPUTS,
    N_PROGRESS,
    N_SLOTS,
    Actuators,
    Chains,
    Grid,
    Inputs,
    Model,
    Progress,
    Record,
    Relay,
    Stages,
    Work,
    n_columns,
)

__all__ = ["PiecewiseLinear", "piecewise_linear"]

_NO_LINE = LineLaw(density=1.0, sound_speed=1.0, area=1.0, length=1.0, resistance=0.0,
                   kappa=1.0, gamma=1.4, pressure_dependent=False,
                   friction_rates=np.zeros(0), friction_ratios=np.zeros(0))


class PiecewiseLinear:
    """An input that interpolates linearly between (time, value) points, constant outside.

    It is a function of time t (s) that declares its corners as ``breakpoints``, so that
    :func:`~compressor_control.simulate` lands its steps on them and their echoes (see the
    simulation docs): use it for throttle schedules and ramps.

    Parameters
    ----------
    times : sequence of float
        Strictly increasing times in s.
    values : sequence of float
        The input's values at those times.
    """

    __slots__ = ("times", "values")

    def __init__(self, times: Sequence[float], values: Sequence[float]):
        t = _checks.numbers_array("times", times)  # a copy: the caller's array stays theirs
        v = _checks.numbers_array("values", values)
        if t.ndim != 1 or t.size < 1 or t.shape != v.shape:
            raise ParameterError("times", "times and values must be 1-D sequences of equal, "
                                 "non-zero length")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ParameterError("times", "times and values must be finite")
        if np.any(np.diff(t) <= 0):
            raise ParameterError("times", "must be strictly increasing")
        for name, array in (("times", t), ("values", v)):
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    def __setattr__(self, name, value):
        raise AttributeError(f"PiecewiseLinear is immutable; make a new one instead of "
                             f"setting {name!r}")

    def __delattr__(self, name):
        raise AttributeError(f"PiecewiseLinear is immutable; {name!r} cannot be deleted")

    def __reduce__(self):  # pickling (worker processes) without __setattr__
        return (PiecewiseLinear, (self.times, self.values))

    @property
    def breakpoints(self) -> np.ndarray:
        """The corners: the times where the slope changes, the input being constant outside
        the times given (samples on a straight line, to 1e-9 of the steepest slope, are not
        corners)."""
        slopes = np.concatenate(([0.0], np.diff(self.values) / np.diff(self.times), [0.0]))
        return self.times[np.abs(np.diff(slopes)) > 1e-9 * np.max(np.abs(slopes))]

    def __call__(self, t):
        return np.interp(t, self.times, self.values)

    def __repr__(self):
        return f"PiecewiseLinear(times={self.times.tolist()}, values={self.values.tolist()})"


def piecewise_linear(times, values) -> PiecewiseLinear:
    """A :class:`PiecewiseLinear` input (linear between the points, constant outside).

    Parameters
    ----------
    times : sequence of float
        Strictly increasing times in s.
    values : sequence of float
        The input's values at those times.

    Examples
    --------
    >>> closing = piecewise_linear([0.0, 2.0], [0.6, 0.25])  # close the throttle in 2 s
    >>> float(closing(1.0)), closing.breakpoints.tolist()
    (0.425, [0.0, 2.0])
    """
    return PiecewiseLinear(times, values)


def breakpoints(name, value, t_final):
    """The declared corners of an input in (0, t_final] ∪ {0} (s), validated."""
    points = getattr(value, "breakpoints", None) if callable(value) else None
    if points is None:
        return np.zeros(0)
    points = np.asarray(points, dtype=float).ravel()
    if not np.all(np.isfinite(points)):
        raise ParameterError(name, "breakpoints must be finite times in s")
    return np.unique(points[(points >= 0.0) & (points <= t_final)])


def sampled(name, value, T):
    """An input given as samples at the times ``T`` (python-control's ``U``) as the
    :class:`PiecewiseLinear` that reads them; constants and functions unchanged."""
    if callable(value) or np.ndim(value) == 0:
        return value
    if T is None:
        raise ParameterError(name, "samples need their times: give T (an array of times in "
                             "s) as t_final, or a constant or a function of time")
    try:
        samples = _checks.numbers_array(name, value)
    except ParameterError:
        raise ParameterError(name, "must be a number, a function of time or samples at "
                             f"the times T, got {value!r:.80}") from None
    if samples.shape != T.shape:
        raise ParameterError(name, f"has samples of shape {samples.shape}; the times T "
                             f"have {T.shape}")
    if not np.all(np.isfinite(samples)):
        raise ParameterError(name, "must be finite at every time")
    return PiecewiseLinear(T, samples)


def table(name, value, n_grid, h, corners):
    """(times in step units, values, kink flags) of an input: one sample for a constant; its
    corners and both ends for a :class:`PiecewiseLinear` (read between them linearly, exactly:
    every sample is a kink); else the half steps of the ``n_grid`` steps and the corners."""
    if not callable(value):
        return np.zeros(1), np.array([_checks.real(name, value)]), np.zeros(1, dtype=np.int8)
    if isinstance(value, PiecewiseLinear):
        times = np.union1d(corners / h, [0.0, float(n_grid)])
        times = times[(times >= 0.0) & (times <= n_grid)]
        return times, _evaluate(name, value, times * h), np.ones(times.size, dtype=np.int8)
    u_corners = corners / h
    times = np.union1d(0.5 * np.arange(2 * n_grid + 1), u_corners)
    return times, _evaluate(name, value, times * h), np.isin(times, u_corners).astype(np.int8)


def declared_kinks(corners, feedback, explicit_start, t_final, h):
    """Sorted (times in step units, orders) of the kinks known before the run."""
    times, orders = [], []
    for points in corners.values():
        times += list(points)
        orders += [1] * len(points)
    if (feedback is not None and feedback.sample_time == 0.0
            and 0.0 < feedback.start_time <= t_final):  # (a sampled one: at its instants)
        times.append(feedback.start_time)
        orders.append(0)  # the command jumps
    if explicit_start:
        times.append(0.0)
        orders.append(1)
    if not times:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    table = {}
    for t, order in zip(times, orders, strict=True):
        table[t] = min(order, table.get(t, order))
    keys = sorted(table)
    return np.array(keys) / h, np.array([table[k] for k in keys], dtype=np.int64)


def inputs(tables) -> Inputs:
    """The kernel's :class:`Inputs` from the tables (times, values, kinks) of speed and of
    each valve slot's command."""
    first = np.cumsum([0] + [t[0].size for t in tables]).astype(np.int64)
    varying = np.flatnonzero(np.diff(first) > 1).astype(np.int64)
    times, values, kinks = (np.ascontiguousarray(np.concatenate([t[k] for t in tables]))
                            for k in range(3))
    return Inputs(times=times, values=values, kinks=kinks, first=first, varying=varying)


def _evaluate(name, value, t):
    """A function of time sampled at ``t`` (vectorised if it allows), checked finite."""
    try:
        samples = _checks.numbers_array(name, value(t))
    except (TypeError, ValueError):  # not vectorised (ParameterError: not numbers either)
        samples = None
    if samples is None or samples.shape != t.shape:
        samples = np.array([_returned(name, value, ti) for ti in t])
    if not np.all(np.isfinite(samples)):
        raise ParameterError(name, "must be finite at every time")
    return samples


def _returned(name, value, t):
    """The real number the function ``value`` returns at time ``t``, or a ParameterError."""
    result = value(t)
    result = result.item() if isinstance(result, np.ndarray) and result.ndim == 0 else result
    if isinstance(result, bool | np.bool_) or not isinstance(result, numbers.Real):
        raise ParameterError(name, f"a function of time must return a real number; at "
                             f"t = {t:g} s it returned {result!r}")
    return float(result)


def controller_states(feedback) -> int:
    """How many states a controller's law adds to the kernel's vector: a continuous one's,
    or a sampled one's anti-alias low-pass, one per measurement (its own state is in
    Progress.discrete)."""
    if feedback is None:
        return 0
    if feedback.sample_time > 0.0:
        return feedback.measurements.size if feedback.filter_time_constant > 0.0 else 0
    return feedback.A.shape[0]


def with_sensor_noise(feedback, controller, t_final):
    """A sampled controller's law with its sensor noise for a run to ``t_final`` s."""
    if feedback is None or feedback.sample_time <= 0.0 or not hasattr(controller, "noise"):
        return feedback
    samples = math.floor(max(t_final - feedback.start_time, 0.0) / feedback.sample_time) + 2
    return feedback._replace(noise=np.ascontiguousarray(controller.noise(samples)))


def state_layout(system, n_controller: int):
    """(state names, :class:`Actuators`, index of the first controller state) of the kernel.

    Names as in :mod:`compressor_control.signals`; the line's low-pass states are kept in the
    kernel's vector even without a low-pass (held constant) and dropped from the result.
    """
    lines, points = system.piping_nodes
    dynamic = [a for a, name in enumerate(VALVE_INPUTS)
               if name in system.valve_inputs and system.actuator(name).is_dynamic]
    names = state_names(plenum=system.has_plenum,
                        lines=[(name, True, line.friction_count) for name, line in lines],
                        volumes=[p.volume for p in points if p.volume is not None],
                        rotor=system.rotor is not None,
                        positions=[POSITIONS[a] for a in dynamic])
    table = Actuators(state=np.full(N_SLOTS, -1, dtype=np.int64), time_constant=np.ones(N_SLOTS),
                      opening_rate=np.full(N_SLOTS, math.inf),
                      closing_rate=np.full(N_SLOTS, math.inf))
    for a in dynamic:
        table.state[a] = names.index(POSITIONS[a])
        table.time_constant[a], table.opening_rate[a], table.closing_rate[a] = \
            system.actuator(VALVE_INPUTS[a]).law()
    first_controller = len(names)
    names += [f"controller_x{k}" for k in range(n_controller)]
    return names, table, first_controller


def model(system, *, h, pressure_dependent, switched_cutoff, feedback, actuators,
          first_controller, rotor_state=-1) -> Model:
    """The kernel's :class:`Model` of ``system`` (``rotor_state``: the index of its speed
    state, -1 without a rotor)."""
    relay = Relay(enabled=False, positive=1.0, negative=1.0, hysteresis=0.0)
    if switched_cutoff is not None:
        relay = Relay(enabled=True, positive=switched_cutoff.positive,
                      negative=switched_cutoff.negative, hysteresis=switched_cutoff.hysteresis)
    chains = pack_chains(system, h, pressure_dependent)
    return canonical(Model(
        greitzer=system.law(), coupled=bool(system.discharge), chains=chains, relay=relay,
        actuators=actuators, feedback=feedback if feedback is not None else no_feedback(),
        first_controller_state=first_controller, delay_steps=float(np.max(chains.delay)),
        h=h, rotor=system.rotor_law(), rotor_state=rotor_state,
        plenum_state=plenum_state(system), speed_range=speed_range(system.compressor)))


def canonical(value):
    """``value`` (a structure of named tuples, tuples, numbers and arrays) with every leaf of
    one numba type whatever it was built from: a named tuple's fields annotated ``float``
    as Python floats, other numbers as Python ints and bools, and arrays C-contiguous,
    writable, float64 or int64 (bools kept). A rig read from a file (ints where floats are
    meant), one unpickled in a worker process (arrays no longer read-only) and one built in
    Python then hand the kernel the same types, so it is compiled once."""
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        hints = getattr(type(value), "__annotations__", {})
        return type(value)(*(float(item) if hints.get(name) is float else canonical(item)
                             for name, item in zip(value._fields, value, strict=True)))
    if isinstance(value, tuple):
        return tuple(canonical(item) for item in value)
    if isinstance(value, np.ndarray):
        kind = {"f": np.float64, "i": np.int64, "u": np.int64}.get(value.dtype.kind,
                                                                    value.dtype)
        return np.array(value, dtype=kind, order="C", copy=True)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    return value


def plenum_state(system) -> int:
    """The index of the state ``p_2`` (the Greitzer states lead the layout); -1 without a
    plenum."""
    states = greitzer_states(system.has_plenum)
    return states.index("p_2") if "p_2" in states else -1


def pack_chains(system, h, pressure_dependent) -> Chains:
    """The kernel's :class:`Chains`: the lines (suction first) and nodes of the system's
    piping. The lines' tuples and arrays are sized for MAX_LINES (null lines after the
    system's), so that one compiled kernel serves every chain and the Greitzer model."""
    lines, points = system.piping_nodes
    if len(lines) > MAX_LINES:
        raise ParameterError("pipeline", f"the chains hold {len(lines)} lines; the simulation "
                             f"takes at most {MAX_LINES}")
    names, _, _ = state_layout(system, 0)
    laws, states, first, delay = [], [], np.zeros(MAX_LINES, dtype=np.int64), \
        np.zeros(MAX_LINES)
    for k, (name, line) in enumerate(lines):
        law = line.law(gamma=system.gas.gamma, pressure_dependent=pressure_dependent)
        laws.append(law)
        states.append(line_state(law, 0.0, line.omega_l * line.tau))
        first[k] = names.index(line_states(name, friction=line.friction_count)[0])
        delay[k] = line.tau / h
    null = line_state(_NO_LINE, 0.0, math.inf)
    laws += [_NO_LINE] * (MAX_LINES - len(laws))
    states += [null] * (MAX_LINES - len(states))
    kind = np.array([p.kind for p in points], dtype=np.int64)
    index = {point.volume: names.index(f"{point.volume}_p") for point in points
             if point.volume is not None}

    def find(k):
        hits = np.flatnonzero(kind == k)
        return int(hits[0]) if hits.size else -1

    return Chains(
        laws=tuple(laws), states=tuple(states), n_lines=len(lines), first=first, delay=delay,
        kind=kind, upstream=np.array([p.upstream for p in points], dtype=np.int64),
        downstream=np.array([p.downstream for p in points], dtype=np.int64),
        volume=np.array([index.get(p.volume, -1) for p in points], dtype=np.int64),
        capacitance=np.array([p.capacitance for p in points], dtype=float),
        outlet=find(OUTLET), plenum=max(find(PLENUM), find(THROTTLE)), inlet=find(INLET),
        end_columns=n_columns(0) + 2 * len(lines),
        end_valve=NO_VALVE if system.has_plenum else system.throttle.law())


def speed_range(compressor) -> tuple:
    """(lowest, highest) speed in rev/min the compressor map may be evaluated at: its
    measured speeds, unless it scales the nearest line beyond them (then any speed > 0)."""
    lines = compressor.lines
    if compressor.extrapolate or len(lines) == 1:
        return (1e-6 * lines[0].speed, math.inf)
    return (float(lines[0].speed), float(lines[-1].speed))


def grid(capacity, n_states, n_lines=1) -> Grid:
    """A sample window of ``capacity`` samples for ``n_lines`` lines."""
    return Grid(T=np.zeros(capacity), K=np.zeros(capacity, dtype=np.int8),
                X=np.empty((capacity, n_states)),
                Y=np.empty((capacity, n_columns(max(n_lines, 1)))))


def grown_grid(grid: Grid) -> Grid:
    """``grid`` with twice the samples: the kept ones at the same rows (the kernel's cursors
    stay valid), the new rows after them."""
    capacity = 2 * grid.T.size
    T, K = np.zeros(capacity), np.zeros(capacity, dtype=np.int8)
    X, Y = np.empty((capacity, grid.X.shape[1])), np.empty((capacity, grid.Y.shape[1]))
    for new, old in zip((T, K, X, Y), grid, strict=True):
        new[: old.shape[0]] = old
    return Grid(T=T, K=K, X=X, Y=Y)


def grown_queue(progress: Progress) -> Progress:
    """``progress`` with twice the room for pending echoes (the queue's entries kept)."""
    capacity = 2 * progress.fifo_time.size
    fifo_time, fifo_order = np.zeros(capacity), np.zeros(capacity, dtype=np.int64)
    fifo_time[: progress.fifo_time.size] = progress.fifo_time
    fifo_order[: progress.fifo_order.size] = progress.fifo_order
    return progress._replace(fifo_time=fifo_time, fifo_order=fifo_order)


def record(times, state_columns, output_columns) -> Record:
    """Result arrays for the output ``times`` (step units): the kernel's states and output
    slots listed, one row each."""
    state_columns = np.asarray(state_columns, dtype=np.int64)
    output_columns = np.asarray(output_columns, dtype=np.int64)
    return Record(times=np.ascontiguousarray(times, dtype=float),
                  states=np.empty((state_columns.size, times.size)),
                  outputs=np.empty((output_columns.size, times.size)),
                  state_columns=state_columns, output_columns=output_columns)


def progress(n_states, last, mode, declared_time, declared_order, feedback=None,
             fifo_capacity=2048):
    """A fresh :class:`Progress` starting from sample ``last`` (``feedback``: the law of a
    sampled controller, whose state starts at zero and which holds no command yet)."""
    ints = np.zeros(N_PROGRESS, dtype=np.int64)
    ints[LAST], ints[MODE], ints[DECLARED], ints[K1_VALID] = last, mode, 0, 0
    n_discrete = feedback.A.shape[0] if feedback is not None and feedback.sample_time else 0
    return Progress(ints=ints, k1=np.zeros(n_states), events=np.zeros(N_EVENTS),
                    signs=np.zeros(N_EVENTS), fifo_time=np.zeros(fifo_capacity),
                    fifo_order=np.zeros(fifo_capacity, dtype=np.int64),
                    declared_time=np.ascontiguousarray(declared_time, dtype=float),
                    declared_order=np.ascontiguousarray(declared_order, dtype=np.int64),
                    discrete=np.zeros(n_discrete),
                    pending=np.zeros(sampler.ring_size(feedback)),
                    held=np.array([math.nan]))


def work(system, feedback=None) -> Work:
    """Scratch space for the kernel (``feedback``: the controller's law, if any)."""
    n_errors = feedback.measurements.size if feedback is not None else 1
    n_discrete = feedback.A.shape[0] if feedback is not None else 0
    speed_lines = len(system.compressor.lines)
    cache = np.zeros((MAX_LINES, 4))
    cache[:, CACHED_Q], cache[:, CACHED_LAST] = np.nan, -1.0  # nothing looked up yet
    return Work(weights=np.zeros((2, speed_lines)), speed=np.array([math.nan]),
                cursors=np.zeros(LINE_CURSORS + MAX_LINES, dtype=np.int64),
                nodes=np.zeros(4, dtype=np.int64), w=np.zeros(4),
                errors=np.zeros(max(n_errors, 1)), inputs=np.zeros(N_INPUTS),
                commands=np.zeros(N_SLOTS), positions=np.zeros(N_SLOTS), delay_cache=cache,
                ends=np.zeros((MAX_LINES, 12)), signals=np.zeros(5), events=np.zeros(N_EVENTS),
                scratch=np.zeros(n_discrete))


def stages(n_states) -> Stages:
    """RK4 stage arrays."""
    return Stages(**{name: np.zeros(n_states) for name in Stages._fields})

