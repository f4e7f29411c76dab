"""Surge-controller design on the coupled model: controllers, loop analysis, anti-surge control.

Sign convention: a controller commands a valve opening
``u = bias + K (y - setpoint)`` (K the controller's transfer function), so a
positive gain from the compressor outlet pressure to the bleed valve opens the
valve when the pressure rises. In python-control's negative-feedback terms the
loop transfer function is L = -K G, with G the plant from the valve command to
the measured output.

Stability of a loop around an unstable plant is judged two ways, never by
margins alone (``ct.margin`` ignores open-loop right-half-plane poles): the
closed-loop poles of the Padé model, and the Nyquist criterion on the
exact-delay frequency response with the open-loop unstable poles counted,
Z = P - N (N counter-clockwise encirclements of -1).
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..components.feedback import FeedbackLaw, _control_line_flows, feedback, feedback_errors
from ..errors import ConvergenceError, ParameterError
from ..model.stability import SurgeLine
from ..signals import MEASUREMENTS, VALVE_INPUTS

__all__ = [
    "MEASUREMENTS",
    "FeedbackController",
    "LoopAnalysis",
    "SurgeControlLine",
    "analyse_loop",
    "anti_surge_controller",
    "closed_loop_surge_opening",
    "default_omega",
    "lead_lag",
    "nyquist_encirclements",
    "operating_values",
    "pi_controller",
    "plant",
    "proportional",
    "stable_gain_range",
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
        object.__setattr__(self, "table", (dps, (1.0 + self.margin) * ms))

    def flow(self, pressure_rise):
        """ṁ_SCL in kg/s at compressor pressure rise ``pressure_rise`` (Pa)."""
        dp = np.asarray(pressure_rise, dtype=float)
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
        if isinstance(sys, ct.TransferFunction):
            sys = ct.ss(sys)
            sys = ct.ss(sys.A, sys.B, sys.C, sys.D, inputs=self.system.input_labels,
                        outputs=self.system.output_labels)
        if not isinstance(sys, ct.StateSpace) or not sys.isctime():
            raise ParameterError("system", "must be a continuous-time StateSpace or "
                                 "TransferFunction")
        if sys.noutputs != 1:
            raise ParameterError("system", "must have exactly one output (the valve command)")
        unknown = [name for name in sys.input_labels if name not in MEASUREMENTS]
        if unknown:
            raise ParameterError("system", f"inputs {unknown} are not measurements "
                                 f"{list(MEASUREMENTS)}")
        if "scl_deviation" in sys.input_labels and self.control_line is None:
            raise ParameterError("control_line", "the scl_deviation input needs a "
                                 "SurgeControlLine")
        setpoint = {name: 0.0 for name in sys.input_labels if name == "scl_deviation"}
        setpoint.update(self.setpoint)
        missing = [name for name in sys.input_labels if name not in setpoint]
        if missing:
            raise ParameterError("setpoint", f"no value for {missing}")
        _checks.real("bias", self.bias)
        _checks.nonnegative("start_time", self.start_time)
        object.__setattr__(self, "system", sys)
        object.__setattr__(self, "setpoint", {k: float(setpoint[k]) for k in sys.input_labels})

    @property
    def actuator(self) -> str:
        """The valve input the controller drives."""
        return self.system.output_labels[0]

    def law(self, system) -> FeedbackLaw:
        """The controller's parameters as the compiled law takes them, on ``system``.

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
    """u = bias + gain (y - setpoint). Options as for :class:`FeedbackController`."""
    return _controller(ct.ss([], [], [], [[_checks.real("gain", gain)]]), measurement, actuator,
                       setpoint, bias, **options)


def pi_controller(kp, ki, *, measurement, actuator, setpoint, bias, **options):
    """u = bias + kp e + ki ∫e dt, e = y - setpoint (anti-windup by clamping)."""
    kp, ki = _checks.real("kp", kp), _checks.real("ki", ki)
    return _controller(ct.ss([[0.0]], [[1.0]], [[ki]], [[kp]]), measurement, actuator, setpoint,
                       bias, **options)


