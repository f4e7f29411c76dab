"""Which parameter sets which feature: normalised local sensitivities, and Sobol indices.

The paper's open question (its §5: "a full sensitivity analysis has not been performed").
Features of one operating point:

``surge_frequency``, ``p_c_peak_to_peak``, ``p_c_mean``
    Of the surge the rig settles into (simulated as :func:`~.sweep.sweep` does: 128 s, the
    analysis from 20 s).
``transient_frequency``, ``transient_damping``
    The line's first acoustic mode in the coupled rig: the pole of the linearisation at the
    equilibrium (Padé order 12) nearest the line's own first resonance, as frequency (Hz)
    and damping ratio -Re λ/abs(λ). Deterministic and smooth in the parameters, where the
    transients after each reversal in a surge record are neither.
"""

import math
from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np

from .. import _checks
from .._blas import one_blas_thread
from ..errors import ConvergenceError, ParameterError
from .parameters import get_parameter, with_parameters
from .sweep import _run_case

__all__ = ["FEATURE_UNITS", "Sensitivity", "feature_values", "sensitivity", "sobol_indices"]

#: The features and their units.
FEATURE_UNITS = {"surge_frequency": "Hz", "p_c_peak_to_peak": "Pa", "p_c_mean": "Pa",
                 "transient_frequency": "Hz", "transient_damping": "1"}
_SURGE = ("surge_frequency", "p_c_peak_to_peak", "p_c_mean")


def _line_mode(system, speed, opening):
    """(frequency in Hz, damping ratio) of the line's first mode in the coupled rig."""
    if system.pipeline is None:
        raise ParameterError("features", "transient features need a rig with a pipeline")
    if not system.single_line:
        raise ParameterError("features", "transient features take the paper's single "
                             "discharge line to a plenum, not a chain (whose line mode would "
                             "it be?)")
    poles = system.poles(system.equilibrium(speed, opening), pade_order=12)
    first = system.pipeline.resonances(1)[0]
    upper = poles[poles.imag > 0]
    pole = upper[np.argmin(np.abs(upper.imag - first))]
    return float(abs(pole) / (2 * math.pi)), float(-pole.real / abs(pole))


@one_blas_thread()
def feature_values(system, *, speed: float, throttle_opening: float, features) -> dict:
    """The ``features`` (see the module) of ``system`` at one operating point.

    Parameters
    ----------
    system : CompressionSystem
        The rig.
    speed : float
        rev/min.
    throttle_opening : float
        The opening (in surge for the surge features).
    features : sequence of str
        Names from :data:`FEATURE_UNITS`.
    """
    unknown = [f for f in features if f not in FEATURE_UNITS]
    if unknown or not features:
        raise ParameterError("features", f"unknown {unknown}; choose from "
                             f"{list(FEATURE_UNITS)}")
    values = {}
    if any(f in _SURGE for f in features):
        row = _run_case(system, {}, speed, throttle_opening, 128.0, 20.0)
        if row["error"] is not None:
            raise ConvergenceError(f"features: {row['error']}")
        values.update({f: row[f] for f in _SURGE})
    if any(f.startswith("transient") for f in features):
        values["transient_frequency"], values["transient_damping"] = _line_mode(
            system, speed, throttle_opening)
    return {f: values[f] for f in features}


@dataclass(frozen=True, eq=False)
class Sensitivity:
    """Normalised local sensitivities d ln(feature)/d ln(parameter) at one point.

    Parameters
    ----------
    parameters, features : tuple of str
        The rows and the columns.
    values : numpy.ndarray
        Shape (parameters, features).
    nominal : dict
        The features at the point.
    step : float
        The relative step of the central differences.
    """

    parameters: tuple
    features: tuple
    values: np.ndarray
    nominal: dict
    step: float

    def table(self) -> str:
        """A markdown table, parameters by features."""
        head = "| parameter | " + " | ".join(self.features) + " |\n|" + " --- |" * (
            len(self.features) + 1)
        body = "\n".join(f"| {p} | " + " | ".join(f"{v:+.3f}" for v in row) + " |"
                         for p, row in zip(self.parameters, self.values, strict=True))
        return f"{head}\n{body}"

    def plot(self, ax=None):
        """The sensitivities as a heat map with their values. Returns the axes.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; default a new figure.
        """
        if ax is None:
            _, ax = plt.subplots(figsize=(1.6 * len(self.features) + 3, 0.6 *
                                          len(self.parameters) + 2), layout="constrained")
        limit = max(float(np.max(np.abs(self.values))), 1e-12)
        image = ax.imshow(self.values, cmap="RdBu_r", vmin=-limit, vmax=limit, aspect="auto")
        ax.set_xticks(range(len(self.features)), self.features, rotation=20, ha="right")
        ax.set_yticks(range(len(self.parameters)), self.parameters)
        for (i, j), v in np.ndenumerate(self.values):  # white on the dark cells
            ax.text(j, i, f"{v:+.2f}", ha="center", va="center", fontsize="small",
                    color="white" if abs(v) > 0.6 * limit else "black")
        ax.figure.colorbar(image, ax=ax, label="d ln(feature) / d ln(parameter) (1)")
        ax.set_title("Normalised sensitivities")
        return ax


