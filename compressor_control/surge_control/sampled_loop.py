"""Loop analysis of a sampled surge controller: the plant as the controller sees it.

A controller sampled every T seconds whose command reaches the valve a computation delay
d = m T + δ (0 <= δ < T) after each sample sees the plant through a zero-order hold: over
[t_k, t_k+1) the valve command is u[k-m-1] until t_k + δ and u[k-m] after it, so that

    x[k+1] = Φ x[k] + Γ_a u[k-m-1] + Γ_b u[k-m],   y[k] = C x[k],

Φ = exp(A T), Γ_b = ∫_0^(T-δ) exp(A σ) dσ B, Γ_a = exp(A (T-δ)) ∫_0^δ exp(A σ) dσ B (the
sampling of a system with a time delay, Åström & Wittenmark, *Computer-Controlled
Systems*, ch. 2), the past commands kept as states. This is exact for the plant (A, B, C): the
Padé-linearised compression system, whose discretisation converges to the exact line's as
the Padé order grows (checked against the aliasing sum of the exact-delay frequency
response in the tests). The closed loop is stable when every eigenvalue of its transition
matrix lies inside the unit circle; ``ln max|z| / T`` is the continuous loop's spectral
abscissa counterpart, so the gain scans of :mod:`.loop` run on it unchanged.
"""

import math
import warnings
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.linalg import expm

from .. import _checks
from ..errors import ApproximationWarning, ParameterError

__all__ = ["SampledLoopAnalysis", "discretize"]

#: The Padé order of the line's delays in a sampled loop, and the lower one its verdict is
#: checked against.
SAMPLED_PADE_ORDER, CHECK_PADE_ORDER = 16, 8


def hold_integrals(A, B, t):
    """(exp(A t), ∫_0^t exp(A σ) dσ B) from one matrix exponential of the block matrix
    [[A, B], [0, 0]] t (Van Loan)."""
    n, m = A.shape[0], B.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    E = expm(block * t)
    return E[:n, :n], E[:n, n:]


def discretize(G, sample_time, computation_delay=0.0, antialias=0.0):
    """The continuous SISO plant ``G`` (strictly proper) as a controller sampling every
    ``sample_time`` seconds with its command held from ``computation_delay`` after each
    sample sees it: a discrete ``control.StateSpace`` (dt = ``sample_time``) whose states
    are G's, then the commands u[k-1], ..., u[k-q] still acting.

    Parameters
    ----------
    G : control.StateSpace
        Continuous, one input, one output, D = 0.
    sample_time : float
        T in s (> 0).
    computation_delay : float, default 0.0
        d in s (>= 0): any length, whole samples and a fraction.
    antialias : float, default 0.0
        The time constant in s of a first-order low-pass on the measurement before it is
        sampled (0: none): G seen through 1/(antialias s + 1).

    Raises
    ------
    ParameterError
        ``G`` not continuous, SISO and strictly proper (a feedthrough would make the sample
        see the command it causes).
    """
    T = _checks.positive("sample_time", sample_time)
    d = _checks.nonnegative("computation_delay", computation_delay)
    if not (isinstance(G, ct.StateSpace) and G.isctime() and G.ninputs == G.noutputs == 1):
        raise ParameterError("G", "must be a continuous SISO control.StateSpace")
    if np.any(np.asarray(G.D) != 0.0):
        raise ParameterError("G", "must be strictly proper (D = 0): give the valve an "
                             "Actuator with a lag")
    if _checks.nonnegative("antialias", antialias) > 0.0:
        lowpass = ct.ss([[-1.0 / antialias]], [[1.0 / antialias]], [[1.0]], [[0.0]])
        G = ct.ss(ct.series(G, lowpass), inputs=G.input_labels, outputs=G.output_labels,
                  states=[*G.state_labels, "antialias"], name=G.name)
    whole = math.floor(d / T + 1e-12)
    frac = max(d - whole * T, 0.0)
    if frac <= 1e-12 * T:
        frac = 0.0
    A, B, C = np.asarray(G.A), np.asarray(G.B), np.asarray(G.C)
    n = A.shape[0]
    Phi = hold_integrals(A, B, T)[0]
    E_rest, Gamma_b = hold_integrals(A, B, T - frac)  # u[k-whole] over the last T - δ
    Gamma_a = E_rest @ hold_integrals(A, B, frac)[1]  # u[k-whole-1] over the first δ
    q = whole + (1 if frac > 0.0 else 0)  # past commands still acting
    Ad = np.zeros((n + q, n + q))
    Bd = np.zeros((n + q, 1))
    Ad[:n, :n] = Phi
    # u[k-whole] (the current command when whole = 0) through Γ_b, u[k-whole-1] through Γ_a.
    if whole == 0:
        Bd[:n] = Gamma_b
    else:
        Ad[:n, n + whole - 1:n + whole] = Gamma_b
    if frac > 0.0:
        Ad[:n, n + q - 1:n + q] += Gamma_a
    if q:
        Bd[n, 0] = 1.0  # w_1[k+1] = u[k]; w_(j+1)[k+1] = w_j[k]
        for j in range(1, q):
            Ad[n + j, n + j - 1] = 1.0
    Cd = np.hstack([C, np.zeros((1, q))])
    states = list(G.state_labels) + [f"command_{j}" for j in range(1, q + 1)]
    return ct.ss(Ad, Bd, Cd, np.zeros((1, 1)), T, inputs=G.input_labels,
                 outputs=G.output_labels, states=states, name=f"{G.name}_sampled")