def lead_lag(gain, zero, pole, *, measurement, actuator, setpoint, bias, **options):
    """u = bias + gain (s/zero + 1)/(s/pole + 1) e; zero and pole in rad/s (> 0)."""
    gain = _checks.real("gain", gain)
    z, p = _checks.positive("zero", zero), _checks.positive("pole", pole)
    return _controller(ct.tf([gain / z, gain], [1.0 / p, 1.0]), measurement, actuator, setpoint,
                       bias, **options)


def anti_surge_controller(control_line, kp, ki, *, actuator="bleed_opening", **options):
    """The industrial anti-surge PI: opens the valve when the compressor flow falls below the
    surge control line.

    e = ṁ_SCL(Δp_c) - ṁ_c (kg/s, positive left of the line), u = kp e + ki ∫e
    (clamped to [0, 1] with anti-windup): the valve stays shut while the
    operating point is right of the line. Give the valve an
    :class:`~compressor_control.Actuator` with ``opening_rate`` ≫
    ``closing_rate`` for quick-open/slow-close.
    """
    if not isinstance(control_line, SurgeControlLine):
        raise ParameterError("control_line", "must be a SurgeControlLine")
    return _controller(ct.ss([[0.0]], [[1.0]], [[_checks.real("ki", ki)]],
                             [[_checks.real("kp", kp)]]), "scl_deviation", actuator, 0.0, 0.0,
                       control_line=control_line, **options)


# -- design on the linearised plant ------------------------------------------------------------
def plant(system, op, *, actuator, measurement, pade_order=8):
    """The SISO plant from valve command ``actuator`` to output ``measurement`` (Padé model)."""
    if actuator not in system.valve_inputs:
        raise ParameterError("actuator", f"{actuator!r} is not a valve input "
                             f"{list(system.valve_inputs)}")
    if measurement not in system.outputs:
        raise ParameterError("measurement", f"{measurement!r} is not an output "
                             f"{system.outputs}")
    return system.linearize(op, pade_order=pade_order)[measurement, actuator]


def _plant_frd(system, op, omega, actuator, measurement):
    plant(system, op, actuator=actuator, measurement=measurement, pade_order=1)  # validates
    return system.frequency_response(op, omega)[measurement, actuator]


def nyquist_encirclements(loop) -> int:
    """Counter-clockwise encirclements of -1 by L(jω), ω over (-∞, ∞), from an FRD on [0, ω_max].

    The FRD must start at ω = 0 (or close to it, with L real there), be fine
    enough that the phase of 1 + L moves by less than π/4 between points, and
    end where the loop gain is below 0.5 (then the rest of the curve cannot encircle -1).

    Raises
    ------
    ConvergenceError
        If the grid is too coarse, too short, or the curve passes through -1.
    """
    response = np.asarray(loop.frdata).reshape(-1)
    ret = 1.0 + response
    if np.min(np.abs(ret)) < 1e-9:
        raise ConvergenceError("the Nyquist curve passes through -1 (closed-loop pole on jω)")
    phase = np.unwrap(np.angle(ret))
    if np.max(np.abs(np.diff(phase))) > np.pi / 4:
        raise ConvergenceError("omega grid too coarse for the Nyquist count (phase step > π/4)")
    if abs(response[-1]) > 0.5:
        raise ConvergenceError(f"|L| = {abs(response[-1]):.3g} at the last frequency: extend "
                               "omega until |L| < 0.5")
    return round(2.0 * (phase[-1] - phase[0]) / (2.0 * np.pi))


