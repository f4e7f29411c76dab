"""Fit a rig's parameters to a measured surge record (the paper's tuning, automated).

The objective compares what a record shows, not where it starts: per fitted output, the surge
frequency, the mean and the first K harmonics turned to the fundamental's phase
(:func:`~compressor_control.analysis.periodic.periodic_features`), from the output alone (no
flow record needed). Each model run drives the rig into surge (the throttle closed over 2 s
from 0.6, as the paper study does), lets it settle and is analysed over as long a window as the
record's. Residuals: the frequency's relative error weighted by 2K (a 1/(2K) frequency error
weighs like one peak-to-peak of harmonic error), the mean's and the harmonics' errors over the
record's peak-to-peak. The fit is bounded least squares (``scipy.optimize.least_squares``,
trust-region reflective) in the parameters scaled to their bounds, its Jacobian by forward
differences run through ``executor`` (the kernel releases the GIL: a thread pool works). The
standard errors are the Gauss–Newton covariance s² (JᵀJ)⁻¹ with s² the residual variance, so
they carry the record's noise and what the model cannot reproduce.
"""

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import least_squares

from .. import _checks
from .._blas import one_blas_thread
from ..analysis.periodic import periodic_features
from ..errors import ConvergenceError, ParameterError
from ..model.system import CompressionSystem
from ..simulation.pack import piecewise_linear
from .parameters import get_parameter, with_parameters

__all__ = ["Calibration", "calibrate", "into_surge"]

#: Model time before the analysed window (s): the drive into surge and its settling.
SETTLE = 10.0
#: The forward-difference step, as a fraction of each parameter's bounds.
STEP = 1e-3


def into_surge(opening: float, start: float = 0.6, duration: float = 2.0):
    """The throttle command that drives a rig into surge as the paper study does: closed
    linearly from ``start`` (or ``opening`` if larger) to ``opening`` over ``duration`` s, its
    corner declared so the simulation tracks it.

    Parameters
    ----------
    opening : float
        The final opening.
    start : float, default 0.6
        The opening at t = 0.
    duration : float, default 2.0
        The closing time in s.
    """
    return piecewise_linear([0.0, duration], [max(start, opening), opening])


@dataclass(frozen=True, eq=False)
class _Objective:
    """The residuals of a parameter vector scaled to [0, 1] (picklable, for any executor)."""

    system: CompressionSystem
    names: tuple
    low: np.ndarray
    high: np.ndarray
    throttle_opening: float
    speed: float
    outputs: tuple
    span: float
    rate: float
    harmonics: int
    measured: tuple  # per output: (frequency, mean, turned harmonics, peak-to-peak)

    def values(self, u):
        return dict(zip(self.names, self.low + np.asarray(u) * (self.high - self.low),
                        strict=True))

    def simulate(self, u):
        system, opening = with_parameters(self.system, self.values(u), self.throttle_opening)
        response = system.simulate(SETTLE + self.span, self.speed, into_surge(opening),
                                   output_rate=self.rate)
        return system, opening, response

    def __call__(self, u):
        try:
            response = self.simulate(u)[2]
            found = [periodic_features(response, name, harmonics=self.harmonics,
                                       t_start=SETTLE) for name in self.outputs]
        except (ConvergenceError, ParameterError):  # no surge, or a rig that cannot run
            return np.full(len(self.outputs) * (2 + 2 * self.harmonics), 10.0)
        parts = []
        for model, (frequency, mean, turned, scale) in zip(found, self.measured, strict=True):
            error = (model.harmonics - turned) / scale
            parts += [[2 * self.harmonics * (model.frequency / frequency - 1.0),
                       (model.mean - mean) / scale], error.real, error.imag]
        return np.concatenate(parts)


