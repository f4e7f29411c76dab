"""Loop analysis of a surge controller on the linearised, coupled model.

Stability of a loop around an unstable plant is judged two ways, never by
margins alone (``ct.margin`` ignores open-loop right-half-plane poles): the
closed-loop poles of the Padé model, and the Nyquist criterion on the
exact-delay frequency response with the open-loop unstable poles counted,
Z = P - N (N counter-clockwise encirclements of -1).
"""

import warnings
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..errors import ApproximationWarning, ConvergenceError, ParameterError
from ..model import linear
from .controllers import FeedbackController

__all__ = [
    "LoopAnalysis",
    "analyse_loop",
    "closed_loop_surge_opening",
    "default_omega",
    "nyquist_encirclements",
    "operating_values",
    "plant",
    "root_locus",
    "stable_gain_range",
]


def plant(system, op, *, actuator, measurement, pade_order=8):
    """The SISO plant from valve command ``actuator`` to output ``measurement`` (Padé model).

    Parameters
    ----------
    system : CompressionSystem
        The model.
    op : OperatingPoint
        The equilibrium to linearise at.
    actuator : str
        The valve input (``"bleed_opening"``, ...).
    measurement : str
        The output (``"p_2"``, ...).
    pade_order : int, default 8
        Padé order of the line's delays.
    """
    if actuator not in system.valve_inputs:
        raise ParameterError("actuator", f"{actuator!r} is not a valve input "
                             f"{list(system.valve_inputs)}")
    if measurement not in system.outputs:
        raise ParameterError("measurement", f"{measurement!r} is not an output "
                             f"{system.outputs}")
    return system.linearize(op, pade_order=pade_order)[measurement, actuator]


def nyquist_encirclements(loop) -> int:
    """Counter-clockwise encirclements of -1 by L(jω), ω over (-∞, ∞), from an FRD on [0, ω_max].

    The FRD must start at ω = 0 (or close to it, with L real there), be fine
    enough that the phase of 1 + L moves by less than π/4 between points, and
    end where the loop gain is below 0.5 (then the rest of the curve cannot encircle -1).
    For a loop with poles on the imaginary axis (integral action), :func:`analyse_loop`
    counts along a contour indented around them.

    Parameters
    ----------
    loop : control.FrequencyResponseData
        L(jω) on [0, ω_max], SISO.

    Raises
    ------
    ConvergenceError
        If the grid is too coarse, too short, or the curve passes through -1.
    """
    return _winding(np.asarray(loop.frdata).reshape(-1))


