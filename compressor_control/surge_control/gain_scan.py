"""Gain scans of a surge-control loop: the stabilising gain range and the root locus.

The loop u = k K (y - y0) around the linearised compression system, k scanned: with the
line's delays exact (:mod:`.delay_loop`), as Padé forms, or sampled (the plant as a sampled
controller sees it, :mod:`.sampled_loop`).
"""

import warnings

import control as ct
import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..errors import ApproximationWarning, ConvergenceError, ParameterError
from . import delay_loop, sampled_loop
from .controllers import FeedbackController
from .loop import DELAY_MODELS, default_omega, operating_values, plant
from .sampled_loop import abscissa as _abscissa

__all__ = ["root_locus", "stable_gain_range"]


def _gain_loop(system, op, controller, actuator, measurement, pade_order, delay,
               sample_time=None, computation_delay=0.0):
    """(plant G as ``delay`` models it, controller K as a StateSpace, the measurement's
    name): the P controller u = k (y - y0) when no ``controller`` is given. A sampled loop
    (a sampled controller, or ``sample_time``) has G as the controller sees it
    (:func:`.sampled_loop.discretize` of the Padé model) and K discrete."""
    sampling = None  # (sample time, computation delay[, anti-alias]) of a sampled loop
    if controller is None:
        if actuator is None or measurement is None:
            raise ParameterError("controller", "give a FeedbackController, or the actuator "
                                 "and measurement of a proportional gain")
        K = ct.ss([], [], [], [[1.0]])
        if sample_time is not None:
            sampling = (_checks.positive("sample_time", sample_time),
                        _checks.nonnegative("computation_delay", computation_delay))
            K = ct.ss([], [], [], [[1.0]], sampling[0])
        elif computation_delay:
            raise ParameterError("computation_delay", "needs a sample_time")
    elif sample_time is not None or computation_delay:
        raise ParameterError("sample_time" if sample_time is not None else
                             "computation_delay", "is the controller's own (give a sampled "
                             "FeedbackController, or this with actuator and measurement)")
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
        K = ct.ss(K.A, K.B, K.C, K.D, K.dt)  # (a sampled one stays sampled)
        if controller.sample_time > 0.0:
            sampling = (controller.sample_time, controller.computation_delay,
                        controller.antialias)
    if sampling is not None:
        G = sampled_loop.discretize(
            plant(system, op, actuator=actuator, measurement=measurement,
                  pade_order=sampled_loop.SAMPLED_PADE_ORDER), *sampling)
        return G, K, measurement
    G = plant(system, op, actuator=actuator, measurement=measurement, pade_order=pade_order,
              delay=delay)
    return G, K, measurement


def _gains(gains):
    gains = _checks.frozen_array("gains", gains, ndim=1)
    if gains.size == 0:
        raise ParameterError("gains", "must hold at least one gain")
    return gains


def _pade_window(G, K, grid):
    """:func:`.delay_loop.gain_window` on the Padé model (continuous or sampled): the run of
    gains where the closed-loop spectral abscissa (sampled: ln max abs(z) / T) is negative,
    its edges by Brent's method."""
    alpha = np.array([_abscissa(G, K, k) for k in grid])
    stable = np.flatnonzero(alpha < 0)
    if stable.size == 0:
        raise ConvergenceError("no gain on the grid stabilises the loop")
    first = last = stable[0]
    while last + 1 < grid.size and alpha[last + 1] < 0:
        last += 1

    def abscissa(k):
        return _abscissa(G, K, k)

    unseen = []
    if first > 0:
        lo = brentq(abscissa, grid[first - 1], grid[first], xtol=1e-12 * abs(grid[first]),
                    rtol=1e-10)
    elif abscissa(0.0) < 0:  # the range starts at k = 0
        lo = 0.0
    else:
        lo = float(grid[0])
        unseen.append(lo)
    if last < grid.size - 1:
        hi = brentq(abscissa, grid[last], grid[last + 1], xtol=1e-12 * abs(grid[last]),
                    rtol=1e-10)
    else:
        hi = float(grid[-1])
        unseen.append(hi)
    return lo, hi, unseen


