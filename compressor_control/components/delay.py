"""Pure time delays e^{-τs}: well-conditioned Padé realisations and exact responses.

All delay handling of the package lives here, so that a future true-delay
object in python-control (``DelayLTI``, upstream PR #1148) changes one module.

python-control's ``ct.ss(ct.tf(*ct.pade(tau, n)))`` gives a companion form
whose entries reach ~1e13 at τ = 0.05 s (upstream #75). The Padé approximant
of e^{-σ} (σ = τs) is the all-pass N(-σ)/N(σ); :func:`pade_ss` realises it as
a cascade of first- and second-order all-pass sections built from the roots
of N, so the entries of A scale as 1/τ with moderate constants.
"""

import math
from dataclasses import dataclass
from functools import lru_cache

import control as ct
import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..errors import ParameterError

__all__ = ["MAX_ORDER", "MAX_TF_ORDER", "Delay", "checked_order", "pade_bandwidth",
           "pade_poles", "pade_ss", "pade_tf"]

#: The highest Padé order of the state-space realisations: up to it they match the exact
#: [n/n] approximant to 1e-13 (tested); beyond it nothing is tested.
MAX_ORDER = 200
#: The highest order of the transfer-function form: its poles, computed by python-control from
#: its polynomial coefficients, are within 1e-6 of the approximant's up to it and lose all
#: accuracy by order 30 (tested) — the state-space form has no such limit.
MAX_TF_ORDER = 20


def checked_order(order, name: str = "pade_order", maximum: int = MAX_ORDER) -> int:
    """``order`` as a Padé order in 1..``maximum``, or a ParameterError naming ``name``.

    Parameters
    ----------
    order : int
        The Padé order asked for.
    name : str, default "pade_order"
        The argument's name, for the error.
    maximum : int, default MAX_ORDER
        The highest order allowed.
    """
    n = _checks.integer(name, order, 1)
    if n > maximum:
        raise ParameterError(name, f"must be <= {maximum}, the highest order this form of "
                                   f"the Padé approximant keeps to double precision, got {n}")
    return n


def pade_poles(order: int) -> np.ndarray:
    """Poles of the [n/n] Padé approximant of e^{-σ}, normalised to τ = 1 (σ = τs).

    The zeros are their mirror images, -poles. Returned sorted by imaginary part.

    The denominator is the reverse Bessel polynomial θ_n(σ/2), so the poles are 2/z for the
    zeros z of the Bessel polynomial y_n: the eigenvalues of the tridiagonal matrix of its
    three-term recurrence y_{k+1} = (2k + 1) x y_k + y_{k-1}. (The roots of the monomial
    coefficients lose all accuracy by order 30 and turn unstable near 80; the approximant
    built from these poles matches the exact one to 1e-13 up to order 200, tested.)

    Parameters
    ----------
    order : int
        Padé order n (1 to :data:`MAX_ORDER`).
    """
    n = checked_order(order, "order")
    recurrence = np.zeros((n, n))
    recurrence[0, 0] = -1.0  # x y_0 = y_1 - y_0 (y_{-1} = y_0 = 1)
    for k in range(1, n):
        recurrence[k, k - 1] = -1.0 / (2 * k + 1)
    for k in range(n - 1):
        recurrence[k, k + 1] = 1.0 / (2 * k + 1) if k else 1.0
    poles = 2.0 / np.linalg.eigvals(recurrence)
    return poles[np.argsort(poles.imag, kind="stable")]


@lru_cache(maxsize=64)
def pade_bandwidth(order: int, tolerance: float = 1e-2) -> float:
    """The largest ωτ up to which the [n/n] Padé approximant P of e^{-τs} is within
    ``tolerance`` of it: abs(P(jω) - e^{-jωτ}) <= tolerance.

    P is an all-pass, so the error is 2 abs(sin(e/2)) with e(x) = x - 2 Σ_k arg(jx - p_k) the
    phase it lacks at x = ωτ (p_k its poles for τ = 1); e grows monotonically (the group
    delay of P, maximally flat at x = 0, falls from τ), so the bound is one root.

    Parameters
    ----------
    order : int
        Padé order n.
    tolerance : float, default 1e-2
        The largest error allowed.

    Examples
    --------
    >>> round(pade_bandwidth(8), 2)   # 1 % up to ωτ = 10.6: 1.7 periods of the delay
    10.62
    """
    order = checked_order(order, "order")
    tolerance = _checks.positive("tolerance", tolerance)
    poles = pade_poles(order)
    target = 2.0 * math.asin(min(tolerance, 2.0) / 2.0)

    def excess(x):
        return x - 2.0 * float(np.sum(np.angle(1j * x - poles))) - target

    return float(brentq(excess, 0.0, order * math.pi + target + 1.0, xtol=1e-12, rtol=1e-12))


def pade_tf(tau: float, order: int) -> ct.TransferFunction:
    """[n/n] Padé approximant of e^{-τs} as a ``control.TransferFunction``.

    Built from the poles p_k of :func:`pade_poles`: Π (-s - p_k/τ)/(s - p_k/τ).
    It equals ``control.pade(tau, order)`` (tested) but is formed from
    factors, not from the wide-ranging Taylor coefficients.

    Parameters
    ----------
    tau : float
        Delay in s, > 0.
    order : int
        Padé order n, 1 to :data:`MAX_TF_ORDER` (numerator and denominator degree); use
        :func:`pade_ss` for higher orders.
    """
    tau = _checks.positive("tau", tau)
    poles = pade_poles(checked_order(order, "order", MAX_TF_ORDER)) / tau
    gain = (-1.0) ** len(poles)
    return ct.tf(ct.zpk(-poles, poles, gain))