@dataclass(frozen=True, eq=False)
class LoopAnalysis:
    """A feedback loop around a linearised compression system.

    Attributes
    ----------
    open_loop_unstable : int
        P, open-loop poles in the right half-plane (Padé model).
    encirclements : int
        N, counter-clockwise encirclements of -1 by L = -K G with exact delays.
    closed_loop_poles : numpy.ndarray
        Poles of the closed loop (Padé model), sorted by real part, descending.
    gain_margin, phase_margin : float
        From the exact-delay L (``ct.stability_margins``; inf where undefined);
        meaningful only together with the stability verdict.
    crossover : float
        Gain crossover frequency in rad/s (NaN if the loop gain never crosses 1).
    loop : control.FrequencyResponseData
        L(jω) with exact delays.
    """

    open_loop_unstable: int
    encirclements: int
    closed_loop_poles: np.ndarray
    gain_margin: float
    phase_margin: float
    crossover: float
    loop: ct.FrequencyResponseData

    @property
    def nyquist_stable(self) -> bool:
        """Z = P - N = 0: no closed-loop right-half-plane poles (exact delays)."""
        return self.open_loop_unstable - self.encirclements == 0

    @property
    def pole_stable(self) -> bool:
        """All closed-loop poles of the Padé model in the left half-plane."""
        return bool(self.closed_loop_poles[0].real < 0)

    @property
    def stable(self) -> bool:
        """Stable by both verdicts (tests check that the two agree)."""
        return self.nyquist_stable and self.pole_stable


def default_omega(system):
    """0 to 40/τ (or 400 rad/s without a line), 6000 points: fine enough for the Nyquist count."""
    top = 40.0 / system.pipeline.tau if system.pipeline is not None else 400.0
    return np.concatenate([[0.0], np.logspace(-3, np.log10(top), 6000)])


def analyse_loop(system, op, controller, *, omega=None, pade_order=8) -> LoopAnalysis:
    """Stability and margins of ``controller`` around ``system`` linearised at ``op``.

    Parameters
    ----------
    system : CompressionSystem
    op : OperatingPoint
    controller : FeedbackController
        With one measurement input.
    omega : array_like, optional
        Frequencies for the exact-delay loop (default :func:`default_omega`).
    pade_order : int, default 8
        Padé order of the closed-loop pole computation.
    """
    if not isinstance(controller, FeedbackController):
        raise ParameterError("controller", "must be a FeedbackController")
    K = controller.system
    if K.ninputs != 1 or K.input_labels[0] not in system.outputs:
        raise ParameterError("controller", "analyse_loop needs one measured plant output "
                             f"{system.outputs}")
    measurement, actuator = K.input_labels[0], controller.actuator
    omega = default_omega(system) if omega is None else _checks.frequencies("omega", omega)
    G = plant(system, op, actuator=actuator, measurement=measurement, pade_order=pade_order)
    g_frd = _plant_frd(system, op, omega, actuator, measurement)
    k_resp = K(1j * omega, squeeze=False)[0, 0]
    loop = ct.frd(-k_resp * g_frd.frdata[0, 0], omega, name="L")
    closed = ct.feedback(G, ct.ss(K.A, K.B, K.C, K.D), sign=+1)
    poles = np.linalg.eigvals(closed.A)
    poles = poles[np.argsort(-poles.real, kind="stable")]
    p_open = int(np.sum(np.linalg.eigvals(G.A).real > 0))
    gm, pm, wgc = _margins(loop)
    return LoopAnalysis(p_open, nyquist_encirclements(loop), poles, gm, pm, wgc, loop)


def _margins(loop):
    """(gain margin, phase margin, crossover) of an FRD by ct.stability_margins.

    Its warnings for margins that do not exist are silenced: undefined margins
    come back as inf (and the crossover as NaN), which is what we report.
    """
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm, pm, _, _, wgc, _ = ct.stability_margins(loop)
    return float(gm), float(pm), float(wgc)


def _spectral_abscissa(G, gain):
    closed = ct.feedback(G, ct.ss([], [], [], [[gain]]), sign=+1)
    return float(np.max(np.linalg.eigvals(closed.A).real))