def abscissa(G, K, gain=1.0):
    """The closed loop u = gain K y around G: its spectral abscissa (continuous), or for a
    sampled loop ln max|z| / T, the same measure of growth (negative: stable)."""
    closed = ct.feedback(G, gain * K, sign=+1)
    eigenvalues = np.linalg.eigvals(closed.A)
    if G.isctime():
        return float(np.max(eigenvalues.real))
    radius = float(np.max(np.abs(eigenvalues))) if eigenvalues.size else 0.0
    return math.log(radius) / G.dt if radius > 0.0 else -math.inf


@dataclass(frozen=True, eq=False)
class SampledLoopAnalysis:
    """A sampled controller's loop around a linearised compression system.

    Parameters
    ----------
    sample_time : float
        T in s.
    computation_delay : float
        d in s, from a sample to its command at the valve.
    closed_loop_poles : numpy.ndarray
        Eigenvalues z of the closed loop's transition matrix (Padé order ``pade_order``),
        largest modulus first.
    check_poles : numpy.ndarray
        The same at the lower Padé order ``check_order``.
    pade_order, check_order : int
        The Padé orders of the line's delays.
    loop : control.FrequencyResponseData
        L(e^{jωT}) = -K(z) G(z) on the unit circle, ω up to the Nyquist frequency π/T.
    """

    sample_time: float
    computation_delay: float
    closed_loop_poles: np.ndarray
    check_poles: np.ndarray
    pade_order: int
    check_order: int
    loop: ct.FrequencyResponseData = field(repr=False)

    def __post_init__(self):
        _checks.freeze(self, "closed_loop_poles")
        _checks.freeze(self, "check_poles")

    @property
    def spectral_radius(self) -> float:
        """max abs(z) of the closed loop: < 1 is stable."""
        return float(np.abs(self.closed_loop_poles[0]))

    @property
    def verdicts(self) -> dict:
        """The verdict at each Padé order."""
        return {f"z-poles (Padé-{self.pade_order})": self.spectral_radius < 1.0,
                f"z-poles (Padé-{self.check_order})": bool(np.abs(self.check_poles[0]) < 1.0)}

    @property
    def stable(self) -> bool:
        """Every closed-loop eigenvalue inside the unit circle (Padé order ``pade_order``)."""
        return self.spectral_radius < 1.0

    @property
    def disagreeing(self) -> tuple:
        """The verdicts that differ from the one at ``pade_order``."""
        return tuple(name for name, verdict in self.verdicts.items()
                     if verdict != self.stable)


def _sorted(z):
    return z[np.argsort(-np.abs(z), kind="stable")]


def analyse_sampled_loop(G_of_order, controller, omega_points=2000) -> SampledLoopAnalysis:
    """:class:`SampledLoopAnalysis` of a sampled ``controller``; ``G_of_order(n)`` gives the
    continuous plant with Padé order n (strictly proper: the valve's actuator lag)."""
    K = controller.system
    T, d = controller.sample_time, controller.computation_delay
    Kd = ct.ss(K.A, K.B, K.C, K.D, T)
    poles, plants = {}, {}
    for order in (SAMPLED_PADE_ORDER, CHECK_PADE_ORDER):
        plants[order] = discretize(G_of_order(order), T, d, controller.antialias)
        poles[order] = _sorted(np.linalg.eigvals(ct.feedback(plants[order], Kd, sign=+1).A))
    omega = np.linspace(0.0, math.pi / T, omega_points + 1)[1:]  # z = 1 left out (a PI)
    Gd = plants[SAMPLED_PADE_ORDER]
    loop = ct.frd(-(Kd(np.exp(1j * omega * T)) * Gd(np.exp(1j * omega * T))), omega,
                  name="L")
    result = SampledLoopAnalysis(T, d, poles[SAMPLED_PADE_ORDER], poles[CHECK_PADE_ORDER],
                                 SAMPLED_PADE_ORDER, CHECK_PADE_ORDER, loop)
    if result.disagreeing:
        warnings.warn(ApproximationWarning(
            f"analyse_loop: the sampled loop's verdicts disagree {result.verdicts}: the "
            "spectral radius is within the Padé error of 1"), stacklevel=3)
    return result
