"""Feedback controllers on one valve command, and the surge control line.

Sign convention: a controller commands a valve opening
``u = bias + K (y - setpoint)`` (K the controller's transfer function), so a
positive gain from the compressor outlet pressure to the bleed valve opens the
valve when the pressure rises. In python-control's negative-feedback terms the
loop transfer function is L = -K G, with G the plant from the valve command to
the measured output. The law itself (with anti-windup) is compiled once
(:mod:`compressor_control.components.feedback`); :meth:`FeedbackController.io_system` and the
simulator both evaluate it.
"""

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import control as ct
import numpy as np

from .. import _checks
from ..components.feedback import (
    FeedbackLaw,
    _control_line_flows,
    control_line_law,
    feedback,
    feedback_errors,
    sample,
)
from ..components.interconnect import read_only_copy
from ..errors import ParameterError
from ..model.stability import SurgeLine
from ..signals import DRIVE_TORQUE, DRIVE_TORQUE_SLOT, MEASUREMENTS, VALVE_INPUTS

__all__ = [
    "MEASUREMENTS",
    "FeedbackController",
    "SurgeControlLine",
]



@dataclass(frozen=True, eq=False)
class SurgeControlLine:
    """The surge control line: the surge line shifted to higher flow by ``margin``.

    ṁ_SCL(Δp) = (1 + margin) ṁ_surge(Δp), with ṁ_surge(Δp) the natural surge
    line interpolated in pressure rise and continued by the fan laws
    (ṁ ∝ √Δp) beyond its ends, so it holds at every speed.

    Parameters
    ----------
    surge_line : SurgeLine
        From :meth:`CompressionSystem.surge_line`, over at least two speeds.
    margin : float, default 0.1
        Relative flow margin (0.1: 10 % more flow than the surge line).
    """

    surge_line: SurgeLine
    margin: float = 0.1
    table: tuple = field(init=False)

    def __post_init__(self):
        _checks.instance("surge_line", self.surge_line, SurgeLine)
        _checks.nonnegative("margin", self.margin)
        dp, m = np.asarray(self.surge_line.pressure_rise), np.asarray(self.surge_line.m_dot)
        order = np.argsort(dp)
        dp, m = dp[order], m[order]
        if dp.size < 2 or np.any(np.diff(dp) <= 0):
            raise ParameterError("surge_line", "needs at least two points of distinct pressure")
        # Fan-law continuation: 20 points towards zero and up to four times the top pressure.
        low = np.linspace(0.0, dp[0], 20, endpoint=False)
        high = np.linspace(dp[-1], 4.0 * dp[-1], 21)[1:]
        dps = np.concatenate([low, dp, high])
        ms = np.concatenate([m[0] * np.sqrt(low / dp[0]), m, m[-1] * np.sqrt(high / dp[-1])])
        flows = (1.0 + self.margin) * ms
        object.__setattr__(self, "table", (_checks.frozen_array("surge_line", dps),
                                           _checks.frozen_array("surge_line", flows)))

    def flow(self, pressure_rise):
        """ṁ_SCL in kg/s at compressor pressure rise ``pressure_rise`` (Pa).

        Parameters
        ----------
        pressure_rise : float or array_like
            Δp_c = p_c - p_1 in Pa.
        """
        dp = _checks.numbers_array("pressure_rise", pressure_rise)
        out = np.empty(dp.size)
        _control_line_flows(self._law(), np.ascontiguousarray(dp).ravel(), out)
        return float(out[0]) if dp.ndim == 0 else out.reshape(dp.shape)

    def _law(self):
        """A feedback law carrying only this control line (for the compiled table look-up)."""
        return control_line_law(*self.table)