@dataclass(frozen=True, eq=False)
class Calibration:
    """A fit of a rig to a record.

    Parameters
    ----------
    values, stderr : mapping of str to float
        The fitted values and their standard errors, by parameter name.
    start : mapping of str to float
        The values the fit started from (the rig's own).
    bounds : mapping of str to (float, float)
        The bounds.
    correlation : numpy.ndarray
        The parameters' correlation matrix, in the order of ``values``.
    system : CompressionSystem
        The fitted rig.
    throttle_opening : float
        The fitted (or given) opening.
    converged : bool
        Whether the optimiser met a tolerance; ``message`` says which, or why not.
    message : str
        The optimiser's account.
    evaluations : int
        Model runs.
    record, fitted : control.TimeResponseData
        The measured window and the fitted rig's run over as long a window.
    outputs : tuple of str
        The outputs fitted.
    """

    values: Mapping
    stderr: Mapping
    start: Mapping
    bounds: Mapping
    correlation: np.ndarray
    system: CompressionSystem
    throttle_opening: float
    converged: bool
    message: str
    evaluations: int
    record: ct.TimeResponseData
    fitted: ct.TimeResponseData
    outputs: tuple

    @property
    def at_bounds(self) -> list:
        """The parameters that ended within 0.1 % of the width of a bound."""
        return [name for name, v in self.values.items()
                if min(v - self.bounds[name][0], self.bounds[name][1] - v)
                < 1e-3 * (self.bounds[name][1] - self.bounds[name][0])]

    def report(self) -> str:
        """The fit as markdown: values, errors, correlations, the features side by side."""
        from .report import calibration_report

        return calibration_report(self)

    def plot(self):
        """Measured against fitted: time series (aligned) and PSD per output (the paper's
        Figs. 4, 5 and 14-17). Returns the figure."""
        from .report import calibration_figure

        return calibration_figure(self)


def _checked_bounds(system, parameters, throttle_opening):
    if not isinstance(parameters, Mapping) or not parameters:
        raise ParameterError("parameters", "must map parameter names to (low, high) bounds")
    names, low, high, start = [], [], [], []
    for name, bounds in parameters.items():
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            raise ParameterError("parameters", f"{name!r}: bounds must be (low, high), got "
                                 f"{bounds!r}") from None
        value = get_parameter(system, name, throttle_opening)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ParameterError("parameters", f"{name!r}: bounds ({lo:g}, {hi:g}) must be "
                                 "finite and increasing")
        if not lo <= value <= hi:
            raise ParameterError("parameters", f"{name!r}: the start {value:g} lies outside "
                                 f"its bounds ({lo:g}, {hi:g})")
        names.append(name)
        low.append(lo)
        high.append(hi)
        start.append(value)
    return tuple(names), np.array(low), np.array(high), np.array(start)


def _window(record, outputs, t_start):
    _checks.instance("record", record, ct.TimeResponseData)
    labels = list(record.output_labels)
    for name in outputs:
        if name not in labels:
            raise ParameterError("outputs", f"{name!r} is not an output of the record "
                                 f"({labels})")
    time = np.asarray(record.time, dtype=float)
    keep = time >= (time[0] if t_start is None else _checks.real("t_start", t_start))
    if keep.sum() < 16:
        raise ParameterError("t_start", "leaves fewer than 16 samples of the record")
    step = _checks.uniform_step("record", time[keep])
    rows = np.atleast_2d(np.asarray(record.outputs))[[labels.index(n) for n in outputs]]
    window = ct.TimeResponseData(time[keep] - time[keep][0], rows[:, keep],
                                 output_labels=list(outputs), issiso=False)
    return window, float(time[keep][-1] - time[keep][0]), 1.0 / step


def _jacobian(objective, executor):
    """Forward differences in the scaled parameters, the runs through ``executor``."""
    def jac(u, r0):
        points = []
        for k in range(u.size):
            step = STEP if u[k] + STEP <= 1.0 else -STEP
            points.append((u + step * np.eye(u.size)[k], step))
        runs = (executor.map if executor is not None else map)(objective,
                                                                [p for p, _ in points])
        return np.column_stack([(r - r0) / step for r, (_, step) in zip(runs, points,
                                                                          strict=True)])
    return jac


