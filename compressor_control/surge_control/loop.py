"""Loop analysis of a surge controller on the linearised, coupled model.

Stability of a loop around an unstable plant is never judged by margins alone
(``ct.margin`` ignores open-loop right-half-plane poles). With ``delay="exact"`` (the
default) it is the closed loop's characteristic roots with the line's delays exact
(:mod:`.delay_loop`); :func:`analyse_loop` puts beside them the closed-loop poles of the
Padé model and the Nyquist criterion on the exact-delay frequency response with the
open-loop unstable poles counted, Z = P - N (N counter-clockwise encirclements of -1),
and says which verdicts disagree.
"""

import warnings
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..errors import ApproximationWarning, ConvergenceError, ParameterError
from . import delay_loop, sampled_loop
from .controllers import FeedbackController
from .sampled_loop import abscissa as _abscissa

#: How the line's delays enter a loop analysis.
DELAY_MODELS = ("exact", "pade")

__all__ = [
    "LoopAnalysis",
    "analyse_loop",
    "closed_loop_surge_opening",
    "default_omega",
    "nyquist_encirclements",
    "operating_values",
    "plant",
]


def plant(system, op, *, actuator, measurement, pade_order=8, delay="pade"):
    """The SISO plant from valve command ``actuator`` to output ``measurement``: the Padé
    model (a ``control.StateSpace``), or with ``delay="exact"`` a
    :class:`~compressor_control.delays.DelayStateSpace`.

    Parameters
    ----------
    system : CompressionSystem
        The model.
    op : OperatingPoint
        The equilibrium to linearise at.
    actuator : str
        The valve input (``"bleed_opening"``, ...), or a free rotor's ``"drive_torque"``.
    measurement : str
        The output (``"p_2"``, ...).
    pade_order : int, default 8
        Padé order of the line's delays.
    delay : {"pade", "exact"}, default "pade"
        The delays as Padé forms or exact.
    """
    delay = _checks.choice("delay", delay, DELAY_MODELS)
    if actuator not in system.valve_inputs and not (actuator == "drive_torque"
                                                    and system.rotor is not None):
        raise ParameterError("actuator", f"{actuator!r} is not a valve input "
                             f"{list(system.valve_inputs)} (or a rotor's drive_torque)")
    if measurement not in system.outputs:
        raise ParameterError("measurement", f"{measurement!r} is not an output "
                             f"{system.outputs}")
    if delay == "exact":
        return system.linearize(op, delay="exact")[measurement, actuator]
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
    delay : {"exact", "pade"}
        Whether the exact characteristic roots were computed.
    exact_roots : numpy.ndarray
        The closed loop's characteristic roots with the delays exact, rightmost first, in
        the default region of :meth:`DelayStateSpace.poles
        <compressor_control.delays.DelayStateSpace.poles>` (empty for ``delay="pade"``).
    exact_stable : bool
        Every characteristic root in Re s < 0 (checked against the argument principle);
        False for ``delay="pade"``, where it is not a verdict.
    """

    open_loop_unstable: int
    encirclements: int
    closed_loop_poles: np.ndarray
    gain_margin: float
    phase_margin: float
    crossover: float
    loop: ct.FrequencyResponseData
    indented: np.ndarray = field(default_factory=lambda: np.zeros(0))
    delay: str = "pade"
    exact_roots: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=complex))
    exact_stable: bool = False

    def __post_init__(self):
        _checks.freeze(self, "closed_loop_poles")
        _checks.freeze(self, "indented")
        _checks.freeze(self, "exact_roots")

    def __repr__(self):  # the verdicts and margins; the FRD and poles by size only
        return (f"LoopAnalysis(stable={self.stable}, verdicts={self.verdicts}, "
                f"P={self.open_loop_unstable}, N={self.encirclements}, "
                f"gain_margin={self.gain_margin:.4g}, phase_margin={self.phase_margin:.4g}, "
                f"crossover={self.crossover:.4g}, "
                f"exact_roots=<{self.exact_roots.size}>, "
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
    def verdicts(self) -> dict:
        """Each method's verdict by name: "exact roots" (with ``delay="exact"``), "Nyquist"
        (exact delays, Z = P - N) and "Padé poles"."""
        out = {"exact roots": self.exact_stable} if self.delay == "exact" else {}
        return {**out, "Nyquist": self.nyquist_stable, "Padé poles": self.pole_stable}

    @property
    def stable(self) -> bool:
        """The exact roots' verdict; for ``delay="pade"``, stable by both others."""
        if self.delay == "exact":
            return self.exact_stable
        return self.nyquist_stable and self.pole_stable

    @property
    def disagreeing(self) -> tuple:
        """The verdicts that differ from the exact one ("exact roots", else "Nyquist")."""
        reference = self.verdicts["exact roots" if self.delay == "exact" else "Nyquist"]
        return tuple(name for name, verdict in self.verdicts.items() if verdict != reference)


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
                 indent_radius=1e-6, delay="exact"):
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
    delay : {"exact", "pade"}, default "exact"
        With "exact", the closed loop's characteristic roots with the delays exact are
        computed and decide ``stable``; an :class:`ApproximationWarning` names the verdicts
        that disagree with them.

    Notes
    -----
    P counts the right-half-plane poles of the plant (Padé model) and of the controller;
    poles on the imaginary axis are passed on the right and do not count. N is counted on
    the exact-delay L(s) = -K(s) G(s) along that contour. Margins are taken from ``loop``,
    which leaves out the frequencies of those poles (L is infinite there).

    A sampled controller (``dt`` > 0) gets a
    :class:`~compressor_control.surge_control.SampledLoopAnalysis` instead: the eigenvalues
    z of the closed loop with the plant as the controller sees it (zero-order hold,
    computation delay; Padé orders 16 and 8 of the line, an :class:`ApproximationWarning`
    if their verdicts disagree); ``omega``, ``pade_order`` and ``delay`` do not apply.
    """
    if not isinstance(controller, FeedbackController):
        raise ParameterError("controller", "must be a FeedbackController")
    K = controller.system
    if K.ninputs != 1 or K.input_labels[0] not in system.outputs:
        raise ParameterError("controller", "analyse_loop needs one measured plant output "
                             f"{system.outputs}")
    measurement, actuator = K.input_labels[0], controller.actuator
    if controller.sample_time > 0.0:
        return sampled_loop.analyse_sampled_loop(
            lambda order: plant(system, op, actuator=actuator, measurement=measurement,
                                pade_order=order), controller)
    omega = default_omega(system) if omega is None else _checks.frequencies("omega", omega)
    radius = _checks.positive("indent_radius", indent_radius)
    delay = _checks.choice("delay", delay, DELAY_MODELS)
    G = plant(system, op, actuator=actuator, measurement=measurement, pade_order=pade_order)
    open_poles = np.concatenate([np.linalg.eigvals(G.A), np.linalg.eigvals(K.A)])
    on_axis = np.abs(open_poles.real) <= 1e-10 * np.maximum(1.0, np.abs(open_poles))
    axis = np.unique(np.round(np.abs(open_poles[on_axis].imag), 12))
    p_open = int(np.sum((open_poles.real > 0) & ~on_axis))
    exact_plant = plant(system, op, actuator=actuator, measurement=measurement, delay="exact")

    def loop_gain(s):
        return -K(s, squeeze=False)[0, 0] * exact_plant(s)[0, 0]

    away = np.all(np.abs(omega[:, None] - axis[None, :]) > radius, axis=1)
    loop = ct.frd(loop_gain(1j * omega[away]), omega[away], name="L")
    closed = ct.feedback(G, ct.ss(K.A, K.B, K.C, K.D), sign=+1)
    poles = np.linalg.eigvals(closed.A)
    poles = poles[np.argsort(-poles.real, kind="stable")]
    gm, pm, wgc = _margins(loop)
    encircled = _winding(loop_gain(_contour(omega, axis, radius)))
    exact = {}
    if delay == "exact":
        closed_exact = delay_loop.closed_loop(exact_plant, ct.ss(K.A, K.B, K.C, K.D), 1.0)
        exact = {"exact_roots": closed_exact.poles(), "exact_stable": closed_exact.is_stable()}
    result = LoopAnalysis(p_open, encircled, poles, gm, pm, wgc, loop, axis, delay=delay,
                          **exact)
    if result.disagreeing:
        warnings.warn(ApproximationWarning(
            f"analyse_loop: the verdicts disagree {result.verdicts}"), stacklevel=2)
    return result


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


def closed_loop_surge_opening(system, speed, controller, *, openings=None, pade_order=8,
                              delay="exact"):
    """The smallest throttle opening at which ``controller`` keeps the linearisation stable.

    Scans openings downwards (default 60 points from 0.5 to 0.02), linearising
    at each equilibrium with the controller's valve at its ``bias`` (the
    set-point does not enter a linearisation), judging stability by the closed
    loop's spectral abscissa — of its exact characteristic roots, or with
    ``delay="pade"`` of the Padé model's poles — and solves the boundary by
    Brent's method.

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
        Padé order of the line's delays (``delay="pade"``).
    delay : {"exact", "pade"}, default "exact"
        The delays exact or as Padé forms.

    Returns
    -------
    (float, float, bool)
        (throttle opening, compressor mass flow in kg/s, found): ``found`` is
        False when the loop stays stable down to the last opening of the grid,
        which is then returned.
    """
    grid = (np.linspace(0.5, 0.02, 60) if openings is None
            else _checks.numbers_array("openings", openings))
    delay = _checks.choice("delay", delay, DELAY_MODELS)
    valve = controller.actuator
    kwargs = {} if valve == "throttle_opening" else {valve: controller.bias}
    K = controller.system
    feedback = ct.ss(K.A, K.B, K.C, K.D)

    def abscissa(y):
        op = system.equilibrium(speed, y, **kwargs)
        G = plant(system, op, actuator=valve, measurement=K.input_labels[0],
                  pade_order=pade_order, delay=delay)
        if delay == "exact":
            return delay_loop.closed_loop(G, feedback, 1.0).spectral_abscissa()
        return _abscissa(G, feedback, 1.0)

    if abscissa(grid[0]) >= 0:
        raise ConvergenceError(f"unstable already at opening {grid[0]:g}")
    for k in range(1, grid.size):
        if abscissa(grid[k]) >= 0:
            y = brentq(abscissa, grid[k], grid[k - 1], xtol=1e-8)
            return y, system.equilibrium(speed, y, **kwargs).m_dot, True
    return grid[-1], system.equilibrium(speed, grid[-1], **kwargs).m_dot, False
