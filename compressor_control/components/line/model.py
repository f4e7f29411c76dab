"""The discharge pipeline as a Krus transmission line (van Helvoirt & de Jager 2007, §3.1).

Sign conventions (Fig. 12 of the paper)
---------------------------------------
The line runs from the compressor end x = 0 (index i) to the plenum end x = L (index j).
Volume flows *entering* the line are positive, so in steady flow q_j = -q_i and the flow
delivered into the plenum is -q_j. The two-port is causal with inputs ``[q_i, p_j]`` (flow
prescribed by the compressor duct, pressure by the plenum) and outputs ``[p_i, q_j]``.

Wave variables (Eq. 3) travel between the ends with the delay τ = L/c0:

    Ψ_i = e^{-τs} G(s) (P_j + Z0 Q_j) + H(s) Q_i,   P_i = Z0 Q_i + Ψ_i,
    Φ_j = e^{-τs} G(s) (P_i + Z0 Q_i) + H(s) Q_j,   P_j = Z0 Q_j + Φ_j,

with H = R/(κτs + 1), K = Z0 and G = (s/ω_n + 1)/((s/ω_l + 1)(s/ω_d + 1))
(Eqs. 12-14, Fig. 8; the structure of Hopsan's ``HydraulicHose``).

Units of R
----------
R is the *total* line resistance of Eq. 9, in Pa·s/m³ (steady p_i - p_j = R q_i). The paper's
Table 2 gives Blasius' per-unit-length resistance for velocity, R' = 0.674 kg/(m³ s) (Eq. 15:
Δp/L = R' u); the total is R = R'·L/A, i.e. 146.8 Pa·s/m³ for L = 15.4 m, A = 0.0707 m².
Use :meth:`TransmissionLine.from_blasius` for that form; R/Z0 is at most :data:`~.law.MAX_LOSS`.
"""

import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import control as ct
import numpy as np

from ... import _checks
from ...errors import ParameterError
from ...signals import line_states
from .. import interconnect as _interconnect
from ..delay import Delay, checked_order, pade_tf
from ..delay_systems import from_blocks
from ..friction import (
    BLASIUS_TANGENT,
    LinearFriction,
    VardyBrownFriction,
    ZielkeFriction,
    blasius_resistance,
    diameter_of,
)
from .friction_fit import unsteady_filters
from .law import (
    LineLaw,
    LineState,
    arriving,
    checked_resistance,
    end_rates,
    end_size,
    line_body,
    line_state,
    rescaled,
)
from .response import exact_two_port, line_response, resonances

__all__ = ["TransmissionLine", "blasius_resistance"]

#: Signal names of the two-port, in order.
TWO_PORT_INPUTS = ("q_i", "p_j")
TWO_PORT_OUTPUTS = ("p_i", "q_j")