def _winding(response):
    """Encirclements of -1 by the closed Nyquist curve whose upper half is ``response``: L
    along the contour from the real axis (L real there) up the imaginary axis."""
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

    Parameters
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
        L(jω) with exact delays, at the frequencies asked for but those of poles on the
        imaginary axis (ω = 0 with integral action).
    indented : numpy.ndarray
        Frequencies ω >= 0 in rad/s of the open-loop poles on the imaginary axis, which the
        Nyquist contour passes on the right by ``indent_radius``; they do not count in P.
    """

    open_loop_unstable: int
    encirclements: int
    closed_loop_poles: np.ndarray
    gain_margin: float
    phase_margin: float
    crossover: float
    loop: ct.FrequencyResponseData
    indented: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self):
        _checks.freeze(self, "closed_loop_poles")
        _checks.freeze(self, "indented")

    def __repr__(self):  # the verdicts and margins; the FRD and poles by size only
        return (f"LoopAnalysis(stable={self.stable}, P={self.open_loop_unstable}, "
                f"N={self.encirclements}, gain_margin={self.gain_margin:.4g}, "
                f"phase_margin={self.phase_margin:.4g}, crossover={self.crossover:.4g}, "
                f"closed_loop_poles=<{self.closed_loop_poles.size}>, "
                f"loop=<FRD at {self.loop.omega.size} frequencies>)")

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
    """1e-3 to 40/τ of the shortest line (or 400 rad/s without one), 6000 log-spaced points:
    fine enough for the Nyquist count (whose contour adds ω = 0 itself). Without ω = 0, so
    that FRD arithmetic with an integrator (``-C_PI * frd``) and ``nyquist_plot`` work.

    Parameters
    ----------
    system : CompressionSystem
        The model.
    """
    top = 40.0 / min(system.delays) if system.delays else 400.0
    return np.logspace(-3, np.log10(top), 6000)


def analyse_loop(system, op, controller, *, omega=None, pade_order=8,
                 indent_radius=1e-6) -> LoopAnalysis:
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
    indent_radius : float, default 1e-6
        Radius in rad/s of the semicircles by which the Nyquist contour passes open-loop
        poles on the imaginary axis (the integrator of a PI at s = 0): a closed-loop pole
        closer than this to one is not counted (the Padé poles still show it).

    Notes
    -----
    P counts the right-half-plane poles of the plant (Padé model) and of the controller;
    poles on the imaginary axis are passed on the right and do not count. N is counted on
    the exact-delay L(s) = -K(s) G(s) along that contour. Margins are taken from ``loop``,
    which leaves out the frequencies of those poles (L is infinite there).
    """
    if not isinstance(controller, FeedbackController):
        raise ParameterError("controller", "must be a FeedbackController")
    K = controller.system
    if K.ninputs != 1 or K.input_labels[0] not in system.outputs:
        raise ParameterError("controller", "analyse_loop needs one measured plant output "
                             f"{system.outputs}")
    measurement, actuator = K.input_labels[0], controller.actuator
    omega = default_omega(system) if omega is None else _checks.frequencies("omega", omega)
    radius = _checks.positive("indent_radius", indent_radius)
    G = plant(system, op, actuator=actuator, measurement=measurement, pade_order=pade_order)
    open_poles = np.concatenate([np.linalg.eigvals(G.A), np.linalg.eigvals(K.A)])
    on_axis = np.abs(open_poles.real) <= 1e-10 * np.maximum(1.0, np.abs(open_poles))
    axis = np.unique(np.round(np.abs(open_poles[on_axis].imag), 12))
    p_open = int(np.sum((open_poles.real > 0) & ~on_axis))
    row, col = system.outputs.index(measurement), system.inputs.index(actuator)

    def loop_gain(s):
        g = linear.transfer_matrix(system, op, s)[row, col]
        return -K(s, squeeze=False)[0, 0] * g

    away = np.all(np.abs(omega[:, None] - axis[None, :]) > radius, axis=1)
    loop = ct.frd(loop_gain(1j * omega[away]), omega[away], name="L")
    closed = ct.feedback(G, ct.ss(K.A, K.B, K.C, K.D), sign=+1)
    poles = np.linalg.eigvals(closed.A)
    poles = poles[np.argsort(-poles.real, kind="stable")]
    gm, pm, wgc = _margins(loop)
    encircled = _winding(loop_gain(_contour(omega, axis, radius)))
    return LoopAnalysis(p_open, encircled, poles, gm, pm, wgc, loop, axis)


def _contour(omega, axis, radius, arc_points=65):
    """The upper half of the Nyquist contour: from the real axis up jω over ``omega``'s
    span, passing each pole jω_k (ω_k in ``axis``) on the right by a semicircle of
    ``radius`` (a quarter circle at s = 0), with log-spaced points approaching each."""
    top = float(omega[-1])
    upward = [np.asarray(omega, dtype=float)]
    for w in axis:  # dense approach to each indentation, where L grows like 1/|s - jω_k|
        near = w + np.geomspace(radius, max(top - w, 2 * radius), 80)[1:]
        upward.append(near)
        if w > radius:
            upward.append(w - np.geomspace(radius, w, 80)[1:])
    w_all = np.unique(np.concatenate(upward))
    w_all = w_all[np.all(np.abs(w_all[:, None] - axis[None, :]) > radius, axis=1)]
    if axis.size == 0 or axis[0] > radius:
        w_all = np.union1d([0.0], w_all)
    pieces, k = [], 0
    for w in axis:
        below = w_all[k:][w_all[k:] < w]
        pieces.append(1j * below)
        k += below.size
        theta = np.linspace(0.0 if w <= radius else -np.pi / 2, np.pi / 2, arc_points)
        pieces.append(1j * w + radius * np.exp(1j * theta))
    pieces.append(1j * w_all[k:])
    return np.concatenate(pieces)