@one_blas_thread()
def calibrate(system: CompressionSystem, record, *, speed: float, throttle_opening: float,
              parameters, outputs=("p_c",), t_start=None, executor=None,
              harmonics: int = 16, max_evaluations: int = 400,
              progress: bool = False) -> Calibration:
    """Fit ``parameters`` of ``system`` to a measured surge ``record``.

    Parameters
    ----------
    system : CompressionSystem
        The rig, with the starting values.
    record : control.TimeResponseData
        The measurement (:func:`~compressor_control.calibration.read_record`), uniformly
        sampled, with the ``outputs`` in SI units, in surge over the window.
    speed : float
        The run's speed in rev/min.
    throttle_opening : float
        The run's (starting) opening; fitted when ``parameters`` names it.
    parameters : mapping of str to (float, float)
        Dotted names (:mod:`~compressor_control.calibration.parameters`) to bounds that
        contain their start.
    outputs : tuple of str, default ("p_c",)
        The outputs compared.
    t_start : float, optional
        Where the record's window starts (s); default its start.
    executor : concurrent.futures.Executor, optional
        Runs the Jacobian's model runs (a thread pool, a process pool, a Dask client's
        ``get_executor()``); default in series.
    harmonics : int, default 16
        K, the harmonics compared.
    max_evaluations : int, default 400
        The optimiser's budget of residual evaluations.
    progress : bool, default False
        Write the model runs so far and the cost to stderr as the fit goes.

    Returns
    -------
    Calibration
        Check ``converged`` (and ``at_bounds``): a fit that did not converge says so.

    Raises
    ------
    ParameterError
        Naming the argument: an unknown parameter, bounds without the start, a record without
        the output, too short for two surge cycles or not uniformly sampled.
    """
    _checks.instance("system", system, CompressionSystem)
    speed = _checks.positive("speed", speed)
    throttle_opening = _checks.fraction("throttle_opening", throttle_opening)
    outputs = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    if not outputs:
        raise ParameterError("outputs", "name at least one output of the record")
    names, low, high, start = _checked_bounds(system, parameters, throttle_opening)
    window, span, rate = _window(record, outputs, t_start)
    harmonics = _checks.integer("harmonics", harmonics, 1)
    measured = []
    for name in outputs:
        try:
            found = periodic_features(window, name, harmonics=harmonics)
        except ConvergenceError as exc:
            raise ParameterError("record", f"too short for two surge cycles of {name!r}: "
                                 f"{exc}") from None
        scale = float(np.ptp(np.asarray(window.outputs)[list(window.output_labels)
                                                        .index(name)]))
        measured.append((found.frequency, found.mean, found.harmonics, scale))
    objective = _Objective(system=system, names=names, low=low, high=high,
                           throttle_opening=throttle_opening, speed=speed, outputs=outputs,
                           span=span, rate=rate, harmonics=harmonics, measured=tuple(measured))
    cache, runs = {}, [0]
    progress = _checks.boolean("progress", progress)

    def fun(u):
        key = tuple(u)
        if key not in cache:
            cache.clear()
            cache[key] = objective(u)
            runs[0] += 1 + len(names)  # this run and the Jacobian's that follow it
            if progress:  # rewritten in place on a terminal; a line each in a log
                line = f"{runs[0]} model runs, cost {0.5 * cache[key] @ cache[key]:.4g}"
                terminal = sys.stderr.isatty()
                print(f"\r{line}" if terminal else line, end="" if terminal else "\n",
                      file=sys.stderr, flush=True)
        return cache[key]

    differences = _jacobian(objective, executor)
    fit = least_squares(fun, (start - low) / (high - low), jac=lambda u: differences(u, fun(u)),
                        bounds=(0.0, 1.0), x_scale=1.0, xtol=1e-10, ftol=1e-12, gtol=1e-10,
                        max_nfev=_checks.integer("max_evaluations", max_evaluations, 1))
    if progress:
        print(file=sys.stderr)
    jacobian, residual = fit.jac, fit.fun
    dof = max(residual.size - len(names), 1)
    try:
        covariance = np.linalg.inv(jacobian.T @ jacobian) * float(residual @ residual) / dof
    except np.linalg.LinAlgError:
        covariance = np.full((len(names), len(names)), np.inf)
    widths = high - low
    covariance = covariance * np.outer(widths, widths)
    errors = np.sqrt(np.abs(np.diag(covariance)))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = covariance / np.outer(errors, errors)
    values = objective.values(fit.x)
    fitted_system, opening, fitted = objective.simulate(fit.x)
    fitted = ct.TimeResponseData(fitted.time[fitted.time >= SETTLE] - SETTLE, np.asarray(
        fitted.outputs)[[list(fitted.output_labels).index(n) for n in outputs]][
        :, fitted.time >= SETTLE], output_labels=list(outputs), issiso=False)
    evaluations = fit.nfev + fit.njev * len(names)
    return Calibration(
        values=values, stderr=dict(zip(names, errors, strict=True)),
        start=dict(zip(names, start, strict=True)),
        bounds={n: (lo, hi) for n, lo, hi in zip(names, low, high, strict=True)},
        correlation=correlation, system=fitted_system, throttle_opening=opening,
        converged=bool(fit.status > 0), message=str(fit.message), evaluations=evaluations,
        record=window, fitted=fitted, outputs=outputs)
