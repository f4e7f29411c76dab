"""The discharge pipeline as a Krus transmission line (van Helvoirt & de Jager 2007, §3.1).

Sign conventions (Fig. 12 of the paper)
---------------------------------------
The line runs from the compressor end x = 0 (index i) to the plenum end
x = L (index j). Volume flows *entering* the line are positive, so in steady
flow q_j = -q_i and the flow delivered into the plenum is -q_j. The two-port
is causal with inputs ``[q_i, p_j]`` (flow prescribed by the compressor duct,
pressure prescribed by the plenum) and outputs ``[p_i, q_j]``.

Wave variables (Eq. 3) travel between the ends with the delay τ = L/c0:

    Ψ_i = e^{-τs} G(s) (P_j + Z0 Q_j) + H(s) Q_i,   P_i = Z0 Q_i + Ψ_i,
    Φ_j = e^{-τs} G(s) (P_i + Z0 Q_i) + H(s) Q_j,   P_j = Z0 Q_j + Φ_j,

with H = R/(κτs + 1), K = Z0 and G = (s/ω_n + 1)/((s/ω_l + 1)(s/ω_d + 1))
(Eqs. 12-14, Fig. 8; the structure of Hopsan's ``HydraulicHose``).

Units of R
----------
R is the *total* line resistance of Eq. 9, in Pa·s/m³ (steady p_i - p_j = R q_i).
The paper's Table 2 gives Blasius' per-unit-length resistance for velocity,
R' = 0.674 kg/(m³ s) (Eq. 15: Δp/L = R' u); the total is R = R'·L/A, i.e.
146.8 Pa·s/m³ for L = 15.4 m, A = 0.0707 m². Use
:meth:`TransmissionLine.from_blasius` for that form.
"""

import dataclasses
import math
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.optimize import minimize_scalar

from .. import _checks
from ..errors import ConvergenceError
from . import interconnect as _interconnect
from .delay import Delay, pade_tf

__all__ = ["SwitchedCutoff", "TransmissionLine", "blasius_resistance"]

#: Signal names of the two-port, in order.
TWO_PORT_INPUTS = ("q_i", "p_j")
TWO_PORT_OUTPUTS = ("p_i", "q_j")


