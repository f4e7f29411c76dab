"""Loop analysis of a surge controller on the linearised, coupled model.

Stability of a loop around an unstable plant is judged two ways, never by
margins alone (``ct.margin`` ignores open-loop right-half-plane poles): the
closed-loop poles of the Padé model, and the Nyquist criterion on the
exact-delay frequency response with the open-loop unstable poles counted,
Z = P - N (N counter-clockwise encirclements of -1).
"""

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..errors import ConvergenceError, ParameterError
from .controllers import FeedbackController

__all__ = [
    "LoopAnalysis",
    "analyse_loop",
    "closed_loop_surge_opening",
    "default_omega",
    "nyquist_encirclements",
    "operating_values",
    "plant",
    "stable_gain_range",
]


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

    def __post_init__(self):
        _checks.freeze(self, "closed_loop_poles")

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