def _margins(loop):
    """(gain margin, phase margin, crossover) of an FRD by ct.stability_margins.

    Its warnings for margins that do not exist are silenced: undefined margins
    come back as inf (and the crossover as NaN), which is what we report.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm, pm, _, _, wgc, _ = ct.stability_margins(loop)
    return float(gm), float(pm), float(wgc)


def _abscissa(G, K, gain):
    """The closed loop's spectral abscissa (largest real part of a pole) with ``gain`` K."""
    closed = ct.feedback(G, gain * K, sign=+1)
    return float(np.max(np.linalg.eigvals(closed.A).real))


def _gain_loop(system, op, controller, actuator, measurement, pade_order):
    """(plant G, controller K as a StateSpace, its name): the P controller u = k (y - y0)
    when no ``controller`` is given."""
    if controller is None:
        if actuator is None or measurement is None:
            raise ParameterError("controller", "give a FeedbackController, or the actuator "
                                 "and measurement of a proportional gain")
        K = ct.ss([], [], [], [[1.0]])
    else:
        if not isinstance(controller, FeedbackController):
            raise ParameterError("controller", "must be a FeedbackController")
        if actuator is not None or measurement is not None:
            raise ParameterError("actuator" if actuator is not None else "measurement",
                                 "is the controller's own; give one or the other")
        if controller.system.ninputs != 1:
            raise ParameterError("controller", "needs one measured plant output")
        actuator, measurement = controller.actuator, controller.system.input_labels[0]
        K = controller.system
        K = ct.ss(K.A, K.B, K.C, K.D)
    G = plant(system, op, actuator=actuator, measurement=measurement, pade_order=pade_order)
    return G, K, measurement


def _gains(gains):
    gains = _checks.frozen_array("gains", gains, ndim=1)
    if gains.size == 0:
        raise ParameterError("gains", "must hold at least one gain")
    return gains


def stable_gain_range(system, op, *, actuator=None, measurement=None, controller=None,
                      gains=None, pade_order=8):
    """The interval of gains k that stabilise the loop u = k K (y - y0).

    K is a proportional gain of 1 (give ``actuator`` and ``measurement``), or any dynamic
    ``controller`` (a :class:`FeedbackController`, whose valve and measurement it takes),
    scaled by k: k = 1 is the controller as designed. The closed-loop spectral abscissa is
    scanned over ``gains`` (default: 400 log-spaced magnitudes, both signs, from 1e-4 to 1e3
    divided by the measurement's value at ``op`` for a proportional gain, from 1e-3 to 1e3
    for a controller) and each edge of the first stable interval is solved with Brent's
    method.

    Parameters
    ----------
    system : CompressionSystem
        The model.
    op : OperatingPoint
        The equilibrium to linearise at.
    actuator, measurement : str, optional
        The valve and the measured output of a proportional gain.
    controller : FeedbackController, optional
        A controller K to scale instead.
    gains : array_like, optional
        The gains k to scan.
    pade_order : int, default 8
        Padé order of the line's delays.

    Returns
    -------
    (float, float)
        Lower and upper gain (0 for the lower one when the open loop is stable; finite:
        where the loop is still stable at an end of the scan, that end, with an
        :class:`ApproximationWarning`).

    Raises
    ------
    ConvergenceError
        If no scanned gain stabilises the loop.
    """
    G, K, measurement = _gain_loop(system, op, controller, actuator, measurement, pade_order)
    if gains is None:
        if controller is None:
            scale = abs(operating_values(op, [measurement])[measurement]) or 1.0
            magnitudes = np.logspace(-4, 3, 400) / scale
        else:
            magnitudes = np.logspace(-3, 3, 400)
        candidates = [sign * magnitudes for sign in (1.0, -1.0)]
    else:
        candidates = [_gains(gains)]
    for grid in candidates:
        alpha = np.array([_abscissa(G, K, k) for k in grid])
        stable = np.flatnonzero(alpha < 0)
        if stable.size == 0:
            continue
        first = stable[0]
        last = first
        while last + 1 < grid.size and alpha[last + 1] < 0:
            last += 1

        def abscissa(k):
            return _abscissa(G, K, k)

        open_stable = first == 0 and abscissa(0.0) < 0  # the range starts at k = 0
        lo = (0.0 if open_stable else grid[first]) if first == 0 else brentq(
            abscissa, grid[first - 1], grid[first], xtol=1e-12 * abs(grid[first]), rtol=1e-10)
        hi = grid[last] if last == grid.size - 1 else brentq(
            abscissa, grid[last], grid[last + 1], xtol=1e-12 * abs(grid[last]), rtol=1e-10)
        for k, edge in ((0, first), (grid.size - 1, last)):
            if edge == k and not (k == 0 and open_stable):  # an edge the scan has not seen
                warnings.warn(ApproximationWarning(
                    f"stable_gain_range: still stable at the scan's end k = {grid[k]:.4g}; the "
                    f"stable range reaches at least that far (give gains to scan further)"),
                    stacklevel=2)
        return (lo, hi) if abs(lo) <= abs(hi) else (hi, lo)
    raise ConvergenceError("no gain on the grid stabilises the loop")


