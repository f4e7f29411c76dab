"""The Greitzer compression system, optionally coupled to a discharge line (§2.2, §3.2).

Greitzer model (Eqs. 1-2), in full dimensions::

    (L_c/A_c) dṁ_c/dt = Δp_c(ṁ_c, N) - (p_c - p_1)
    (V_2/c_2²) dp_2/dt = ṁ_p - ṁ_t(p_2, p_1, y)

Without a line, p_c = p_2 and ṁ_p = ṁ_c. With a line (Figs. 9-12) the duct
prescribes the line's inlet flow q_i = ṁ_c/ρ_2, the plenum prescribes its far
pressure p_j = p_2, the line returns p_c = p_i, and the flow delivered into the
plenum is ṁ_p = -ρ_2 q_j (flows entering the line are positive).

The nonlinear block is the Greitzer part only; the line stays linear. The
linearisation uses the analytic Jacobian of the Greitzer block and
interconnects it exactly with the line (:mod:`compressor_control._interconnect`).
"""

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.optimize import brentq

from . import _checks, _interconnect
from .characteristic import CompressorMap
from .errors import ConvergenceError, ParameterError
from .gas import Gas
from .line import TransmissionLine

__all__ = ["CompressionSystem", "OperatingPoint"]

INPUTS = ("speed", "throttle_opening")
OUTPUTS = ("m_c", "p_c", "p_2", "m_t")


@dataclass(frozen=True)
class OperatingPoint:
    """An equilibrium of a :class:`CompressionSystem`.

    Attributes
    ----------
    speed : float
        Rotor speed N in rev/min.
    throttle_opening : float
        Throttle opening y in [0, 1].
    m_dot : float
        Mass flow through compressor, line and throttle in kg/s.
    p_c, p_2, p_1 : float
        Compressor outlet, plenum and ambient pressures in Pa.
    compressor_slope : float
        a = ∂Δp_c/∂ṁ in Pa/(kg/s).
    throttle_slope : float
        g = ∂ṁ_t/∂p_2 in kg/(s Pa).
    """

    speed: float
    throttle_opening: float
    m_dot: float
    p_c: float
    p_2: float
    p_1: float
    compressor_slope: float
    throttle_slope: float

    @property
    def pressure_rise(self) -> float:
        """Δp_c = p_c - p_1 in Pa."""
        return self.p_c - self.p_1