def pade_ss(tau: float, order: int, *, inputs="u", outputs="y", name=None,
            states=None) -> ct.StateSpace:
    """Well-conditioned state-space Padé approximant of e^{-τs}.

    A cascade of all-pass sections, one per real pole and one per complex pair,
    each in real modal form with the gain split evenly between B and C. Every
    entry of A·τ is independent of τ and of the size of the normalised poles
    (``|p_k|`` <= 21.4 at order 12): max|A|·τ is 343 at order 12, against ~1e13 for
    the companion form at τ = 0.05 s.

    Parameters
    ----------
    tau : float
        Delay in s, > 0.
    order : int
        Padé order, 1 to :data:`MAX_ORDER`.
    inputs, outputs, name, states
        Signal and system names passed to ``control.ss``.

    Returns
    -------
    control.StateSpace
        SISO system with ``order`` states; D = (-1)^order.

    Examples
    --------
    >>> sys = pade_ss(0.05, 8)
    >>> bool(abs(sys(0.0) - 1.0) < 1e-12)
    True
    """
    tau = _checks.positive("tau", tau)
    poles = pade_poles(order)
    sections = []
    for p in poles:
        if abs(p.imag) < 1e-12 * abs(p):
            sections.append(_first_order_allpass(p.real / tau))
        elif p.imag > 0:
            sections.append(_second_order_allpass(p.real / tau, p.imag / tau))
    A, B, C, D = sections[0]
    for a2, b2, c2, d2 in sections[1:]:
        A, B, C, D = _series(A, B, C, D, a2, b2, c2, d2)
    if states is None:
        states = [f"x{k}" for k in range(A.shape[0])]
    kwargs = {"name": name} if name is not None else {}
    return ct.ss(A, B, C, D, inputs=inputs, outputs=outputs, states=states, **kwargs)


def _first_order_allpass(p):
    """(-s - p)/(s - p) = -1 + (-2p)/(s - p), p < 0, with B = C balanced."""
    g = np.sqrt(-2.0 * p)
    return np.array([[p]]), np.array([[g]]), np.array([[g]]), np.array([[-1.0]])


def _second_order_allpass(a, w):
    """(s² + 2as + a² + w²)/(s² - 2as + a² + w²) for the pole pair a ± jw, a < 0.

    Equals 1 + 4as / ((s - a)² + w²). With A = [[a, w], [-w, a]] (modal form),
    C adj(sI - A) B = (C·B) s - a (C·B) + w (c1 b2 - c2 b1), so C·B = 4a and
    c1 b2 - c2 b1 = 4a²/w; |B| = |C| splits the gain evenly between them.
    """
    A = np.array([[a, w], [-w, a]])
    r = np.hypot(a, w)
    g = np.sqrt(4.0 * -a * r / w)
    angle = np.arctan2(-a, -w)
    B = g * np.array([[np.cos(angle)], [np.sin(angle)]])
    C = g * np.array([[1.0, 0.0]])
    return A, B, C, np.array([[1.0]])


def _series(a1, b1, c1, d1, a2, b2, c2, d2):
    """State-space matrices of system 2 after system 1 (y = S2 S1 u)."""
    n1, n2 = a1.shape[0], a2.shape[0]
    A = np.block([[a1, np.zeros((n1, n2))], [b2 @ c1, a2]])
    B = np.vstack([b1, b2 @ d1])
    C = np.hstack([d2 @ c1, c2])
    return A, B, C, d2 @ d1


@dataclass(frozen=True)
class Delay:
    """A named pure delay block e^{-τs} from signal ``input`` to signal ``output``.

    Interconnections (see :mod:`compressor_control._interconnect`) evaluate it
    exactly in the frequency domain and replace it by :func:`pade_ss` for a
    state-space model.

    Parameters
    ----------
    tau : float
        Delay in s, > 0.
    input, output : str
        Signal names.
    name : str
        Block name; the Padé states are named ``<name>_x0``, ``<name>_x1``, ...
    """

    tau: float
    input: str
    output: str
    name: str

    def __post_init__(self):
        _checks.positive("tau", self.tau)

    def response(self, s):
        """Exact e^{-τs} at the complex frequencies ``s`` (rad/s).

        Parameters
        ----------
        s : array_like
            Complex frequencies in rad/s.
        """
        return np.exp(-self.tau * np.asarray(s))

    def pade(self, order: int) -> ct.StateSpace:
        """The block as a :func:`pade_ss` realisation with the block's signal names: one
        object per delay and order, its matrices read-only (a linearisation asks for it at
        every operating point; building it was a sixth of the linearisation's time).

        Parameters
        ----------
        order : int
            Padé order.
        """
        return _pade_block(self, order)


@lru_cache(maxsize=256)
def _pade_block(delay, order):
    block = pade_ss(delay.tau, order, inputs=delay.input, outputs=delay.output,
                    name=delay.name, states=[f"{delay.name}_x{k}" for k in range(order)])
    for matrix in (block.A, block.B, block.C, block.D):
        matrix.setflags(write=False)
    return block