def root_locus(system, op, controller=None, *, actuator=None, measurement=None, gains=None,
               pade_order=8) -> ct.PoleZeroData:
    """Root locus of the loop u = k K (y - y0) around ``system`` linearised at ``op``, from the
    state space: the closed loop's eigenvalues at each gain k.

    python-control's ``root_locus_map`` works on the transfer function, whose coefficients
    for a Padé model of the line span fifty decades; the eigenvalues of the closed-loop
    state matrix stay accurate.

    Parameters
    ----------
    system : CompressionSystem
    op : OperatingPoint
    controller : FeedbackController, optional
        K, scaled by k; or a proportional gain of 1 from ``measurement`` to ``actuator``.
    gains : array_like, optional
        The gains k (either sign); default 0 and 300 log-spaced gains from 1e-2 to 1e2 of the
        gain at which the loop's largest gain, max over ω of abs(K(jω) G(jω)), is 1.
    pade_order : int, default 8
    actuator, measurement : str, optional
        The valve and the measured output of a proportional gain (without ``controller``).

    Returns
    -------
    control.PoleZeroData
        As ``ct.root_locus_map`` returns it: ``poles`` and ``zeros`` of the loop K G,
        ``gains``, ``loci`` (gain index, locus index); ``.plot()`` draws it.
    """
    G, K, _ = _gain_loop(system, op, controller, actuator, measurement, pade_order)
    loop = ct.series(K, G)
    if gains is None:
        omega = default_omega(system)
        peak = np.max(np.abs(loop(1j * omega, squeeze=True)))
        gains = np.concatenate([[0.0], np.geomspace(1e-2, 1e2, 300) / peak])
    gains = _gains(gains)
    loci = np.array([np.linalg.eigvals(ct.feedback(G, k * K, sign=+1).A) for k in gains])
    return ct.PoleZeroData(loop.poles(), loop.zeros(), gains, loci, sysname="L", sys=-loop)


def operating_values(op, names):
    """The equilibrium values of measured signals ``names`` at ``op`` (set-points).

    Parameters
    ----------
    op : OperatingPoint
        The equilibrium.
    names : sequence of str
        Measurements (:data:`~compressor_control.signals.MEASUREMENTS`).
    """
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

    Parameters
    ----------
    system : CompressionSystem
        The model.
    speed : float
        Rotor speed in rev/min.
    controller : FeedbackController
        The controller, with one measured output.
    openings : array_like, optional
        Decreasing throttle openings to scan.
    pade_order : int, default 8
        Padé order of the line's delays.

    Returns
    -------
    (float, float, bool)
        (throttle opening, compressor mass flow in kg/s, found): ``found`` is
        False when the loop stays stable down to the last opening of the grid,
        which is then returned.
    """
    grid = (np.linspace(0.5, 0.02, 60) if openings is None
            else _checks.numbers_array("openings", openings))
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