@dataclass(frozen=True, kw_only=True)
class CompressionSystem:
    """A compressor duct, plenum and throttle (Greitzer), with an optional discharge line.

    Parameters
    ----------
    duct_length : float
        L_c in m.
    duct_area : float
        A_c in m².
    plenum_volume : float
        V_2 in m³.
    sound_speed : float
        c_2, speed of sound in the plenum, in m/s.
    p_ambient : float
        p_1, suction and throttle-exit pressure, in Pa.
    compressor : CompressorMap
        Δp_c(ṁ, N).
    throttle : SquareRootThrottle or IECValve
        Anything with ``mass_flow``, ``flow_derivatives`` and ``upstream_pressure``.
    pipeline : TransmissionLine, optional
        Discharge line between compressor and plenum; ``None`` for the Greitzer model.
    impeller_diameter : float, optional
        Impeller tip diameter in m, for the Greitzer B parameter.
    gas : Gas, optional
        Working fluid (air by default): γ for the pressure-dependent line.
    """

    duct_length: float
    duct_area: float
    plenum_volume: float
    sound_speed: float
    p_ambient: float
    compressor: CompressorMap
    throttle: object
    pipeline: TransmissionLine | None = None
    impeller_diameter: float | None = None
    gas: Gas = field(default_factory=Gas)

    def __post_init__(self):
        for name in ("duct_length", "duct_area", "plenum_volume", "sound_speed", "p_ambient"):
            object.__setattr__(self, name, _checks.positive(name, getattr(self, name)))
        if not isinstance(self.compressor, CompressorMap):
            raise ParameterError("compressor", f"must be a CompressorMap, got {self.compressor!r}")
        for method in ("mass_flow", "flow_derivatives", "upstream_pressure"):
            if not callable(getattr(self.throttle, method, None)):
                raise ParameterError("throttle", f"needs a {method}() method")
        if self.pipeline is not None and not isinstance(self.pipeline, TransmissionLine):
            raise ParameterError("pipeline", "must be a TransmissionLine or None")
        if self.impeller_diameter is not None:
            _checks.positive("impeller_diameter", self.impeller_diameter)

    # -- parameters ---------------------------------------------------------------
    @property
    def helmholtz_frequency(self) -> float:
        """ω_H = c_2 √(A_c/(V_2 L_c)) in rad/s."""
        return self.sound_speed * math.sqrt(
            self.duct_area / (self.plenum_volume * self.duct_length))

    def greitzer_b(self, speed: float) -> float:
        """Greitzer's B = U/(2 ω_H L_c), U = π D N/60 the impeller tip speed."""
        if self.impeller_diameter is None:
            raise ParameterError("impeller_diameter", "is needed for B; give it to the system")
        tip = math.pi * self.impeller_diameter * _checks.positive("speed", speed) / 60.0
        return tip / (2.0 * self.helmholtz_frequency * self.duct_length)

    @property
    def _line_density(self) -> float:
        return self.pipeline.density

    def _line_drop(self, m_dot):
        """Steady pressure drop over the line in Pa at mass flow ``m_dot``."""
        if self.pipeline is None:
            return 0.0 * m_dot
        return self.pipeline.resistance * m_dot / self._line_density

    # -- equilibria ---------------------------------------------------------------
    def equilibrium(self, speed: float, throttle_opening: float) -> OperatingPoint:
        """The operating point at ``speed`` (rev/min) and ``throttle_opening``.

        Solves Δp_c(ṁ) = p_c - p_1, p_c = p_2 + R ṁ/ρ_2 (the line's steady
        drop) and ṁ = ṁ_t(p_2, p_1, y) for p_2 on [p_1, p_1 + max Δp_c], where
        every p_2 gives one ṁ_t. Where the throttle line crosses the
        characteristic more than once, the crossing with the largest flow is
        returned.

        Raises
        ------
        ParameterError
            For a speed outside the map or an opening outside [0, 1].
        ConvergenceError
            If no equilibrium with non-negative flow exists.
        """
        speed = _checks.positive("speed", speed)
        opening = _checks.real("throttle_opening", throttle_opening)
        if not 0.0 <= opening <= 1.0:
            raise ParameterError("throttle_opening", f"must lie in [0, 1], got {opening!r}")
        p1 = self.p_ambient
        peak_flow, _ = self.compressor.peak(speed)
        flows = np.linspace(0.0, 4.0 * peak_flow, 801)
        dp_max = 1.01 * float(np.max(self.compressor.pressure_rise(flows, speed)))

        def residual(p2):
            m = self.throttle.mass_flow(p2, p1, opening)
            return self.compressor.pressure_rise(m, speed) - (p2 - p1) - self._line_drop(m)

        grid = p1 + dp_max * np.linspace(1e-9, 1.0, 401)
        values = residual(grid)
        crossings = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))
        if crossings.size == 0:
            raise ConvergenceError(
                f"no equilibrium at speed {speed:g} rev/min, throttle_opening {opening:g}: the "
                "throttle line does not cross the compressor characteristic")
        k = crossings[-1]
        p2 = brentq(residual, grid[k], grid[k + 1], xtol=1e-10, rtol=1e-14)
        m = float(self.throttle.mass_flow(p2, p1, opening))
        if abs(residual(p2)) > 1e-6 * dp_max:
            raise ConvergenceError(f"equilibrium solve did not converge at speed {speed:g}")
        g = self.throttle.flow_derivatives(p2, p1, opening)[0] if p2 > p1 else math.inf
        return OperatingPoint(speed, opening, m, p2 + float(self._line_drop(m)), p2, p1,
                              float(self.compressor.slope(m, speed)), float(g))

    # -- nonlinear model ----------------------------------------------------------
    def greitzer_block(self) -> ct.NonlinearIOSystem:
        """The nonlinear Greitzer block (Eqs. 1-2) as a ``control.NonlinearIOSystem``.

        States ``['m_c', 'p_2']`` (kg/s, Pa). Without a line: inputs
        ``['speed', 'throttle_opening']``, outputs ``['m_c', 'p_c', 'p_2', 'm_t']``.
        With a line the block also takes ``p_c`` (from the line) and ``m_p``
        (flow delivered into the plenum) as inputs, outputs ``['m_c', 'p_2', 'm_t']``.
        """
        k_duct = self.duct_area / self.duct_length
        k_plenum = self.sound_speed**2 / self.plenum_volume
        p1, cmap, throttle = self.p_ambient, self.compressor, self.throttle
        coupled = self.pipeline is not None

        def rhs(t, x, u, params):
            m_c, p_2 = x
            p_c, m_p = (u[2], u[3]) if coupled else (p_2, m_c)
            m_t = throttle.mass_flow(p_2, p1, u[1])
            return np.array([k_duct * (cmap.pressure_rise(m_c, u[0]) - (p_c - p1)),
                             k_plenum * (m_p - m_t)])

        def out(t, x, u, params):
            m_t = throttle.mass_flow(x[1], p1, u[1])
            if coupled:
                return np.array([x[0], x[1], m_t])
            return np.array([x[0], x[1], x[1], m_t])

        inputs = [*INPUTS, "p_c", "m_p"] if coupled else list(INPUTS)
        outputs = ["m_c", "p_2", "m_t"] if coupled else list(OUTPUTS)
        return ct.nlsys(rhs, out, inputs=inputs, outputs=outputs, states=["m_c", "p_2"],
                        name="greitzer")

    def nonlinear_system(self, pade_order: int = 8):
        """The whole system as a python-control I/O system.

        Inputs ``['speed', 'throttle_opening']`` (rev/min, -), outputs
        ``['m_c', 'p_c', 'p_2', 'm_t']`` (kg/s, Pa, Pa, kg/s). With a line it is
        ``ct.interconnect`` of the Greitzer block and the line two-port with
        Padé delays of ``pade_order``; state order: Greitzer ``m_c, p_2``, then
        the line's states. :meth:`steady_state` gives the consistent initial state.
        """
        greitzer = self.greitzer_block()
        if self.pipeline is None:
            return greitzer
        _checks.integer("pade_order", pade_order, 1)
        rho = self._line_density
        line = self.pipeline.two_port(pade_order=pade_order, name="line")
        return ct.interconnect(
            [greitzer, line],
            connections=[["line.q_i", ("greitzer", "m_c", 1.0 / rho)],
                         ["line.p_j", "greitzer.p_2"],
                         ["greitzer.p_c", "line.p_i"],
                         ["greitzer.m_p", ("line", "q_j", -rho)]],
            inplist=["greitzer.speed", "greitzer.throttle_opening"], inputs=list(INPUTS),
            outlist=["greitzer.m_c", "line.p_i", "greitzer.p_2", "greitzer.m_t"],
            outputs=list(OUTPUTS), name="compression_system")

    def steady_state(self, op: OperatingPoint, pade_order: int = 8) -> np.ndarray:
        """State vector of :meth:`nonlinear_system` at the equilibrium ``op``.

        The line's Padé states are set to their steady values for the constant
        inputs q_i = ṁ/ρ_2, p_j = p_2, so no start-up transient appears.
        """
        greitzer = np.array([op.m_dot, op.p_2])
        if self.pipeline is None:
            return greitzer
        line = self.pipeline.two_port(pade_order=pade_order)
        u = np.array([op.m_dot / self._line_density, op.p_2])
        x_line = -np.linalg.solve(line.A, line.B @ u)
        return np.concatenate([greitzer, x_line])

    # -- linearisation ------------------------------------------------------------
    def _linear_blocks(self, op: OperatingPoint):
        """Analytic Jacobian of the Greitzer block (and the line's blocks), deviation variables."""
        k_duct = self.duct_area / self.duct_length
        k_plenum = self.sound_speed**2 / self.plenum_volume
        a, g = op.compressor_slope, op.throttle_slope
        if not math.isfinite(g):
            raise ParameterError("op", "the throttle has no finite slope at zero pressure drop")
        b_speed = float(self.compressor.speed_derivative(op.m_dot, op.speed))
        g_opening = float(self.throttle.flow_derivatives(op.p_2, self.p_ambient,
                                                         op.throttle_opening)[2])
        coupled = self.pipeline is not None
        # x = [m_c, p_2], u = [speed, opening, (p_c, m_p)]
        A = np.array([[k_duct * a, 0.0 if coupled else -k_duct],
                      [0.0 if coupled else k_plenum, -k_plenum * g]])
        B = np.array([[k_duct * b_speed, 0.0], [0.0, -k_plenum * g_opening]])
        if coupled:
            B = np.hstack([B, [[-k_duct, 0.0], [0.0, k_plenum]]])
        C = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, g]])
        D = np.zeros((3, B.shape[1]))
        D[2, 1] = g_opening
        inputs = [*INPUTS, "p_c", "m_p"] if coupled else list(INPUTS)
        outputs = ["m_c", "p_2", "m_t"]
        if not coupled:
            C, D, outputs = C[[0, 1, 1, 2]], D[[0, 1, 1, 2]], list(OUTPUTS)
        greitzer = ct.ss(A, B, C, D, inputs=inputs, outputs=outputs, states=["m_c", "p_2"],
                         name="greitzer")
        if not coupled:
            return [greitzer]
        rho = self._line_density
        return [greitzer,
                _gain(1.0 / rho, "m_c", "q_i", "to_line"),
                _gain(1.0, "p_2", "p_j", "plenum_end"),
                _gain(1.0, "p_i", "p_c", "compressor_end"),
                _gain(-rho, "q_j", "m_p", "from_line"),
                *self.pipeline.blocks()]

    def linearize(self, op: OperatingPoint, pade_order: int = 8) -> ct.StateSpace:
        """Linearisation around ``op`` as a ``control.StateSpace``.

        Inputs ``['speed', 'throttle_opening']``, outputs ``['m_c', 'p_c', 'p_2',
        'm_t']``, all deviations from ``op``; states ``greitzer_m_c``,
        ``greitzer_p_2`` and the line's (Padé order ``pade_order``).
        """
        blocks = self._linear_blocks(op)
        if self.pipeline is None:
            sys = blocks[0]
            return ct.ss(sys.A, sys.B, sys.C, sys.D, inputs=list(INPUTS), outputs=list(OUTPUTS),
                         states=["greitzer_m_c", "greitzer_p_2"], name="linearized")
        _checks.integer("pade_order", pade_order, 1)
        return _interconnect.state_space(blocks, INPUTS, OUTPUTS, pade_order=pade_order,
                                         name="linearized")

    def frequency_response(self, op: OperatingPoint, omega, *, delay: str = "exact",
                           pade_order: int = 8) -> ct.FrequencyResponseData:
        """Frequency response of the linearisation around ``op``.

        Parameters
        ----------
        op : OperatingPoint
            Linearisation point.
        omega : array_like
            Angular frequencies in rad/s.
        delay : {"exact", "pade"}
            Evaluate the line's delays exactly, or through the Padé model of
            :meth:`linearize`.
        pade_order : int, default 8
            Padé order for ``delay="pade"``.

        Returns
        -------
        control.FrequencyResponseData
            From ``['speed', 'throttle_opening']`` to ``['m_c', 'p_c', 'p_2', 'm_t']``.
        """
        omega = _checks.frequencies("omega", omega)
        _checks.choice("delay", delay, {"exact", "pade"})
        if delay == "pade" or self.pipeline is None:
            sys = self.linearize(op, pade_order=pade_order)
            return ct.frd(sys(1j * omega, squeeze=False), omega, inputs=list(INPUTS),
                          outputs=list(OUTPUTS), name="linearized")
        return _interconnect.frequency_response(self._linear_blocks(op), INPUTS, OUTPUTS, omega,
                                                name="linearized")

    def poles(self, op: OperatingPoint, pade_order: int = 8) -> np.ndarray:
        """Poles of the linearisation around ``op`` in rad/s, sorted by real part (descending)."""
        poles = np.linalg.eigvals(self.linearize(op, pade_order=pade_order).A)
        return poles[np.argsort(-poles.real, kind="stable")]

    def simulate(self, t_final, speed, throttle_opening, *, initial_state=None,
                 output_rate=256.0, max_step=2e-3, pressure_dependent=False,
                 switched_cutoff=None, progress=None) -> ct.TimeResponseData:
        """Time simulation with the line's delays exact (no Padé).

        Parameters
        ----------
        t_final : float
            End time in s.
        speed, throttle_opening : float or callable
            Constants, or functions of time t (s) returning rev/min and [0, 1].
        initial_state : OperatingPoint or array_like, optional
            Default: the equilibrium at ``speed(0)``, ``throttle_opening(0)``
            with every line state and wave history consistent, so no start-up
            transient appears. ``[m_c, p_2]`` starts there with the line in
            steady flow m_c.
        output_rate : float, default 256.0
            Output sampling rate in Hz (the paper's acquisition rate).
        max_step : float, default 2e-3
            Largest integration step in s; the step is τ/N, N >= 8, so that it
            divides the line's delay.
        pressure_dependent : bool, default False
            Paper §4: ρ0, c0 (and Z0, τ, R, the ω's) follow p_c(t).
        switched_cutoff : SwitchedCutoff, optional
            Paper §4: ω_l switched by the sign of the line flow, with hysteresis.
        progress : bool, optional
            Show a progress bar on stderr; default only for runs over 2e6 steps
            on a terminal.

        Returns
        -------
        control.TimeResponseData
            Outputs ``m_c`` (kg/s), ``p_c``, ``p_2`` (Pa), ``m_t`` (throttle
            flow), ``m_p`` (flow into the plenum), and with a line ``omega_l``
            (rad/s); states ``m_c``, ``p_2`` and the line filter states;
            inputs ``speed``, ``throttle_opening``. ``params`` records the step.
        """
        from .simulate import simulate

        return simulate(self, t_final, speed, throttle_opening, initial_state=initial_state,
                        output_rate=output_rate, max_step=max_step,
                        pressure_dependent=pressure_dependent, switched_cutoff=switched_cutoff,
                        progress=progress)

    def surge_line(self, speeds, pade_order: int = 8, **kwargs):
        """The stability boundary over ``speeds``.

        See :func:`compressor_control.stability.surge_line` for the method and options.
        """
        from .stability import surge_line

        return surge_line(self, speeds, pade_order=pade_order, **kwargs)


def _gain(k, inp, out, name):
    return ct.ss([], [], [], [[k]], inputs=inp, outputs=out, name=name)