@dataclass(frozen=True, eq=False)
class FeedbackController:
    """A linear controller u = bias + K (y - setpoint) on one valve command.

    Parameters
    ----------
    system : control.StateSpace or control.TransferFunction
        K in deviation variables: inputs named after measurements in
        :data:`MEASUREMENTS` (SI units), one output named after the valve input
        it drives (``"bleed_opening"``, ``"throttle_opening"``, ``"ccv_opening"``).
        Continuous, or sampled (``dt > 0``, e.g. from ``ct.c2d``): then it samples its
        measurements every ``dt`` seconds from ``start_time`` and its command is held
        between samples (zero-order hold) from ``computation_delay`` after each.
    setpoint : mapping of str to float
        y0 for every input (``scl_deviation``: 0 unless given).
    bias : float
        The opening commanded at zero deviation.
    start_time : float, default 0.0
        Before it the valve follows its open-loop command; from it the controller (sampled:
        from its first command, ``computation_delay`` later).
    anti_windup : bool, default True
        Stop integrating while the command is outside [0, 1] and pushing further (sampled:
        the state is not updated at such a sample).
    control_line : SurgeControlLine, optional
        Needed for the ``scl_deviation`` measurement.
    computation_delay : float, default 0.0
        Sampled controllers: seconds from a sample to its command at the valve (the
        controller's computation and output latency; one sample is a common worst case).
    antialias : float, default 0.0
        Sampled controllers: the time constant in s of a first-order anti-alias low-pass on
        every measurement before it is sampled (0: none); its states are the run's
        ``controller_x0``, ..., started at the measurements.
    quantization : mapping of str to float, optional
        Sampled controllers: each measurement's resolution (the sample is rounded to a
        multiple), in its SI unit.
    sensor_noise : mapping of str to float, optional
        Sampled controllers: the standard deviation of white noise added to each
        measurement at every sample (SI units), seeded by ``seed``.
    seed : int, default 0
        The noise's random seed: a run is reproducible.

    Raises
    ------
    ParameterError
        Naming the argument: a discrete system without a sample period (``dt=True``), a
        computation delay on a continuous controller, inputs that are not measurements, ...
    """

    system: object
    setpoint: Mapping = field(default_factory=dict)
    bias: float = 0.0
    start_time: float = 0.0
    anti_windup: bool = True
    control_line: SurgeControlLine | None = None
    computation_delay: float = 0.0
    antialias: float = 0.0
    quantization: Mapping | None = None
    sensor_noise: Mapping | None = None
    seed: int = 0

    def __post_init__(self):
        sys = self.system
        if isinstance(sys, ct.LTI) and sys.dt is True:  # never guess a sample period
            raise ParameterError("system", "is discrete-time without a sample period (dt = "
                                 "True): give dt in seconds (ct.c2d(K, dt) or ct.ss(..., dt))")
        if isinstance(sys, ct.TransferFunction):
            sys = ct.ss(sys)
            sys = ct.ss(sys.A, sys.B, sys.C, sys.D, self.system.dt,
                        inputs=self.system.input_labels, outputs=self.system.output_labels)
        if not isinstance(sys, ct.StateSpace):
            raise ParameterError("system", "must be a python-control StateSpace or "
                                 "TransferFunction, continuous or sampled (dt > 0)")
        if sys.isdtime(strict=True):
            _checks.positive("system.dt", sys.dt)
            _checks.nonnegative("computation_delay", self.computation_delay)
        elif self.computation_delay != 0.0:
            raise ParameterError("computation_delay", "applies to a sampled controller (a "
                                 "system with dt > 0); a continuous one acts at once")
        sys = read_only_copy(sys)  # the caller's system edited later changes nothing here
        if sys.noutputs != 1:
            raise ParameterError("system", "must have exactly one output (the valve command)")
        if sys.output_labels[0] == DRIVE_TORQUE:
            if not sys.isdtime(strict=True):
                raise ParameterError("actuator", "drive_torque is commanded by a sampled "
                                     "controller (dt > 0) only")
            if self.anti_windup:
                raise ParameterError("anti_windup", "clamps to a valve's travel [0, 1]: give "
                                     "anti_windup=False for a controller on the drive torque")
        elif sys.output_labels[0] not in VALVE_INPUTS:
            raise ParameterError("actuator", f"{sys.output_labels[0]!r} is not a valve input "
                                 f"(the controller's output): one of {list(VALVE_INPUTS)}, or "
                                 f"{DRIVE_TORQUE!r} (sampled)")
        unknown = [name for name in sys.input_labels if name not in MEASUREMENTS]
        if unknown:
            raise ParameterError("system", f"inputs {unknown} are not measurements "
                                 f"{list(MEASUREMENTS)}")
        if "scl_deviation" in sys.input_labels and self.control_line is None:
            raise ParameterError("control_line", "the scl_deviation input needs a "
                                 "SurgeControlLine")
        for name, matrix in (("A", sys.A), ("B", sys.B), ("C", sys.C), ("D", sys.D)):
            if not np.all(np.isfinite(matrix)):
                raise ParameterError("system", f"its {name} matrix must be finite")
        if not isinstance(self.setpoint, Mapping):
            raise ParameterError("setpoint", f"must map measurement names to values, got "
                                 f"{self.setpoint!r}")
        setpoint = {name: 0.0 for name in sys.input_labels if name == "scl_deviation"}
        setpoint.update(self.setpoint)
        missing = [name for name in sys.input_labels if name not in setpoint]
        if missing:
            raise ParameterError("setpoint", f"no value for {missing}")
        extra = [name for name in setpoint if name not in sys.input_labels]
        if extra:
            raise ParameterError("setpoint", f"{extra} are not inputs of the controller "
                                 f"({list(sys.input_labels)})")
        setpoint = {k: _checks.real(f"setpoint['{k}']", setpoint[k]) for k in sys.input_labels}
        self._check_sampling(sys)
        _checks.real("bias", self.bias)
        _checks.nonnegative("start_time", self.start_time)
        _checks.boolean("anti_windup", self.anti_windup)
        if self.control_line is not None:
            _checks.instance("control_line", self.control_line, SurgeControlLine)
        object.__setattr__(self, "system", sys)
        object.__setattr__(self, "setpoint", MappingProxyType(setpoint))

    def _check_sampling(self, sys):
        """The measurement chain's options: for a sampled controller, by its inputs."""
        sampled = sys.isdtime(strict=True)
        _checks.nonnegative("antialias", self.antialias)
        for name in ("antialias", "quantization", "sensor_noise"):
            given = getattr(self, name)
            if given and not sampled:
                raise ParameterError(name, "applies to a sampled controller (dt > 0)")
        for name, check in (("quantization", _checks.positive),
                            ("sensor_noise", _checks.nonnegative)):
            given = getattr(self, name)
            if given is None:
                continue
            if not isinstance(given, Mapping):
                raise ParameterError(name, f"must map measurements to values, got {given!r}")
            for key, value in given.items():
                if key not in sys.input_labels:
                    raise ParameterError(name, f"{key!r} is not an input of the controller "
                                         f"({list(sys.input_labels)})")
                check(f"{name}['{key}']", value)
            object.__setattr__(self, name, MappingProxyType(dict(given)))
        _checks.integer("seed", self.seed, 0)

    def noise(self, samples):
        """The sensor noise of ``samples`` samples, (samples, inputs), from ``seed``.

        Parameters
        ----------
        samples : int
            How many samples a run takes.
        """
        sigma = np.array([(self.sensor_noise or {}).get(k, 0.0)
                          for k in self.system.input_labels])
        if not np.any(sigma):
            return np.zeros((0, sigma.size))
        rng = np.random.default_rng(self.seed)
        return rng.standard_normal((samples, sigma.size)) * sigma

    @property
    def sample_time(self) -> float:
        """The sample period in s (0.0: a continuous controller)."""
        return float(self.system.dt) if self.system.isdtime(strict=True) else 0.0

    @property
    def actuator(self) -> str:
        """The valve input the controller drives."""
        return self.system.output_labels[0]

    def law(self, system) -> FeedbackLaw:
        """The controller's parameters as the compiled law takes them, on ``system``.

        Parameters
        ----------
        system : CompressionSystem
            The rig it acts on.

        Raises
        ------
        ParameterError
            If ``system`` lacks the valve the controller drives, its actuator has no lag,
            the controller drives the drive torque without a rotor, or measures ``m_b``
            without a bleed valve.
        """
        check_drives(system, self.actuator)
        if "m_b" in self.system.input_labels and system.bleed_valve is None:
            raise ParameterError("controller", "measures m_b but the system has no bleed valve")
        return self._law(command_slot(self.actuator))

    def _law(self, slot=0):
        K = self.system
        n, m = K.nstates, K.ninputs
        dp, flow = self.control_line.table if self.control_line is not None else (
            np.array([0.0, 1.0]), np.zeros(2))

        def matrix(a, rows, cols):
            return np.ascontiguousarray(np.asarray(a, dtype=float).reshape(rows, cols))

        return FeedbackLaw(
            start_time=float(self.start_time), slot=slot, bias=float(self.bias),
            anti_windup=bool(self.anti_windup), sample_time=self.sample_time,
            computation_delay=float(self.computation_delay), external=False,
            filter_time_constant=float(self.antialias), A=matrix(K.A, n, n),
            B=matrix(K.B, n, m), C=matrix(K.C, 1, n), D=matrix(K.D, 1, m),
            measurements=np.array([MEASUREMENTS.index(name) for name in K.input_labels],
                                  dtype=np.int64),
            setpoint=np.array([self.setpoint[name] for name in K.input_labels]),
            quantum=np.array([(self.quantization or {}).get(name, 0.0)
                              for name in K.input_labels]),
            noise=np.zeros((0, m)),
            scl_pressure=np.ascontiguousarray(dp, dtype=float),
            scl_flow=np.ascontiguousarray(flow, dtype=float))

    def io_system(self, p_ambient: float = 101325.0,
                  name: str = "controller") -> ct.NonlinearIOSystem:
        """The controller as a python-control I/O system in absolute signals.

        Inputs: the measurements (``m_c`` and ``p_c`` for ``scl_deviation``,
        whose Δp_c = p_c - ``p_ambient``); output: the valve command, ``bias``
        before ``start_time`` (in :func:`~compressor_control.simulate`
        the valve follows its open-loop command until then). For
        ``ct.interconnect`` with :meth:`CompressionSystem.nonlinear_system` by
        signal names. It evaluates the same compiled law as the simulator.
        A sampled controller gives a discrete system (``dt`` its sample period) whose
        states are its own, then the commands computed but not yet at the valve (a
        ``computation_delay`` of whole samples; another delay is refused): to interconnect
        with a plant discretised at the same ``dt``.

        Parameters
        ----------
        p_ambient : float, default 101325.0
            p_1 in Pa, for Δp_c of the surge control line.
        name : str, default "controller"
            The system's name.

        Raises
        ------
        ParameterError
            ``computation_delay``, for a sampled controller whose delay is not a whole
            number of samples; ``antialias``, ``quantization`` or ``sensor_noise`` if set.
        """
        labels = list(self.system.input_labels)
        inputs = [n for n in labels if n != "scl_deviation"]
        if "scl_deviation" in labels:
            inputs += [n for n in ("m_c", "p_c") if n not in inputs]
        p1 = _checks.positive("p_ambient", p_ambient)
        law = self._law()
        n = self.system.nstates
        signals, errors = np.zeros(5), np.zeros(len(labels))

        def measure(u):
            values = dict(zip(inputs, u, strict=True))
            for k, signal in enumerate(MEASUREMENTS[:5]):
                signals[k] = values.get(signal, 0.0)
            feedback_errors(law, signals, signals[1] - p1, errors)

        if self.sample_time > 0.0:
            return self._sampled_io_system(law, n, inputs, measure, errors, name)

        def evaluate(t, x, u):
            measure(u)
            dx = np.zeros(n)
            command, active = feedback(law, float(t), np.asarray(x, dtype=float), 0, errors,
                                       dx)
            return (command if active else self.bias), dx

        return ct.nlsys((lambda t, x, u, params: evaluate(t, x, u)[1]) if n else None,
                        lambda t, x, u, params: np.array([evaluate(t, x, u)[0]]),
                        inputs=inputs, outputs=[self.actuator], states=n or None, name=name)

    def _sampled_io_system(self, law, n, inputs, measure, errors, name):
        """The sampled controller as a discrete python-control system (dt = the sample
        period): its state, then the commands on their way (a computation delay of whole
        samples, as deviations from ``bias``)."""
        chain = [name for name in ("antialias", "quantization", "sensor_noise")
                 if getattr(self, name)]
        if chain:
            raise ParameterError(chain[0], "is simulated, not part of the discrete system: "
                                 "io_system() has no form for it")
        dt = self.sample_time
        shifts = round(self.computation_delay / dt)
        if abs(shifts * dt - self.computation_delay) > 1e-9 * dt:
            raise ParameterError("computation_delay", f"{self.computation_delay} s is not a "
                                 f"whole number of samples of {dt} s: a discrete system "
                                 "holds whole samples only (simulate() takes any delay)")
        scratch = np.zeros(max(n, 1))

        def evaluate(t, x, u):
            """(command at the valve, next state) at sample time t."""
            x = np.asarray(x, dtype=float)
            state = x[:n].copy()
            if t < self.start_time:  # not started: the state frozen, the command the bias
                command = self.bias
            else:
                measure(u)
                command = sample(law, state, scratch, errors)
            queue = np.append(x[n:], command - self.bias)
            return queue[0] + self.bias, np.concatenate([state, queue[1:]])

        states = [f"x{k}" for k in range(n)] + [f"command_{k + 1}" for k in range(shifts)]
        return ct.nlsys((lambda t, x, u, params: evaluate(t, x, u)[1]) if states else None,
                        lambda t, x, u, params: np.array([evaluate(t, x, u)[0]]),
                        inputs=inputs, outputs=[self.actuator], states=states or None,
                        dt=dt, name=name)


def check_drives(system, actuator):
    """Refuse a controller on a valve ``system`` lacks or whose actuator has no lag, or on
    the drive torque without a rotor."""
    if actuator == DRIVE_TORQUE:
        if system.rotor is None:
            raise ParameterError("controller", "drives drive_torque, but the system has no "
                                 "Rotor")
        return
    if actuator not in system.valve_inputs:
        raise ParameterError("controller", f"drives {actuator!r}, which the system "
                             f"does not have ({list(system.valve_inputs)})")
    if not system.actuator(actuator).is_dynamic:
        raise ParameterError("controller", f"the valve {actuator!r} needs an Actuator "
                             "with time_constant > 0 to be driven by feedback")


def command_slot(actuator):
    """The kernel's slot of the input a controller commands."""
    return DRIVE_TORQUE_SLOT if actuator == DRIVE_TORQUE else VALVE_INPUTS.index(actuator)