def blasius_resistance(*, density: float, velocity: float, diameter: float,
                       viscosity: float = 1.81e-5) -> float:
    """Blasius' turbulent resistance per unit length for velocity, Eq. 15.

    R' = 0.1582 Re^{3/4} μ / D², with Re = ρ ``|u|`` D / μ, so that Δp/L = R' u.
    Blasius' law holds for smooth pipes at roughly 4e3 < Re < 1e5.

    Parameters
    ----------
    density : float
        ρ0 in kg/m³.
    velocity : float
        Mean flow velocity u0 in m/s (its magnitude is used).
    diameter : float
        Pipe diameter D in m.
    viscosity : float, default 1.81e-5
        Dynamic viscosity μ in kg/(m s) (air at 20 °C).

    Returns
    -------
    float
        R' in kg/(m³ s). Convert to the total line resistance with R = R'·L/A.

    Examples
    --------
    >>> round(blasius_resistance(density=1.2, velocity=10.0, diameter=0.3), 4)
    0.1037
    """
    rho = _checks.positive("density", density)
    u = abs(_checks.real("velocity", velocity))
    d = _checks.positive("diameter", diameter)
    mu = _checks.positive("viscosity", viscosity)
    reynolds = rho * u * d / mu
    return 0.1582 * reynolds**0.75 * mu / d**2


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
    resistance : float
        Total line resistance R of Eq. 9 in Pa·s/m³, >= 0 (see the module
        notes on units and :meth:`from_blasius`).
    kappa : float, default 1.25
        Numerical constant κ of H and ω_d (dimensionless).
    omega_l : float, optional
        Cut-off of the low-pass in G in rad/s; default 2/τ as in the paper,
        ``math.inf`` removes the low-pass. Stored resolved: after
        ``dataclasses.replace`` of the length or speed of sound, pass it again.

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
    resistance: float
    kappa: float = 1.25
    omega_l: float | None = field(default=None)

    def __post_init__(self):
        for name in ("length", "area", "density", "speed_of_sound", "kappa"):
            object.__setattr__(self, name, _checks.positive(name, getattr(self, name)))
        object.__setattr__(self, "resistance", _checks.nonnegative("resistance", self.resistance))
        omega_l = 2.0 / self.tau if self.omega_l is None else self.omega_l
        object.__setattr__(self, "omega_l", _checks.positive_or_inf("omega_l", omega_l))

    @classmethod
    def from_blasius(cls, *, length: float, area: float, resistance_per_length: float,
                     **kwargs) -> "TransmissionLine":
        """Build from Blasius' per-unit-length resistance R' in kg/(m³ s) (Table 2's form).

        R = R'·L/A in Pa·s/m³; other keyword arguments as for the class.
        """
        r_prime = _checks.nonnegative("resistance_per_length", resistance_per_length)
        length = _checks.positive("length", length)
        area = _checks.positive("area", area)
        return cls(length=length, area=area, resistance=r_prime * length / area, **kwargs)

    @property
    def tau(self) -> float:
        return self.length / self.speed_of_sound

    @property
    def Z0(self) -> float:
        return self.density * self.speed_of_sound / self.area

    @property
    def omega_d(self) -> float:
        return 1.0 / (self.kappa * self.tau)

    @property
    def omega_n(self) -> float:
        return self.omega_d * math.exp(self.resistance / (2.0 * self.Z0))

    # -- the Krus filters (Eqs. 12-14) -------------------------------------------------
    def H(self) -> ct.TransferFunction:
        """H(s) = R/(κτs + 1), Eq. 12, from volume flow (m³/s) to pressure (Pa)."""
        return ct.tf([self.resistance], [self.kappa * self.tau, 1.0])

    def K(self) -> ct.TransferFunction:
        """K(s) = Z0, Eq. 13, in Pa·s/m³."""
        return ct.tf([self.Z0], [1.0])

    def G(self) -> ct.TransferFunction:
        """G(s) = (s/ω_n + 1)/((s/ω_l + 1)(s/ω_d + 1)), Eq. 14 (dimensionless)."""
        den = [1.0 / self.omega_d, 1.0]
        if math.isfinite(self.omega_l):
            den = np.polymul([1.0 / self.omega_l, 1.0], den)
        return ct.tf([1.0 / self.omega_n, 1.0], den)

    def delay(self, order: int) -> ct.TransferFunction:
        """Padé approximant of e^{-τs} of the given order, as a TransferFunction."""
        return pade_tf(self.tau, order)

    # -- the two-port ---------------------------------------------------------------
    def two_port(self, pade_order: int = 8, *, name: str = "line") -> ct.StateSpace:
        """The line as a ``control.StateSpace`` two-port with Padé delays.

        Parameters
        ----------
        pade_order : int, default 8
            Order of each of the two Padé delays (see ``docs/line_model``
            for the error per order).
        name : str, default "line"
            System name; states are named ``<block>_<state>``.

        Returns
        -------
        control.StateSpace
            Inputs ``['q_i', 'p_j']`` (m³/s, Pa), outputs ``['p_i', 'q_j']``
            (Pa, m³/s); DC gain [[R, 1], [-1, 0]].
        """
        _checks.integer("pade_order", pade_order, 1)
        return _interconnect.state_space(self.blocks(), TWO_PORT_INPUTS, TWO_PORT_OUTPUTS,
                                         pade_order=pade_order, name=name)

    def frequency_response(self, omega, model: str = "krus", *,
                           name: str = "line") -> ct.FrequencyResponseData:
        """The two-port's frequency response with exact delays.

        Parameters
        ----------
        omega : array_like
            Angular frequencies in rad/s (>= 0, increasing).
        model : {"krus", "exact"}
            ``"krus"``: the Fig. 8 structure with e^{-τs} exact (no Padé);
            ``"exact"``: the irrational two-port of Eq. 8 with the uniform
            friction factor F(s) = R/(Z0 τ s) + 1 of Eq. 9.

        Returns
        -------
        control.FrequencyResponseData
            2×2, inputs ``['q_i', 'p_j']``, outputs ``['p_i', 'q_j']``.
        """
        omega = _checks.frequencies("omega", omega)
        _checks.choice("model", model, {"krus", "exact"})
        if model == "krus":
            return _interconnect.frequency_response(self.blocks(), TWO_PORT_INPUTS,
                                                    TWO_PORT_OUTPUTS, omega, name=name)
        return ct.frd(self._eq8(omega), omega, inputs=list(TWO_PORT_INPUTS),
                      outputs=list(TWO_PORT_OUTPUTS), name=name)

    def at_pressure(self, p: float, *, gamma: float = 1.4) -> "TransmissionLine":
        """The line at mean pressure ``p`` (Pa): ρ0, c0, R isentropically rescaled.

        With this line's state as reference, p_ref = ρ0 c0²/γ (ideal gas),
        ρ = ρ0 (p/p_ref)^{1/γ}, c = c0 (p/p_ref)^{(γ-1)/(2γ)}, and R ∝ ρ^{3/4}
        (Blasius' law at fixed velocity); ω_l keeps its value of ω_l·τ. This
        is the paper's §4 pressure-dependent line, frozen at one pressure.
        """
        p = _checks.positive("p", p)
        gamma = _checks.positive("gamma", gamma)
        ratio = p / (self.density * self.speed_of_sound**2 / gamma)
        density = self.density * ratio ** (1.0 / gamma)
        speed = self.speed_of_sound * ratio ** ((gamma - 1.0) / (2.0 * gamma))
        tau = self.length / speed
        return dataclasses.replace(
            self, density=density, speed_of_sound=speed,
            resistance=self.resistance * (density / self.density) ** 0.75,
            omega_l=self.omega_l * self.tau / tau)

    def input_impedance(self, omega, model: str = "krus"):
        """p_i/q_i in Pa·s/m³ with the far end at constant pressure (p_j = 0), complex array."""
        return self.frequency_response(omega, model=model).frdata[0, 0]

    def resonances(self, count: int = 3, *, model: str = "krus"):
        """The first ``count`` peak frequencies of ``|p_i/q_i|`` with p_j held constant, in rad/s.

        For a lossless line these are the quarter-wave frequencies (2k+1)π/(2τ);
        losses and the low-pass in G move them down. Peaks are located on a
        grid of 400 points per π/τ and refined by bounded minimisation of
        ``|q_i/p_i|`` to 1e-10 relative.

        Raises
        ------
        ConvergenceError
            If fewer than ``count`` peaks exist below (2 count + 1) π/τ (a heavily
            damped line has no peak left).
        """
        count = _checks.integer("count", count, 1)
        _checks.choice("model", model, {"krus", "exact"})
        omega = np.linspace(0.0, (2 * count + 1) * np.pi / self.tau, 800 * count + 401)
        mag = np.abs(self.input_impedance(omega, model))
        peaks = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] >= mag[2:])) + 1
        if peaks.size < count:
            raise ConvergenceError(
                f"count: only {peaks.size} impedance peaks below {omega[-1]:.4g} rad/s")
        found = []
        for k in peaks[:count]:
            result = minimize_scalar(
                lambda w: 1.0 / abs(self.input_impedance([w], model)[0]),
                bounds=(omega[k - 1], omega[k + 1]), method="bounded",
                options={"xatol": 1e-10 * omega[k]})
            found.append(result.x)
        return np.array(found)

    def _eq8(self, omega):
        """Eq. 8 solved for (p_i, q_j): [[Zc tanh Γ, 1/cosh Γ], [-1/cosh Γ, tanh Γ/Zc]]."""
        resp = np.empty((2, 2, omega.size), dtype=complex)
        resp[:, :, omega == 0] = np.array([[self.resistance, 1.0], [-1.0, 0.0]])[:, :, None]
        s = 1j * omega[omega > 0]
        sqrt_f = np.sqrt(self.resistance / (self.Z0 * self.tau * s) + 1.0)
        gamma = self.tau * s * sqrt_f
        zc = self.Z0 * sqrt_f
        tanh, sech = np.tanh(gamma), 1.0 / np.cosh(gamma)
        resp[:, :, omega > 0] = np.array([[zc * tanh, sech], [-sech, tanh / zc]])
        return resp

    def blocks(self):
        """The named blocks of Fig. 8, for exact interconnection with other linear blocks.

        Static gains and first-order filters as ``control.StateSpace`` and the
        two delays as :class:`~compressor_control.delay.Delay`; the external
        signals are ``q_i``, ``p_j`` (inputs) and ``p_i``, ``q_j`` (outputs).
        Waves and filter states are in Pa, which keeps the realisation well scaled.
        """
        z0 = self.Z0
        blocks = [
            _static([[1.0, z0]], ["p_i", "q_i"], ["c_i"], "wave_i"),   # wave leaving end i
            _static([[1.0, z0]], ["p_j", "q_j"], ["c_j"], "wave_j"),   # wave leaving end j
            Delay(self.tau, "c_i", "c_i_delayed", "delay_ij"),
            Delay(self.tau, "c_j", "c_j_delayed", "delay_ji"),
            *self._g_blocks("c_i_delayed", "g_j", "G_ij"),
            *self._g_blocks("c_j_delayed", "g_i", "G_ji"),
            self._h_block("q_i", "h_i", "H_i"),
            self._h_block("q_j", "h_j", "H_j"),
            # P_i = Z0 Q_i + Ψ_i and Q_j = (P_j - Φ_j)/Z0, with Ψ_i = g_i + h_i, Φ_j = g_j + h_j
            _static([[z0, 1.0, 1.0]], ["q_i", "g_i", "h_i"], ["p_i"], "end_i"),
            _static([[1.0 / z0, -1.0 / z0, -1.0 / z0]], ["p_j", "g_j", "h_j"], ["q_j"], "end_j"),
        ]
        return blocks

    def _g_blocks(self, inp, out, name):
        """G as a low-pass (if ω_l is finite) followed by the lead-lag (s/ω_n + 1)/(s/ω_d + 1)."""
        wd, wn, wl = self.omega_d, self.omega_n, self.omega_l
        blocks = []
        if math.isfinite(wl):
            blocks.append(ct.ss([[-wl]], [[wl]], [[1.0]], [[0.0]], inputs=inp,
                                outputs=f"{out}_lp", states="x", name=f"{name}_lowpass"))
            inp = f"{out}_lp"
        if wn == wd:  # lossless: the lead-lag is exactly 1
            blocks.append(_static([[1.0]], [inp], [out], f"{name}_leadlag"))
        else:
            ratio = wd / wn
            blocks.append(ct.ss([[-wd]], [[wd]], [[1.0 - ratio]], [[ratio]], inputs=inp,
                                outputs=out, states="x", name=f"{name}_leadlag"))
        return blocks

    def _h_block(self, inp, out, name):
        """H = R/(κτs + 1) with its state in Pa; a zero gain when R = 0."""
        if self.resistance == 0.0:
            return _static([[0.0]], [inp], [out], name)
        a = 1.0 / (self.kappa * self.tau)
        return ct.ss([[-a]], [[a * self.resistance]], [[1.0]], [[0.0]], inputs=inp, outputs=out,
                     states="x", name=name)


def _static(gain, inputs, outputs, name):
    """A static gain block with named signals."""
    return ct.ss([], [], [], np.asarray(gain, dtype=float), inputs=inputs, outputs=outputs,
                 name=name)


@dataclass(frozen=True, kw_only=True)
class SwitchedCutoff:
    """ω_l switched by the sign of the line flow (paper §4, Fig. 18), with hysteresis.

    Parameters
    ----------
    positive : float
        ω_l·τ while the flow is positive (the paper: 1.4, i.e. 31.7 rad/s).
    negative : float
        ω_l·τ during reverse flow (the paper: 4.0).
    hysteresis : float, default 0.05
        Half-width of the relay's band in kg/s: switch to ``negative`` when
        ṁ_c < -hysteresis, back to ``positive`` when ṁ_c > +hysteresis, so
        the filter does not chatter around zero flow.
    """

    positive: float
    negative: float
    hysteresis: float = 0.05

    def __post_init__(self):
        _checks.positive("positive", self.positive)
        _checks.positive("negative", self.negative)
        _checks.nonnegative("hysteresis", self.hysteresis)
