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

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import control as ct
import numpy as np

from .. import _checks
from ..components.feedback import FeedbackLaw, _control_line_flows, feedback, feedback_errors
from ..components.interconnect import read_only_copy
from ..errors import ParameterError
from ..model.stability import SurgeLine
from ..signals import MEASUREMENTS, VALVE_INPUTS

__all__ = [
    "MEASUREMENTS",
    "FeedbackController",
    "SurgeControlLine",
    "anti_surge_controller",
    "lead_lag",
    "pi_controller",
    "proportional",
    "state_space_controller",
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
        dp, m = self.table
        return FeedbackLaw(math.inf, 0, 0.0, False, np.zeros((0, 0)), np.zeros((0, 1)),
                           np.zeros((1, 0)), np.zeros((1, 1)), np.zeros(1, dtype=np.int64),
                           np.zeros(1), dp, m)


@dataclass(frozen=True, eq=False)
class FeedbackController:
    """A linear controller u = bias + K (y - setpoint) on one valve command.

    Parameters
    ----------
    system : control.StateSpace or control.TransferFunction
        K in deviation variables: inputs named after measurements in
        :data:`MEASUREMENTS` (SI units), one output named after the valve input
        it drives (``"bleed_opening"``, ``"throttle_opening"``, ``"ccv_opening"``).
    setpoint : mapping of str to float
        y0 for every input (``scl_deviation``: 0 unless given).
    bias : float
        The opening commanded at zero deviation.
    start_time : float, default 0.0
        Before it the valve follows its open-loop command; from it the controller.
    anti_windup : bool, default True
        Stop integrating while the command is outside [0, 1] and pushing further.
    control_line : SurgeControlLine, optional
        Needed for the ``scl_deviation`` measurement.
    """

    system: object
    setpoint: Mapping = field(default_factory=dict)
    bias: float = 0.0
    start_time: float = 0.0
    anti_windup: bool = True
    control_line: SurgeControlLine | None = None

    def __post_init__(self):
        sys = self.system
        if isinstance(sys, ct.LTI) and sys.isdtime(strict=True):  # never read as continuous
            raise ParameterError("system", f"is discrete-time (dt = {sys.dt}): sampled "
                                 "controllers are not simulated yet; give the continuous "
                                 "controller (ct.d2c) or its continuous design")
        if isinstance(sys, ct.TransferFunction):
            sys = ct.ss(sys)
            sys = ct.ss(sys.A, sys.B, sys.C, sys.D, inputs=self.system.input_labels,
                        outputs=self.system.output_labels)
        if not isinstance(sys, ct.StateSpace) or not sys.isctime():
            raise ParameterError("system", "must be a continuous-time StateSpace or "
                                 "TransferFunction")
        sys = read_only_copy(sys)  # the caller's system edited later changes nothing here
        if sys.noutputs != 1:
            raise ParameterError("system", "must have exactly one output (the valve command)")
        if sys.output_labels[0] not in VALVE_INPUTS:
            raise ParameterError("actuator", f"{sys.output_labels[0]!r} is not a valve input "
                                 f"(the controller's output): one of {list(VALVE_INPUTS)}")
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
        _checks.real("bias", self.bias)
        _checks.nonnegative("start_time", self.start_time)
        _checks.boolean("anti_windup", self.anti_windup)
        if self.control_line is not None:
            _checks.instance("control_line", self.control_line, SurgeControlLine)
        object.__setattr__(self, "system", sys)
        object.__setattr__(self, "setpoint", MappingProxyType(setpoint))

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
            or the controller measures ``m_b`` without a bleed valve.
        """
        if self.actuator not in system.valve_inputs:
            raise ParameterError("controller", f"drives {self.actuator!r}, which the system "
                                 f"does not have ({list(system.valve_inputs)})")
        if not system.actuator(self.actuator).is_dynamic:
            raise ParameterError("controller", f"the valve {self.actuator!r} needs an Actuator "
                                 "with time_constant > 0 to be driven by feedback")
        if "m_b" in self.system.input_labels and system.bleed_valve is None:
            raise ParameterError("controller", "measures m_b but the system has no bleed valve")
        return self._law(VALVE_INPUTS.index(self.actuator))

    def _law(self, slot=0):
        K = self.system
        n, m = K.nstates, K.ninputs
        dp, flow = self.control_line.table if self.control_line is not None else (
            np.array([0.0, 1.0]), np.zeros(2))

        def matrix(a, rows, cols):
            return np.ascontiguousarray(np.asarray(a, dtype=float).reshape(rows, cols))

        return FeedbackLaw(float(self.start_time), slot, float(self.bias),
                           bool(self.anti_windup), matrix(K.A, n, n), matrix(K.B, n, m),
                           matrix(K.C, 1, n), matrix(K.D, 1, m),
                           np.array([MEASUREMENTS.index(name) for name in K.input_labels],
                                    dtype=np.int64),
                           np.array([self.setpoint[name] for name in K.input_labels]),
                           np.ascontiguousarray(dp, dtype=float),
                           np.ascontiguousarray(flow, dtype=float))

    def io_system(self, p_ambient: float = 101325.0,
                  name: str = "controller") -> ct.NonlinearIOSystem:
        """The controller as a python-control I/O system in absolute signals.

        Inputs: the measurements (``m_c`` and ``p_c`` for ``scl_deviation``,
        whose Δp_c = p_c - ``p_ambient``); output: the valve command, ``bias``
        before ``start_time`` (in :func:`~compressor_control.simulate`
        the valve follows its open-loop command until then). For
        ``ct.interconnect`` with :meth:`CompressionSystem.nonlinear_system` by
        signal names. It evaluates the same compiled law as the simulator.

        Parameters
        ----------
        p_ambient : float, default 101325.0
            p_1 in Pa, for Δp_c of the surge control line.
        name : str, default "controller"
            The system's name.
        """
        labels = list(self.system.input_labels)
        inputs = [n for n in labels if n != "scl_deviation"]
        if "scl_deviation" in labels:
            inputs += [n for n in ("m_c", "p_c") if n not in inputs]
        p1 = _checks.positive("p_ambient", p_ambient)
        law = self._law()
        n = self.system.nstates
        signals, errors = np.zeros(5), np.zeros(len(labels))

        def evaluate(t, x, u):
            values = dict(zip(inputs, u, strict=True))
            for k, signal in enumerate(MEASUREMENTS[:5]):
                signals[k] = values.get(signal, 0.0)
            feedback_errors(law, signals, signals[1] - p1, errors)
            dx = np.zeros(n)
            command, active = feedback(law, float(t), np.asarray(x, dtype=float), 0, errors,
                                       dx)
            return (command if active else self.bias), dx

        return ct.nlsys((lambda t, x, u, params: evaluate(t, x, u)[1]) if n else None,
                        lambda t, x, u, params: np.array([evaluate(t, x, u)[0]]),
                        inputs=inputs, outputs=[self.actuator], states=n or None, name=name)


def _controller(lti, measurement, actuator, setpoint, bias, **options):
    lti = ct.ss(lti)
    lti = ct.ss(lti.A, lti.B, lti.C, lti.D, inputs=[measurement], outputs=[actuator])
    return FeedbackController(lti, {measurement: setpoint}, bias, **options)


def proportional(gain, *, measurement, actuator, setpoint, bias, **options):
    """u = bias + gain (y - setpoint). Options as for :class:`FeedbackController`.

    Parameters
    ----------
    gain : float
        K, opening per unit of the measurement.
    measurement : str
        The measured output (``"p_2"``, ``"p_c"``, ``"m_c"``, ``"m_t"``, ``"m_b"``).
    actuator : str
        The valve input it drives (``"bleed_opening"``, ...).
    setpoint : float
        y0, in the measurement's SI unit.
    bias : float
        The opening commanded at zero deviation.
    **options
        ``start_time``, ``anti_windup``, as for :class:`FeedbackController`.
    """
    return _controller(ct.ss([], [], [], [[_checks.real("gain", gain)]]), measurement, actuator,
                       setpoint, bias, **options)


def pi_controller(kp, ki, *, measurement, actuator, setpoint, bias, **options):
    """u = bias + kp e + ki ∫e dt, e = y - setpoint (anti-windup by clamping).

    Parameters
    ----------
    kp : float
        Proportional gain, opening per unit of the measurement.
    ki : float
        Integral gain, opening per unit of the measurement and second.
    measurement : str
        The measured output (``"p_2"``, ``"p_c"``, ``"m_c"``, ``"m_t"``, ``"m_b"``).
    actuator : str
        The valve input it drives (``"bleed_opening"``, ...).
    setpoint : float
        y0, in the measurement's SI unit.
    bias : float
        The opening commanded at zero deviation.
    **options
        ``start_time``, ``anti_windup``, as for :class:`FeedbackController`.
    """
    kp, ki = _checks.real("kp", kp), _checks.real("ki", ki)
    return _controller(ct.ss([[0.0]], [[1.0]], [[ki]], [[kp]]), measurement, actuator, setpoint,
                       bias, **options)


def lead_lag(gain, zero, pole, *, measurement, actuator, setpoint, bias, **options):
    """u = bias + gain (s/zero + 1)/(s/pole + 1) e; zero and pole in rad/s (> 0).

    Parameters
    ----------
    gain : float
        The static gain, opening per unit of the measurement.
    zero, pole : float
        In rad/s (> 0).
    measurement : str
        The measured output (``"p_2"``, ``"p_c"``, ``"m_c"``, ``"m_t"``, ``"m_b"``).
    actuator : str
        The valve input it drives (``"bleed_opening"``, ...).
    setpoint : float
        y0, in the measurement's SI unit.
    bias : float
        The opening commanded at zero deviation.
    **options
        ``start_time``, ``anti_windup``, as for :class:`FeedbackController`.
    """
    gain = _checks.real("gain", gain)
    z, p = _checks.positive("zero", zero), _checks.positive("pole", pole)
    return _controller(ct.tf([gain / z, gain], [1.0 / p, 1.0]), measurement, actuator, setpoint,
                       bias, **options)


def state_space_controller(A, B, C, D, *, inputs, actuator, setpoint, bias, **options):
    """A controller from the matrices of its state space: dx/dt = A x + B e, command = bias +
    C x + D e, e the measurements ``inputs`` less their ``setpoint``.

    Parameters
    ----------
    A, B, C, D : array_like
        (n, n), (n, m), (1, n) and (1, m) for n states and m measurements (empty for n = 0).
    inputs : sequence of str
        The m measurements (:data:`MEASUREMENTS`).
    actuator : str
        The valve input driven.
    setpoint : mapping
        Each measurement's set-point.
    bias : float
        The command at zero error.
    **options
        As for :class:`FeedbackController`.

    Raises
    ------
    ParameterError
        Naming the matrix whose shape does not fit the others (``A``, ``B``, ``C``, ``D``).
    """
    inputs = list(inputs)
    A = _checks.frozen_array("A", A)
    n, m = (A.shape[0] if A.size else 0), len(inputs)
    expected = {"A": (n, n), "B": (n, m), "C": (1, n), "D": (1, m)}
    matrices = {}
    for name, value in (("A", A), ("B", B), ("C", C), ("D", D)):
        matrix = np.atleast_2d(_checks.frozen_array(name, value))
        if matrix.size == 0 and 0 in expected[name]:
            matrix = np.zeros(expected[name])  # no states: an empty matrix of any shape
        if matrix.shape != expected[name]:
            raise ParameterError(name, f"must have shape {expected[name]} for {n} states and "
                                 f"{m} measurements {inputs}, got {matrix.shape}")
        matrices[name] = matrix
    system = ct.ss(*matrices.values(), inputs=inputs, outputs=[actuator])
    return FeedbackController(system, setpoint, bias, **options)


def anti_surge_controller(control_line, kp, ki, *, actuator="bleed_opening", **options):
    """The industrial anti-surge PI: opens the valve when the compressor flow falls below the
    surge control line.

    e = ṁ_SCL(Δp_c) - ṁ_c (kg/s, positive left of the line), u = kp e + ki ∫e
    (clamped to [0, 1] with anti-windup): the valve stays shut while the
    operating point is right of the line. Give the valve an
    :class:`~compressor_control.Actuator` with ``opening_rate`` ≫
    ``closing_rate`` for quick-open/slow-close.

    Parameters
    ----------
    control_line : SurgeControlLine
        The surge control line.
    kp : float
        Proportional gain, opening per kg/s of the distance to the line.
    ki : float
        Integral gain, opening per kg.
    actuator : str, default "bleed_opening"
        The valve it drives.
    **options
        ``start_time``, ``anti_windup``, as for :class:`FeedbackController`.
    """
    if not isinstance(control_line, SurgeControlLine):
        raise ParameterError("control_line", "must be a SurgeControlLine")
    return _controller(ct.ss([[0.0]], [[1.0]], [[_checks.real("ki", ki)]],
                             [[_checks.real("kp", kp)]]), "scl_deviation", actuator, 0.0, 0.0,
                       control_line=control_line, **options)