@dataclass(frozen=True, kw_only=True)
class TransmissionLine:
    """A fluid transmission line after Krus et al. (1994), in SI units.

    Parameters
    ----------
    length : float
        L in m.
    area : float
        Cross-sectional area A in m².
    density : float
        Mean density ρ0 in kg/m³.
    speed_of_sound : float
        c0 in m/s.
    resistance : float, optional
        Total steady line resistance R of Eq. 9 in Pa·s/m³, >= 0 (see the module
        notes on units and :meth:`from_blasius`); small signals see the tangent of the
        friction law. Required without ``friction``; with it, default the law's own
        ``steady_resistance``: Poiseuille's for Zielke, the tangent of Blasius' law at the
        mean flow for Vardy–Brown.
    kappa : float, default 1.25
        Numerical constant κ of H and ω_d (dimensionless).
    omega_l : float, optional
        Cut-off of the low-pass in G in rad/s; default 2/τ as in the paper,
        ``math.inf`` removes the low-pass. Stored resolved: after
        ``dataclasses.replace`` of the length or speed of sound, pass it again.
    friction : LinearFriction, ZielkeFriction or VardyBrownFriction, optional
        The friction law. Default (or a ``LinearFriction``) the paper's steady
        resistance. ``ZielkeFriction(viscosity)`` (laminar) or
        ``VardyBrownFriction(viscosity, reynolds)`` (turbulent, about that mean flow) add
        their frequency-dependent friction, realised in the Krus structure as first-order
        lead-lags in G fitted to the law's unsteady resistance
        (:func:`~.friction_fit.unsteady_filters`); the two-port,
        the FRDs, the simulator and ``frequency_response(model="exact")`` (Eq. 8 with the
        law's F(s)) all use it.

    Attributes
    ----------
    tau : float
        Wave travel time L/c0 in s.
    Z0 : float
        Characteristic impedance ρ0 c0 / A in Pa·s/m³.
    omega_d : float
        1/(κτ) in rad/s.
    omega_n : float
        ω_d e^{R/(2 Z0)} in rad/s; the high-frequency gain of G is ω_d/ω_n.

    Examples
    --------
    Table 2 of the paper (R' = 0.674 kg/(m³ s)) with c0 = 348 m/s:

    >>> line = TransmissionLine.from_blasius(length=15.4, area=0.0707, density=1.6,
    ...                                      speed_of_sound=348.0, resistance_per_length=0.674)
    >>> round(line.resistance, 1), round(line.tau * 1e3, 2)
    (146.8, 44.25)
    >>> tp = line.two_port(pade_order=8)
    >>> tp.input_labels, tp.output_labels
    (['q_i', 'p_j'], ['p_i', 'q_j'])
    """

    length: float
    area: float
    density: float
    speed_of_sound: float
    resistance: float | None = None
    kappa: float = 1.25
    omega_l: float | None = field(default=None)
    friction: LinearFriction | ZielkeFriction | VardyBrownFriction | None = None

    def __post_init__(self):
        for name in ("length", "area", "density", "speed_of_sound", "kappa"):
            object.__setattr__(self, name, _checks.positive(name, getattr(self, name)))
        object.__setattr__(self, "_filters", (np.zeros(0), np.zeros(0)))
        self._resolve_friction()
        state = line_state(self.law(), 0.0, math.inf)
        tau = state.tau
        if not isinstance(self.friction, (type(None), LinearFriction)):
            filters = unsteady_filters(self.friction, length=self.length, area=self.area,
                                       density=self.density, z0=state.z0, tau=tau)
            for array in filters:
                array.setflags(write=False)
            object.__setattr__(self, "_filters", filters)
        omega_l = 2.0 / tau if self.omega_l is None else self.omega_l
        object.__setattr__(self, "omega_l", _checks.positive_or_inf("omega_l", omega_l))
        object.__setattr__(self, "_state", line_state(self.law(), 0.0, self.omega_l * tau))

    def _resolve_friction(self):
        """Check the friction law and take the steady resistance from it when not given."""
        law, resistance = self.friction, self.resistance
        if not isinstance(law, (type(None), LinearFriction, ZielkeFriction,
                                VardyBrownFriction)):
            raise ParameterError("friction", "must be LinearFriction, ZielkeFriction or "
                                 f"VardyBrownFriction (steady nonlinear laws need a mean "
                                 f"flow), got {law!r}")
        if isinstance(law, LinearFriction):  # the steady model: stored as its resistance
            if resistance is not None and resistance != law.resistance:
                raise ParameterError("resistance", f"{resistance!r} disagrees with the "
                                     f"friction law's {law.resistance!r}")
            law, resistance = None, law.resistance
            object.__setattr__(self, "friction", None)
        if resistance is None:
            if law is None:
                raise ParameterError("resistance", "is required without a friction law")
            resistance = law.steady_resistance(length=self.length, area=self.area,
                                               density=self.density)
        z0 = self.density * self.speed_of_sound / self.area
        object.__setattr__(self, "resistance", checked_resistance(resistance, z0))

    @property
    def friction_filters(self):
        """(rates a_k in rad/s, resistances β_k in Pa·s/m³) of the unsteady friction's
        lead-lags (empty arrays for steady friction); see
        :func:`~compressor_control.components.line.friction_fit.unsteady_filters`."""
        return self._filters

    def law(self, *, gamma: float = 1.4, pressure_dependent: bool = False) -> LineLaw:
        """The parameters of the compiled line laws (:mod:`~.law`); ``gamma`` and
        ``pressure_dependent`` for the paper's §4 line that follows the pressure.

        Parameters
        ----------
        gamma : float, default 1.4
            Ratio of specific heats of the gas.
        pressure_dependent : bool, default False
            The line follows the pressure (paper §4).
        """
        rates, resistances = self._filters
        z0 = self.density * self.speed_of_sound / self.area
        return LineLaw(density=float(self.density), sound_speed=float(self.speed_of_sound),
                       area=float(self.area), length=float(self.length),
                       resistance=float(self.resistance), kappa=float(self.kappa),
                       gamma=float(gamma), pressure_dependent=bool(pressure_dependent),
                       friction_rates=np.array(rates),  # writable: one kernel type
                       friction_ratios=np.exp(-resistances / (2.0 * z0)))

    @property
    def state(self) -> LineState:
        """The derived parameters (Z0, τ, ω_d, ω_d/ω_n, ω_l, ...) as the kernel uses them."""
        return self._state

    @classmethod
    def from_blasius(cls, *, length: float, area: float, resistance_per_length: float,
                     tangent: bool = False, **kwargs) -> "TransmissionLine":
        """Build from Blasius' per-unit-length resistance R' in kg/(m³ s) (Table 2's form).

        R = R'·L/A in Pa·s/m³, the secant Δp/q of Eq. 15 (the paper's); small signals about
        that flow see the tangent ∂Δp/∂q = 1.75 R'·L/A (Δp ∝ q^1.75).

        Parameters
        ----------
        length : float
            L in m.
        area : float
            A in m².
        resistance_per_length : float
            Table 2's R' in kg/(m³ s).
        tangent : bool, default False
            Take the tangent, 1.75 times the secant, for small-signal use.
        **kwargs
            The class's other parameters (density, speed_of_sound, kappa, omega_l).
        """
        r_prime = _checks.nonnegative("resistance_per_length", resistance_per_length)
        length = _checks.positive("length", length)
        area = _checks.positive("area", area)
        factor = BLASIUS_TANGENT if _checks.boolean("tangent", tangent) else 1.0
        return cls(length=length, area=area, resistance=factor * r_prime * length / area,
                   **kwargs)

    def at_flow(self, q: float) -> "TransmissionLine":
        """The line for small signals about the mean volume flow ``q`` (m³/s).

        Vardy–Brown's friction is taken at the Reynolds number of ``q`` and the resistance
        becomes the tangent of its Blasius steady law there (1.75 times the secant);
        Zielke's laminar friction does not depend on the flow (the line itself is
        returned). The paper's steady resistance (no friction law) is refused: it has no law
        to take a tangent of (:meth:`from_blasius` with ``tangent=True`` gives it for one
        flow).

        Parameters
        ----------
        q : float
            The mean flow in m³/s (its magnitude is used; > 0).
        """
        q = abs(_checks.real("q", q))
        if q == 0.0:
            raise ParameterError("q", "must be non-zero: turbulent friction needs a flow")
        if isinstance(self.friction, ZielkeFriction):
            self.friction.check_regime(q, density=self.density, area=self.area,
                                       where="at_flow")
            return self
        if not isinstance(self.friction, VardyBrownFriction):
            raise ParameterError("friction", "a steady resistance has no flow dependence: "
                                 "give friction=VardyBrownFriction(viscosity, reynolds)")
        law = self.friction
        reynolds = self.density * q / self.area * diameter_of(law, self.area) / law.viscosity
        return dataclasses.replace(self, resistance=None,
                                   friction=dataclasses.replace(law, reynolds=reynolds))

    @property
    def tau(self) -> float:
        return self._state.tau

    @property
    def Z0(self) -> float:
        return self._state.z0

    @property
    def omega_d(self) -> float:
        return self._state.omega_d

    @property
    def omega_n(self) -> float:
        return self._state.omega_d / self._state.ratio

    # -- the Krus filters (Eqs. 12-14) -------------------------------------------------
    def H(self) -> ct.TransferFunction:
        """H(s) = R/(κτs + 1), Eq. 12, from volume flow ``q`` (m³/s) to pressure ``p`` (Pa)."""
        return self._end_filter("H")

    def K(self) -> ct.TransferFunction:
        """K(s) = Z0, Eq. 13, in Pa·s/m³: from volume flow ``q`` to pressure ``p``."""
        return ct.tf([self.Z0], [1.0], inputs="q", outputs="p", name="K")

    def G(self) -> ct.TransferFunction:
        """G(s) = (s/ω_n + 1)/((s/ω_l + 1)(s/ω_d + 1)), Eq. 14 (dimensionless): from the
        delayed wave ``c`` arriving at an end to its pressure part ``psi`` (both Pa); with
        frequency-dependent friction times its lead-lags
        Π_k (e^{-β_k/(2 Z0)} s + a_k)/(s + a_k)."""
        return self._end_filter("G")

    def _end_filter(self, which):
        """G (delayed wave -> ψ) or H (flow -> ψ) of one end, from the compiled end law."""
        st = self._state
        n = end_size(st)

        def end(x, u):  # states (low-pass, lead-lag, H, friction); inputs (wave, flow)
            dx = np.zeros(n)
            end_rates(st, x, 0, u[0], u[1], dx)
            return dx, [arriving(st, x, 0, u[0])[0]]

        A, B, C, D = _interconnect.linear_law_matrices(end, n, 2)
        keep = [2] if which == "H" else [k for k in range(n)
                                         if k != 2 and (self._has_lowpass or k != 0)]
        column = 1 if which == "H" else 0
        sys = ct.ss(A[np.ix_(keep, keep)], B[keep, column:column + 1], C[:, keep],
                    D[:, column:column + 1])
        signals = {"H": ("q", "p"), "G": ("c", "psi")}[which]
        return ct.tf(sys, inputs=signals[0], outputs=signals[1], name=which)

    def _active_states(self):
        """Indices of the filter states a python-control model keeps: all but the low-pass
        states of a line without a low-pass."""
        n = end_size(self._state)
        return [k for k in range(2 * n) if self._has_lowpass or k % n != 0]

    @property
    def min_steps_per_delay(self) -> int:
        """The fewest RK4 steps per delay τ that keep the fastest of H's pole 1/(κτ), G's ω_d,
        the low-pass ω_l and the friction lead-lags stable: rate × h <= 2 (RK4: 2.78)."""
        rates = [1.0 / (self.kappa * self.tau), self.omega_d, *self._filters[0][-1:],
                 *([self.omega_l] if math.isfinite(self.omega_l) else [])]
        return math.ceil(max(rates) * self.tau / 2.0)

    def simulate(self, t_final, q_i=0.0, p_j=0.0, *, timepts=None,
                 steps_per_delay: int = 64) -> ct.TimeResponseData:
        """The line alone in time, with its delays exact, from steady flow at the inputs' t = 0.

        RK4 on the filter states at h = τ/``steps_per_delay`` on the compiled law the
        coupled simulator steps (:mod:`~compressor_control.components.line.response`).

        Parameters
        ----------
        t_final : float or array_like
            End time in s (outputs at every step); or, as python-control's ``T``, the times
            in s (increasing, from t >= 0) at which the outputs are reported (read linearly
            between the steps) and array inputs are given.
        q_i, p_j : float, callable or array_like, default 0.0
            Flow into end i (m³/s) and pressure at end j (Pa): constants, functions of time,
            or samples at the times ``T`` (piecewise linear between them).
        timepts : array_like, optional
            Deprecated (a DeprecationWarning): the times of array inputs with an end time
            ``t_final``; give the times as ``t_final`` instead, as ``simulate`` takes them.
        steps_per_delay : int, default 64
            N >= 4 and >= :attr:`min_steps_per_delay`.

        Returns
        -------
        control.TimeResponseData
            Outputs ``p_i`` (Pa) and ``q_j`` (m³/s) at every step (at ``T`` where given),
            inputs ``q_i``, ``p_j``; ``params["step"]`` is h.

        Examples
        --------
        A flow step into a lossless water line: Joukowsky's jump Z0 ΔQ at once.

        >>> line = TransmissionLine(length=600.0, area=0.00785, density=998.0,
        ...                         speed_of_sound=1200.0, resistance=0.0)
        >>> res = line.simulate(0.2, q_i=lambda t: 0.01 if t > 0 else 0.0)
        >>> round(float(res.outputs[0][-1] / (line.Z0 * 0.01)), 6)
        1.0
        """
        if timepts is not None:
            warnings.warn("timepts is deprecated: give the times (python-control's T) as "
                          "t_final, as simulate takes them", DeprecationWarning, stacklevel=2)
        return line_response(self, t_final, q_i, p_j, timepts=timepts,
                             steps_per_delay=steps_per_delay)

    @property
    def friction_count(self) -> int:
        """The number of friction lead-lags per end (0 for steady friction)."""
        return self._filters[0].size

    @property
    def _has_lowpass(self) -> bool:
        return math.isfinite(self.omega_l)

    def delay(self, order: int) -> ct.TransferFunction:
        """Padé approximant of e^{-τs} of the given order (1 to 20, see
        :func:`~compressor_control.components.delay.pade_tf`), as a TransferFunction.

        Parameters
        ----------
        order : int
            Padé order, 1 to 20.
        """
        return pade_tf(self.tau, order)

    # -- the two-port ---------------------------------------------------------------
    def two_port(self, pade_order: int = 8, *, name: str = "line", delay: str = "pade"):
        """The line as a two-port: a ``control.StateSpace`` with Padé delays, or with
        ``delay="exact"`` a :class:`~compressor_control.delays.DelayStateSpace`.

        Parameters
        ----------
        pade_order : int, default 8
            Order of each of the two Padé delays (see ``docs/line_model``
            for the error per order).
        name : str, default "line"
            System name and prefix of the state names (``line_G_ji_lowpass``, ...,
            ``line_delay_ij_x0``, ...; see :mod:`compressor_control.signals`).
        delay : {"pade", "exact"}, default "pade"
            The delays by Padé approximants, or exact.

        Returns
        -------
        control.StateSpace or DelayStateSpace
            Inputs ``['q_i', 'p_j']`` (m³/s, Pa), outputs ``['p_i', 'q_j']``
            (Pa, m³/s); DC gain [[R, 1], [-1, 0]].
        """
        if _checks.choice("delay", delay, {"pade", "exact"}) == "exact":
            return from_blocks(self.blocks(name), TWO_PORT_INPUTS, TWO_PORT_OUTPUTS, name=name)
        checked_order(pade_order)
        return _interconnect.state_space(self.blocks(name), TWO_PORT_INPUTS, TWO_PORT_OUTPUTS,
                                         pade_order=pade_order, name=name)

    def frequency_response(self, omega, model: str = "krus", *, friction=None,
                           name: str = "line") -> ct.FrequencyResponseData:
        """The two-port's frequency response with exact delays.

        Parameters
        ----------
        omega : array_like
            Angular frequencies in rad/s (>= 0, increasing).
        model : {"krus", "exact"}
            ``"krus"``: the Fig. 8 structure with e^{-τs} exact (no Padé);
            ``"exact"``: the irrational two-port of Eq. 8 with the uniform
            friction factor F(s) = R/(Z0 τ s) + 1 of Eq. 9, or that of the friction law.
        friction : LinearFriction, ZielkeFriction or VardyBrownFriction, optional
            With ``model="exact"``: the friction law whose F(s) Eq. 8 takes
            (:func:`~.friction_fit.friction_factor`: the exact
            laminar line, or Vardy–Brown's turbulent one); default the line's own law.
        name : str, default "line"
            Name of the FRD.

        Returns
        -------
        control.FrequencyResponseData
            2×2, inputs ``['q_i', 'p_j']``, outputs ``['p_i', 'q_j']``.
        """
        omega = _checks.frequencies("omega", omega)
        _checks.choice("model", model, {"krus", "exact"})
        if friction is not None and model != "exact":
            raise ParameterError("friction", 'applies to model="exact"')
        if model == "krus":
            return from_blocks(self.blocks(name), TWO_PORT_INPUTS,
                               TWO_PORT_OUTPUTS).frequency_response(omega, name=name)
        return ct.frd(exact_two_port(self, omega, friction), omega, inputs=list(TWO_PORT_INPUTS),
                      outputs=list(TWO_PORT_OUTPUTS), name=name)

    def at_pressure(self, p: float, *, gamma: float = 1.4) -> "TransmissionLine":
        """The line at mean pressure ``p`` (Pa): ρ0, c0, R isentropically rescaled.

        With this line's state as reference, p_ref = ρ0 c0²/γ (ideal gas),
        ρ = ρ0 (p/p_ref)^{1/γ}, c = c0 (p/p_ref)^{(γ-1)/(2γ)}, and R ∝ ρ^{3/4}
        (Blasius' law at fixed velocity); ω_l keeps its value of ω_l·τ. This
        is the paper's §4 pressure-dependent line, frozen at one pressure (the
        simulator follows p_c(t) with the same law).

        Parameters
        ----------
        p : float
            Mean pressure in Pa.
        gamma : float, default 1.4
            Ratio of specific heats.
        """
        p = _checks.positive("p", p)
        gamma = _checks.positive("gamma", gamma)
        density, speed, resistance = rescaled(self.law(gamma=gamma), p)
        return dataclasses.replace(self, density=density, speed_of_sound=speed,
                                   resistance=resistance,
                                   omega_l=self.omega_l * self.tau * speed / self.length)

    def steady_state(self, q_i: float, p_j: float):
        """The line in steady flow ``q_i`` (m³/s) into end i against pressure ``p_j`` (Pa).

        Solved from the compiled law's DC equations (delays at their DC gain of one).

        Parameters
        ----------
        q_i : float
            Volume flow into end i in m³/s.
        p_j : float
            Pressure at end j in Pa.

        Returns
        -------
        (numpy.ndarray, float, float, float)
            The filter states in the order of :func:`compressor_control.signals.line_states`
            (without a low-pass its states hold the arriving wave), the waves c_i and c_j
            leaving the ends, and p_i.
        """
        q_i, p_j = _checks.real("q_i", q_i), _checks.real("p_j", p_j)
        A, B, C, D = self._body_matrices()
        n = A.shape[0]
        # Unknowns [x, c_i, c_j]; inputs [q_i, p_j, c_j_delayed, c_i_delayed] with the delayed
        # waves equal to the waves at DC.
        lhs = np.zeros((n + 2, n + 2))
        lhs[:n, :n] = A
        lhs[:n, n] = B[:, 3]
        lhs[:n, n + 1] = B[:, 2]
        lhs[n:, :n] = C[2:4]
        lhs[n:, n] = D[2:4, 3]
        lhs[n:, n + 1] = D[2:4, 2]
        lhs[n:, n:] -= np.eye(2)
        rhs = -np.concatenate([B[:, :2] @ [q_i, p_j], D[2:4, :2] @ [q_i, p_j]])
        solution = np.linalg.solve(lhs, rhs)
        x, c_i, c_j = solution[:n], solution[n], solution[n + 1]
        p_i = float(C[0] @ x + D[0] @ [q_i, p_j, c_j, c_i])
        full = np.zeros(2 * end_size(self._state))
        full[self._active_states()] = x
        if not self._has_lowpass:  # the low-pass states hold the arriving wave
            full[0], full[end_size(self._state)] = c_j, c_i
        return full, float(c_i), float(c_j), p_i

    def input_impedance(self, omega, model: str = "krus"):
        """p_i/q_i in Pa·s/m³ with the far end at constant pressure (p_j = 0), complex array.

        Parameters
        ----------
        omega : array_like
            Angular frequencies in rad/s.
        model : {"krus", "exact"}
            As for :meth:`frequency_response`.
        """
        return self.frequency_response(omega, model=model).frdata[0, 0]

    def resonances(self, count: int = 3, *, model: str = "krus"):
        """The first ``count`` peak frequencies of ``|p_i/q_i|`` with p_j held constant, in rad/s.

        For a lossless line these are the quarter-wave frequencies (2k+1)π/(2τ);
        losses and the low-pass in G move them down. Peaks are located on a
        grid of 400 points per π/τ and refined by bounded minimisation of
        ``|q_i/p_i|`` to 1e-10 relative.

        Parameters
        ----------
        count : int, default 3
            How many peaks.
        model : {"krus", "exact"}
            As for :meth:`frequency_response`.

        Raises
        ------
        ConvergenceError
            If fewer than ``count`` peaks exist below (2 count + 1) π/τ (a heavily
            damped line has no peak left).
        """
        return resonances(self, count, model)

    def blocks(self, name: str = "line"):
        """The named blocks of Fig. 8, for exact interconnection with other linear blocks.

        The line between its delays as one ``control.StateSpace`` (the compiled law at unit
        vectors; states ``<name>_G_ji_lowpass`` ... in Pa, see
        :func:`compressor_control.signals.line_states`) and the two delays as
        :class:`~compressor_control.components.delay.Delay`; the external signals are
        ``q_i``, ``p_j`` (inputs) and ``p_i``, ``q_j`` (outputs).

        Parameters
        ----------
        name : str, default "line"
            Prefix of the blocks' and states' names.
        """
        A, B, C, D = self._body_matrices()
        body = ct.ss(A, B, C, D, inputs=["q_i", "p_j", "c_j_delayed", "c_i_delayed"],
                     outputs=["p_i", "q_j", "c_i", "c_j"],
                     states=list(line_states(name, lowpass=self._has_lowpass,
                                             friction=self.friction_count)), name=name)
        return [body, Delay(self.tau, "c_i", "c_i_delayed", f"{name}_delay_ij"),
                Delay(self.tau, "c_j", "c_j_delayed", f"{name}_delay_ji")]

    def _body_matrices(self):
        """(A, B, C, D) of :func:`~.law.line_body` over its active states."""
        st = self._state
        active = self._active_states()
        n = 2 * end_size(st)

        def body(x, u):
            full, dx = np.zeros(n), np.zeros(n)
            full[active] = x
            y = line_body(st, full, u[0], u[1], u[2], u[3], dx)
            return dx[active], np.array(y)

        return _interconnect.linear_law_matrices(body, len(active), 4)