@one_blas_thread()
def sensitivity(system, *, speed: float, throttle_opening: float, parameters, features,
                step: float = 0.01, executor=None) -> Sensitivity:
    """d ln(feature)/d ln(parameter) by central differences of ``step`` (relative).

    Parameters
    ----------
    system : CompressionSystem
        The rig.
    speed : float
        rev/min.
    throttle_opening : float
        The operating point's opening (``throttle_opening`` may also be a parameter).
    parameters : sequence of str
        Dotted names (:mod:`.parameters`).
    features : sequence of str
        Names from :data:`FEATURE_UNITS`.
    step : float, default 0.01
        Relative step (the derivative's truncation error is of order step²).
    executor : concurrent.futures.Executor, optional
        Runs the 2 × parameters evaluations; default in series.
    """
    step = _checks.positive("step", step)
    parameters, features = tuple(parameters), tuple(features)
    if not parameters:
        raise ParameterError("parameters", "name at least one parameter")
    nominal = feature_values(system, speed=speed, throttle_opening=throttle_opening,
                             features=features)
    points = []
    for name in parameters:
        value = get_parameter(system, name, throttle_opening)
        points += [{name: value * (1 + step)}, {name: value * (1 - step)}]
    jobs = [(system, point, speed, throttle_opening, features) for point in points]
    runs = list((executor.map if executor is not None else map)(_evaluate, jobs))
    values = np.array([[(up[f] - down[f]) / (2 * step * nominal[f]) for f in features]
                       for up, down in zip(runs[::2], runs[1::2], strict=True)])
    return Sensitivity(parameters, features, values, nominal, step)


def _evaluate(job):
    system, point, speed, opening, features = job
    rig, opening = with_parameters(system, point, opening)
    return feature_values(rig, speed=speed, throttle_opening=opening, features=features)


@one_blas_thread()
def sobol_indices(system, *, speed: float, throttle_opening: float, bounds, features,
                  samples: int = 64, seed: int = 0, executor=None) -> dict:
    """Global first-order and total Sobol indices through SALib (an optional extra).

    Parameters
    ----------
    system : CompressionSystem
        The rig.
    speed, throttle_opening : float
        The operating point.
    bounds : mapping of str to (float, float)
        Dotted names to their ranges (uniform).
    features : sequence of str
        Names from :data:`FEATURE_UNITS`.
    samples : int, default 64
        SALib's base sample N (a power of two); N (2D + 2) model evaluations.
    seed : int, default 0
        The sampling's seed.
    executor : concurrent.futures.Executor, optional
        Runs the evaluations; default in series.

    Returns
    -------
    dict
        Per feature: ``{"S1": ..., "ST": ..., "S1_conf": ..., "ST_conf": ...}`` by
        parameter.
    """
    try:
        from SALib.analyze import sobol as analyze
        from SALib.sample import sobol as sample
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("sobol_indices needs SALib (pip install SALib)") from exc
    names = list(bounds)
    problem = {"num_vars": len(names), "names": names,
               "bounds": [list(map(float, bounds[n])) for n in names]}
    points = sample.sample(problem, _checks.integer("samples", samples, 2), seed=seed)
    jobs = [(system, dict(zip(names, row, strict=True)), speed, throttle_opening,
             tuple(features)) for row in points]
    runs = list((executor.map if executor is not None else map)(_evaluate, jobs))
    found = {}
    for f in features:
        result = analyze.analyze(problem, np.array([r[f] for r in runs]), seed=seed)
        found[f] = {key: dict(zip(names, map(float, result[key]), strict=True))
                    for key in ("S1", "ST", "S1_conf", "ST_conf")}
    return found
