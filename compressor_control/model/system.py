"""The Greitzer compression system, optionally coupled to a discharge line (§2.2, §3.2).

Greitzer model (Eqs. 1-2), in full dimensions::

    (L_c/A_c) dṁ_c/dt = Δp_c(ṁ_c, N) - Δp_ccv(ṁ_c, u_ccv) - (p_c - p_1)
    (V_2/c_2²) dp_2/dt = ṁ_p - ṁ_t(p_2, p_1, y)

Without a line, p_c = p_2 and ṁ_p = ṁ_c - ṁ_b. With a line (Figs. 9-12) the
duct prescribes the line's inlet flow q_i = (ṁ_c - ṁ_b)/ρ_2, the plenum
prescribes its far pressure p_j = p_2, the line returns p_c = p_i, and the
flow delivered into the plenum is ṁ_p = -ρ_2 q_j (flows entering the line are
positive). ṁ_b is the optional blow-off (bleed) valve at the compressor outlet,
Δp_ccv the optional close-coupled valve in series with the compressor.

The nonlinear block is the Greitzer part only; the line stays linear. The
linearisation uses the analytic Jacobian of the Greitzer block and
interconnects it exactly with the line (:mod:`compressor_control._interconnect`).
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..components import interconnect as _interconnect
from ..components.actuators import VALVE_INPUTS, Actuator
from ..components.characteristic import CompressorMap
from ..components.gas import Gas
from ..components.line import TransmissionLine
from ..components.valves import SquareRootThrottle
from ..errors import ConvergenceError, ParameterError

__all__ = ["CompressionSystem", "OperatingPoint"]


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
        Compressor mass flow in kg/s (through line and throttle too, less ``m_bleed``).
    p_c, p_2, p_1 : float
        Compressor outlet, plenum and ambient pressures in Pa.
    compressor_slope : float
        a = ∂Δp_c/∂ṁ in Pa/(kg/s).
    throttle_slope : float
        g = ∂ṁ_t/∂p_2 in kg/(s Pa).
    bleed_opening, ccv_opening : float
        Openings of the bleed and close-coupled valves (where the system has them).
    m_bleed : float
        Bleed mass flow in kg/s.
    """

    speed: float
    throttle_opening: float
    m_dot: float
    p_c: float
    p_2: float
    p_1: float
    compressor_slope: float
    throttle_slope: float
    bleed_opening: float = 0.0
    ccv_opening: float = 1.0
    m_bleed: float = 0.0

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
    bleed_valve : SquareRootThrottle or IECValve, optional
        Blow-off valve from the compressor outlet (p_c) to ambient; adds the
        input ``bleed_opening`` and the output ``m_b``.
    close_coupled_valve : SquareRootThrottle, optional
        Valve in series with the compressor (its loss Δp_ccv is subtracted from
        Δp_c); adds the input ``ccv_opening`` (> 0).
    actuators : mapping of str to Actuator, optional
        Dynamics per valve input (``"throttle_opening"``, ``"bleed_opening"``,
        ``"ccv_opening"``); inputs without an entry act at once.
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
    bleed_valve: object | None = None
    close_coupled_valve: SquareRootThrottle | None = None
    actuators: Mapping = field(default_factory=dict)

    def __post_init__(self):
        for name in ("duct_length", "duct_area", "plenum_volume", "sound_speed", "p_ambient"):
            object.__setattr__(self, name, _checks.positive(name, getattr(self, name)))
        if not isinstance(self.compressor, CompressorMap):
            raise ParameterError("compressor", f"must be a CompressorMap, got {self.compressor!r}")
        for name in ("throttle", "bleed_valve"):
            valve = getattr(self, name)
            if valve is None and name == "bleed_valve":
                continue
            for method in ("mass_flow", "flow_derivatives", "upstream_pressure"):
                if not callable(getattr(valve, method, None)):
                    raise ParameterError(name, f"needs a {method}() method")
        if self.close_coupled_valve is not None and not isinstance(self.close_coupled_valve,
                                                                   SquareRootThrottle):
            raise ParameterError("close_coupled_valve", "must be a SquareRootThrottle or None")
        if self.pipeline is not None and not isinstance(self.pipeline, TransmissionLine):
            raise ParameterError("pipeline", "must be a TransmissionLine or None")
        if self.impeller_diameter is not None:
            _checks.positive("impeller_diameter", self.impeller_diameter)
        for name, actuator in self.actuators.items():
            if name not in self.valve_inputs:
                raise ParameterError("actuators", f"{name!r} is not a valve input of this "
                                     f"system ({list(self.valve_inputs)})")
            if not isinstance(actuator, Actuator):
                raise ParameterError("actuators", f"{name!r} must map to an Actuator")
        object.__setattr__(self, "actuators", dict(self.actuators))

    # -- signals and parameters ---------------------------------------------------------
    @property
    def valve_inputs(self) -> tuple:
        """The valve inputs this system has, in order."""
        present = (True, self.bleed_valve is not None, self.close_coupled_valve is not None)
        return tuple(name for name, yes in zip(VALVE_INPUTS, present, strict=True) if yes)

    @property
    def inputs(self) -> list:
        """Input names of :meth:`nonlinear_system` and :meth:`linearize`."""
        return ["speed", *self.valve_inputs]

    @property
    def outputs(self) -> list:
        """Output names of :meth:`nonlinear_system` and :meth:`linearize`."""
        return ["m_c", "p_c", "p_2", "m_t", *(["m_b"] if self.bleed_valve is not None else [])]

    def actuator(self, name: str) -> Actuator:
        """The actuator of valve input ``name`` (an instantaneous one if none was given)."""
        return self.actuators.get(name, Actuator())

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

    def _ccv_drop(self, m_dot, opening):
        if self.close_coupled_valve is None:
            return 0.0 * m_dot
        return self.close_coupled_valve.pressure_drop(m_dot, opening)

    def _bleed_flow(self, p_c, opening):
        if self.bleed_valve is None:
            return 0.0 * p_c
        return self.bleed_valve.mass_flow(p_c, self.p_ambient, opening)

    # -- equilibria -----------------------------------------------------------------------
    def equilibrium(self, speed: float, throttle_opening: float, *, bleed_opening: float = 0.0,
                    ccv_opening: float = 1.0) -> OperatingPoint:
        """The operating point at ``speed`` (rev/min) and the valve openings.

        For each plenum pressure p_2 the throttle passes ṁ_t(p_2), the line
        drops R ṁ_t/ρ_2 so p_c = p_2 + R ṁ_t/ρ_2, the bleed takes ṁ_b(p_c) and
        the compressor delivers ṁ_c = ṁ_t + ṁ_b; the equilibrium is where
        Δp_c(ṁ_c) - Δp_ccv(ṁ_c) = p_c - p_1, solved for p_2 on
        [p_1, p_1 + max Δp_c]. Where the load line crosses the characteristic
        more than once, the crossing with the largest flow is returned.

        Raises
        ------
        ParameterError
            For a speed outside the map or an opening outside [0, 1].
        ConvergenceError
            If no equilibrium with non-negative flow exists.
        """
        speed = _checks.positive("speed", speed)
        openings = {}
        for name, value in (("throttle_opening", throttle_opening),
                            ("bleed_opening", bleed_opening), ("ccv_opening", ccv_opening)):
            value = _checks.real(name, value)
            if not 0.0 <= value <= 1.0:
                raise ParameterError(name, f"must lie in [0, 1], got {value!r}")
            openings[name] = value
        y, y_b, y_c = openings.values()
        p1 = self.p_ambient
        peak_flow, _ = self.compressor.peak(speed)
        flows = np.linspace(0.0, 4.0 * peak_flow, 801)
        dp_max = 1.01 * float(np.max(self.compressor.pressure_rise(flows, speed)))

        def state(p2):
            m_t = self.throttle.mass_flow(p2, p1, y)
            p_c = p2 + self._line_drop(m_t)
            return m_t, p_c, m_t + self._bleed_flow(p_c, y_b)

        def residual(p2):
            _, p_c, m_c = state(p2)
            return (self.compressor.pressure_rise(m_c, speed) - self._ccv_drop(m_c, y_c)
                    - (p_c - p1))

        grid = p1 + dp_max * np.linspace(1e-9, 1.0, 401)
        values = residual(grid)
        crossings = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))
        if crossings.size == 0:
            raise ConvergenceError(
                f"no equilibrium at speed {speed:g} rev/min, throttle_opening {y:g}: the "
                "load line does not cross the compressor characteristic")
        k = crossings[-1]
        p2 = brentq(residual, grid[k], grid[k + 1], xtol=1e-10, rtol=1e-14)
        if abs(residual(p2)) > 1e-6 * dp_max:
            raise ConvergenceError(f"equilibrium solve did not converge at speed {speed:g}")
        m_t, p_c, m_c = (float(v) for v in state(p2))
        g = self.throttle.flow_derivatives(p2, p1, y)[0] if p2 > p1 else math.inf
        return OperatingPoint(speed, y, m_c, p_c, p2, p1, float(self.compressor.slope(m_c, speed)),
                              float(g), y_b, y_c, m_c - m_t)

    # -- nonlinear model ------------------------------------------------------------------
    def _outlet(self, m_c, psi, inlet_impedance, bleed_opening):
        """(p_c, ṁ_b) at the compressor outlet, where the line's inlet sees ṁ_c - ṁ_b.

        Solves p_c = ψ + Z (ṁ_c - ṁ_b(p_c))/ρ by Newton's method (monotone in p_c);
        without a bleed valve the solution is explicit.
        """
        k = inlet_impedance / self._line_density
        p = psi + k * m_c
        if self.bleed_valve is None:
            return p, 0.0
        for _ in range(20):
            m_b = self._bleed_flow(p, bleed_opening)
            slope = self.bleed_valve.flow_derivatives(p, self.p_ambient, bleed_opening)[0] \
                if p > self.p_ambient else 0.0
            step = (p - psi - k * (m_c - m_b)) / (1.0 + k * slope)
            p -= step
            if abs(step) < 1e-10 * abs(p):
                return p, float(self._bleed_flow(p, bleed_opening))
        raise ConvergenceError("the compressor-outlet junction (bleed valve) did not converge")

    def greitzer_block(self, inlet_impedance: float | None = None) -> ct.NonlinearIOSystem:
        """The nonlinear Greitzer block (Eqs. 1-2) as a ``control.NonlinearIOSystem``.

        States ``['m_c', 'p_2']`` (kg/s, Pa); inputs ``speed`` and the valve
        positions ``<valve>_actual``. Without a line the outputs are
        :attr:`outputs`. With a line the block also takes ``psi_i`` (the line's
        inlet pressure less its instantaneous part Z q_i, Z = ``inlet_impedance``)
        and ``m_p`` (flow delivered into the plenum), and outputs ``q_i`` for the
        line as well; it solves the outlet junction with the bleed valve itself.
        """
        k_duct = self.duct_area / self.duct_length
        k_plenum = self.sound_speed**2 / self.plenum_volume
        p1, cmap, throttle = self.p_ambient, self.compressor, self.throttle
        coupled = self.pipeline is not None
        valves = self.valve_inputs
        slot = {name: 1 + k for k, name in enumerate(valves)}
        n_in = 1 + len(valves)

        def openings(u):
            y_b = u[slot["bleed_opening"]] if "bleed_opening" in slot else 0.0
            y_c = u[slot["ccv_opening"]] if "ccv_opening" in slot else 1.0
            return u[1], y_b, y_c

        def algebraic(x, u):
            m_c, p_2 = x
            y, y_b, y_c = openings(u)
            if coupled:
                p_c, m_b = self._outlet(m_c, u[n_in], inlet_impedance, y_b)
            else:
                p_c, m_b = p_2, float(self._bleed_flow(p_2, y_b))
            return p_c, m_b, throttle.mass_flow(p_2, p1, y), y_c

        def rhs(t, x, u, params):
            m_c = x[0]
            p_c, m_b, m_t, y_c = algebraic(x, u)
            m_p = u[n_in + 1] if coupled else m_c - m_b
            rise = cmap.pressure_rise(m_c, u[0]) - self._ccv_drop(m_c, y_c)
            return np.array([k_duct * (rise - (p_c - p1)), k_plenum * (m_p - m_t)])

        def out(t, x, u, params):
            p_c, m_b, m_t, _ = algebraic(x, u)
            values = [x[0], p_c, x[1], m_t, *([m_b] if self.bleed_valve is not None else [])]
            if coupled:
                values.append((x[0] - m_b) / self._line_density)
            return np.array(values)

        inputs = ["speed", *(f"{name}_actual" for name in valves)]
        outputs = list(self.outputs)
        if coupled:
            inputs += ["psi_i", "m_p"]
            outputs.append("q_i")
        return ct.nlsys(rhs, out, inputs=inputs, outputs=outputs, states=["m_c", "p_2"],
                        name="greitzer")

    def nonlinear_system(self, pade_order: int = 8):
        """The whole system as a python-control I/O system.

        Inputs :attr:`inputs` (``speed`` in rev/min, then the valve openings),
        outputs :attr:`outputs` (``m_c``, ``p_c``, ``p_2``, ``m_t`` and ``m_b``
        with a bleed valve; kg/s and Pa). ``ct.interconnect`` of the actuators,
        the Greitzer block and — with a line — the line two-port with Padé delays
        of ``pade_order``, whose inlet feedthrough is moved into the Greitzer
        block so that the bleed junction has no algebraic loop. States: the
        Greitzer block's ``m_c, p_2``, the line's, then the actuators';
        :meth:`steady_state` gives the consistent initial state.
        """
        valves = self.valve_inputs
        actuators = [self.actuator(name).nonlinear_block(name) for name in valves]
        blocks, connections = [], []
        if self.pipeline is not None:
            _checks.integer("pade_order", pade_order, 1)
            line, z_ii = _split_inlet(self.pipeline.two_port(pade_order=pade_order, name="line"))
            greitzer = self.greitzer_block(inlet_impedance=z_ii)
            rho = self._line_density
            blocks = [greitzer, line]
            connections = [["line.q_i", "greitzer.q_i"], ["line.p_j", "greitzer.p_2"],
                           ["greitzer.psi_i", "line.psi_i"],
                           ["greitzer.m_p", ("line", "q_j", -rho)]]
        else:
            blocks = [self.greitzer_block()]
        connections += [[f"greitzer.{name}_actual", f"{name}_actuator.{name}_actual"]
                        for name in valves]
        return ct.interconnect(
            [*blocks, *actuators], connections=connections,
            inplist=["greitzer.speed", *(f"{name}_actuator.{name}" for name in valves)],
            inputs=self.inputs, outlist=[f"greitzer.{name}" for name in self.outputs],
            outputs=self.outputs, name="compression_system")

    def steady_state(self, op: OperatingPoint, pade_order: int = 8) -> np.ndarray:
        """State vector of :meth:`nonlinear_system` at the equilibrium ``op``.

        The line's Padé states are set to their steady values for the constant
        inputs q_i = (ṁ - ṁ_b)/ρ_2, p_j = p_2, and dynamic actuators to their
        openings, so no start-up transient appears.
        """
        parts = [np.array([op.m_dot, op.p_2])]
        if self.pipeline is not None:
            line = self.pipeline.two_port(pade_order=pade_order)
            u = np.array([(op.m_dot - op.m_bleed) / self._line_density, op.p_2])
            parts.append(-np.linalg.solve(line.A, line.B @ u))
        positions = {"throttle_opening": op.throttle_opening, "bleed_opening": op.bleed_opening,
                     "ccv_opening": op.ccv_opening}
        parts += [np.array([positions[name]]) for name in self.valve_inputs
                  if self.actuator(name).is_dynamic]
        return np.concatenate(parts)

    # -- linearisation --------------------------------------------------------------------
    def _linear_blocks(self, op: OperatingPoint):
        """Analytic Jacobian blocks of the Greitzer part, actuators, valves and line."""
        k_duct = self.duct_area / self.duct_length
        k_plenum = self.sound_speed**2 / self.plenum_volume
        a, g = op.compressor_slope, op.throttle_slope
        if not math.isfinite(g):
            raise ParameterError("op", "the throttle has no finite slope at zero pressure drop")
        b_speed = float(self.compressor.speed_derivative(op.m_dot, op.speed))
        g_opening = float(self.throttle.flow_derivatives(op.p_2, self.p_ambient,
                                                         op.throttle_opening)[2])
        c_m = c_u = 0.0
        if self.close_coupled_valve is not None:
            c_m, c_u = self.close_coupled_valve.pressure_drop_derivatives(op.m_dot, op.ccv_opening)
        valves = self.valve_inputs
        # Core: x = [m_c, p_2]; u = [speed, throttle, (ccv), p_c, m_p]; y = [m_c, p_2, m_t].
        core_inputs = ["speed", "throttle_opening_actual",
                       *(["ccv_opening_actual"] if "ccv_opening" in valves else []), "p_c", "m_p"]
        B = np.zeros((2, len(core_inputs)))
        B[0, 0], B[1, 1] = k_duct * b_speed, -k_plenum * g_opening
        if "ccv_opening" in valves:
            B[0, 2] = -k_duct * c_u
        B[0, -2], B[1, -1] = -k_duct, k_plenum
        D = np.zeros((3, len(core_inputs)))
        D[2, 1] = g_opening
        core = ct.ss([[k_duct * (a - c_m), 0.0], [0.0, -k_plenum * g]], B,
                     [[1.0, 0.0], [0.0, 1.0], [0.0, g]], D, inputs=core_inputs,
                     outputs=["m_c", "p_2", "m_t"], states=["m_c", "p_2"], name="greitzer")
        blocks = [core, *(self.actuator(name).linear_block(name) for name in valves)]
        if self.bleed_valve is not None:
            b_p, _, b_u = (float(v) for v in self.bleed_valve.flow_derivatives(
                op.p_c, self.p_ambient, op.bleed_opening)) if op.p_c > self.p_ambient else (
                0.0, 0.0, 0.0)
            blocks.append(_static([[b_p, b_u]], ["p_c", "bleed_opening_actual"], ["m_b"],
                                  "bleed"))
        bleed = ["m_b"] if self.bleed_valve is not None else []
        if self.pipeline is None:
            blocks += [_static([[1.0]], ["p_2"], ["p_c"], "compressor_end"),
                       _static([[1.0, *(-1.0 for _ in bleed)]], ["m_c", *bleed], ["m_p"],
                               "plenum_inflow")]
            return blocks
        rho = self._line_density
        return [*blocks,
                _static([[1.0 / rho, *(-1.0 / rho for _ in bleed)]], ["m_c", *bleed], ["q_i"],
                        "to_line"),
                _static([[1.0]], ["p_2"], ["p_j"], "plenum_end"),
                _static([[1.0]], ["p_i"], ["p_c"], "compressor_end"),
                _static([[-rho]], ["q_j"], ["m_p"], "from_line"),
                *self.pipeline.blocks()]

    def linearize(self, op: OperatingPoint, pade_order: int = 8) -> ct.StateSpace:
        """Linearisation around ``op`` as a ``control.StateSpace``.

        Inputs :attr:`inputs`, outputs :attr:`outputs`, all deviations from
        ``op``; states ``greitzer_m_c``, ``greitzer_p_2``, the actuator lags'
        and the line's (Padé order ``pade_order``).
        """
        _checks.integer("pade_order", pade_order, 1)
        return _interconnect.state_space(self._linear_blocks(op), self.inputs, self.outputs,
                                         pade_order=pade_order, name="linearized")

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
            From :attr:`inputs` to :attr:`outputs`.
        """
        omega = _checks.frequencies("omega", omega)
        _checks.choice("delay", delay, {"exact", "pade"})
        if delay == "pade":
            sys = self.linearize(op, pade_order=pade_order)
            return ct.frd(sys(1j * omega, squeeze=False), omega, inputs=self.inputs,
                          outputs=self.outputs, name="linearized")
        return _interconnect.frequency_response(self._linear_blocks(op), self.inputs,
                                                self.outputs, omega, name="linearized")

    def poles(self, op: OperatingPoint, pade_order: int = 8) -> np.ndarray:
        """Poles of the linearisation around ``op`` in rad/s, sorted by real part (descending)."""
        poles = np.linalg.eigvals(self.linearize(op, pade_order=pade_order).A)
        return poles[np.argsort(-poles.real, kind="stable")]

    def simulate(self, t_final, speed, throttle_opening, **options) -> ct.TimeResponseData:
        """Time simulation with the line's delays exact (no Padé).

        See :func:`compressor_control.simulate.simulate` for the options
        (``initial_state``, ``output_rate``, ``max_step``, ``bleed_opening``,
        ``ccv_opening``, ``controller``, ``pressure_dependent``,
        ``switched_cutoff``, ``progress``).
        """
        from ..simulation.simulate import simulate

        return simulate(self, t_final, speed, throttle_opening, **options)

    def surge_line(self, speeds, pade_order: int = 8, **kwargs):
        """The stability boundary over ``speeds``.

        See :func:`compressor_control.stability.surge_line` for the method and options.
        """
        from .stability import surge_line

        return surge_line(self, speeds, pade_order=pade_order, **kwargs)


def _static(gain, inputs, outputs, name):
    return ct.ss([], [], [], np.asarray(gain, dtype=float), inputs=inputs, outputs=outputs,
                 name=name)


def _split_inlet(two_port):
    """The two-port with output ψ_i = p_i - Z q_i instead of p_i, and Z = ∂p_i/∂q_i at s → ∞."""
    z = float(two_port.D[0, 0])
    D = two_port.D.copy()
    D[0, 0] = 0.0
    line = ct.ss(two_port.A, two_port.B, two_port.C, D, inputs=two_port.input_labels,
                 outputs=["psi_i", "q_j"], states=two_port.state_labels, name="line")
    return line, z