def stable_gain_range(system, op, *, actuator, measurement, gains=None, pade_order=8):
    """The interval of proportional gains K (u = K (y - y0)) that stabilise the loop.

    The closed-loop spectral abscissa is scanned over ``gains`` (default: 400
    log-spaced magnitudes from 1e-4 to 1e3 divided by the measurement's value
    at ``op``, both signs) and each edge of the first stable interval is
    solved with Brent's method.

    Returns
    -------
    (float, float)
        Lower and upper gain; the upper one is ``inf`` if still stable at the
        largest scanned gain.

    Raises
    ------
    ConvergenceError
        If no scanned gain stabilises the loop.
    """
    G = plant(system, op, actuator=actuator, measurement=measurement, pade_order=pade_order)
    if gains is None:
        scale = abs(operating_values(op, [measurement])[measurement]) or 1.0
        magnitudes = np.logspace(-4, 3, 400) / scale
        candidates = [sign * magnitudes for sign in (1.0, -1.0)]
    else:
        candidates = [np.asarray(gains, dtype=float)]
    for grid in candidates:
        alpha = np.array([_spectral_abscissa(G, k) for k in grid])
        stable = np.flatnonzero(alpha < 0)
        if stable.size == 0:
            continue
        first = stable[0]
        last = first
        while last + 1 < grid.size and alpha[last + 1] < 0:
            last += 1
        def abscissa(k):
            return _spectral_abscissa(G, k)

        lo = grid[first] if first == 0 else brentq(
            abscissa, grid[first - 1], grid[first], xtol=1e-12 * abs(grid[first]), rtol=1e-10)
        hi = math.copysign(math.inf, grid[last]) if last == grid.size - 1 else brentq(
            abscissa, grid[last], grid[last + 1], xtol=1e-12 * abs(grid[last]), rtol=1e-10)
        return (lo, hi) if abs(lo) <= abs(hi) else (hi, lo)
    raise ConvergenceError("no proportional gain on the grid stabilises the loop")


def operating_values(op, names):
    """The equilibrium values of measured signals ``names`` at ``op`` (set-points)."""
    table = {"m_c": op.m_dot, "p_c": op.p_c, "p_2": op.p_2, "m_t": op.m_dot - op.m_bleed,
             "m_b": op.m_bleed, "scl_deviation": 0.0}
    return {name: table[name] for name in names}


def closed_loop_surge_opening(system, speed, controller, *, openings=None, pade_order=8):
    """The smallest throttle opening at which ``controller`` keeps the linearisation stable.

    Scans openings downwards (default 60 points from 0.5 to 0.02), linearising
    at each equilibrium with the controller's valve at its ``bias`` (the
    set-point does not enter a linearisation), judging stability by the
    closed-loop poles of the Padé model, and solves the boundary by Brent's
    method.

    Returns
    -------
    (float, float, bool)
        (throttle opening, compressor mass flow in kg/s, found): ``found`` is
        False when the loop stays stable down to the last opening of the grid,
        which is then returned.
    """
    grid = np.linspace(0.5, 0.02, 60) if openings is None else np.asarray(openings, dtype=float)
    valve = controller.actuator
    kwargs = {} if valve == "throttle_opening" else {valve: controller.bias}
    K = controller.system
    feedback = ct.ss(K.A, K.B, K.C, K.D)

    def abscissa(y):
        op = system.equilibrium(speed, y, **kwargs)
        G = plant(system, op, actuator=valve, measurement=K.input_labels[0],
                  pade_order=pade_order)
        closed = ct.feedback(G, feedback, sign=+1)
        return float(np.max(np.linalg.eigvals(closed.A).real))

    if abscissa(grid[0]) >= 0:
        raise ConvergenceError(f"unstable already at opening {grid[0]:g}")
    for k in range(1, grid.size):
        if abscissa(grid[k]) >= 0:
            y = brentq(abscissa, grid[k], grid[k - 1], xtol=1e-8)
            return y, system.equilibrium(speed, y, **kwargs).m_dot, True
    return grid[-1], system.equilibrium(speed, grid[-1], **kwargs).m_dot, False