def stable_gain_range(system, op, *, actuator=None, measurement=None, controller=None,
                      gains=None, pade_order=8, delay="exact", sample_time=None,
                      computation_delay=0.0):
    """The interval of gains k that stabilise the loop u = k K (y - y0).

    K is a proportional gain of 1 (give ``actuator`` and ``measurement``), or any dynamic
    ``controller`` (a :class:`FeedbackController`, whose valve and measurement it takes),
    scaled by k: k = 1 is the controller as designed. The scan runs over ``gains``
    (default: 400 log-spaced magnitudes, positive then negative, from 1e-4 to 1e3 divided by
    the measurement's value at ``op`` for a proportional gain, from 1e-3 to 1e3 for a
    controller) to the first stable run. With the delays exact (the default) the gains
    k = 1/L(iω) where L = K G is real split the gain line into intervals of constant root
    count; each interval the scan visits gets one verdict from the exact characteristic
    roots, and the run's ends are those crossing gains, exact. With ``delay="pade"`` the
    closed-loop spectral abscissa of the Padé model is computed at every scanned gain and
    each end solved by Brent's method. A sampled loop (a sampled ``controller``, or a
    proportional gain with ``sample_time``) is scanned in the same way on ln max abs(z) / T
    of its closed loop (:mod:`~compressor_control.surge_control.sampled_loop`, Padé order
    16).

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
        Padé order of the line's delays (``delay="pade"``).
    delay : {"exact", "pade"}, default "exact"
        The delays exact or as Padé forms (a continuous loop).
    sample_time : float, optional
        A proportional gain sampled every ``sample_time`` s (zero-order hold).
    computation_delay : float, default 0.0
        Its delay in s from a sample to the command at the valve.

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
    delay = _checks.choice("delay", delay, DELAY_MODELS)
    G, K, measurement = _gain_loop(system, op, controller, actuator, measurement, pade_order,
                                   delay, sample_time, computation_delay)
    if gains is None:
        if controller is None:
            scale = abs(operating_values(op, [measurement])[measurement]) or 1.0
            magnitudes = np.logspace(-4, 3, 400) / scale
        else:
            magnitudes = np.logspace(-3, 3, 400)
        candidates = [sign * magnitudes for sign in (1.0, -1.0)]
    else:
        candidates = [_gains(gains)]
    sampled = isinstance(G, ct.StateSpace) and G.isdtime(strict=True)
    window = delay_loop.gain_window if delay == "exact" and not sampled else _pade_window
    for grid in candidates:
        try:
            lo, hi, unseen = window(G, K, grid)
        except ConvergenceError:  # none on this grid: the other sign's
            continue
        for k in unseen:
            warnings.warn(ApproximationWarning(
                f"stable_gain_range: still stable at the scan's end k = {k:.4g}; the "
                f"stable range reaches at least that far (give gains to scan further)"),
                stacklevel=2)
        return (lo, hi) if abs(lo) <= abs(hi) else (hi, lo)
    raise ConvergenceError("no gain on the grid stabilises the loop")


def root_locus(system, op, controller=None, *, actuator=None, measurement=None, gains=None,
               pade_order=8, delay="exact", sample_time=None,
               computation_delay=0.0) -> ct.PoleZeroData:
    """Root locus of the loop u = k K (y - y0) around ``system`` linearised at ``op``: the
    closed loop's characteristic roots with the delays exact at each gain k (the default),
    or the eigenvalues of the Padé model's closed-loop state matrix.

    The exact loci come from :func:`~compressor_control.components.delay_locus.trace`: the
    roots in a region holding the closed loop's default region (:meth:`DelayStateSpace.poles
    <compressor_control.delays.DelayStateSpace.poles>`) at nine gains of the path, by the
    spectral discretisation at
    the first gain and at check gains, carried between them by Newton's method, each locus
    NaN where it is outside the region. A loop with delays has infinitely many zeros; none
    are drawn. python-control's ``root_locus_map`` works on the transfer function, whose
    coefficients for a Padé model of the line span fifty decades; the eigenvalues of the
    closed-loop state matrix stay accurate.

    Parameters
    ----------
    system : CompressionSystem
    op : OperatingPoint
    controller : FeedbackController, optional
        K, scaled by k; or a proportional gain of 1 from ``measurement`` to ``actuator``.
    gains : array_like, optional
        The gains k (either sign, in the order of the path); default 0 and 300 log-spaced
        gains from 1e-2 to 1e2 of the gain at which the loop's largest gain, max over ω of
        abs(K(jω) G(jω)), is 1.
    pade_order : int, default 8
        Padé order of the line's delays (``delay="pade"``).
    actuator, measurement : str, optional
        The valve and the measured output of a proportional gain (without ``controller``).
    delay : {"exact", "pade"}, default "exact"
        The delays exact or as Padé forms (a continuous loop).
    sample_time, computation_delay : float, optional
        A sampled proportional gain, as for :func:`stable_gain_range`; a sampled loop's
        locus is of the eigenvalues z of its closed loop's transition matrix (Padé order
        16), in the z-plane.

    Returns
    -------
    control.PoleZeroData
        As ``ct.root_locus_map`` returns it: ``poles`` and ``zeros`` of the loop K G (for
        the exact loop its roots in the region and no zeros), ``gains``, ``loci`` (gain
        index, locus index); ``.plot()`` draws it.
    """
    delay = _checks.choice("delay", delay, DELAY_MODELS)
    G, K, _ = _gain_loop(system, op, controller, actuator, measurement, pade_order, delay,
                         sample_time, computation_delay)
    sampled = isinstance(G, ct.StateSpace) and G.isdtime(strict=True)
    if sampled:
        delay = "pade"  # the sampled loop: G is the discretised Padé model
    loop = ct.series(K, G) if delay == "pade" else delay_loop.open_loop(G, K)
    if gains is None:
        omega = default_omega(system)
        if sampled:  # on the unit circle, up to the Nyquist frequency
            omega = omega[omega < np.pi / loop.dt]
        peak = np.max(np.abs(loop.frequency_response(omega).frdata))
        gains = np.concatenate([[0.0], np.geomspace(1e-2, 1e2, 300) / peak])
    gains = _gains(gains)
    if delay == "exact":
        return delay_loop.locus(G, K, gains)
    loci = np.array([np.linalg.eigvals(ct.feedback(G, k * K, sign=+1).A) for k in gains])
    return ct.PoleZeroData(loop.poles(), loop.zeros(), gains, loci, sysname="L", sys=-loop)
