"""A calibration's markdown report and its figure (measured against fitted)."""

import matplotlib.pyplot as plt
import numpy as np

from ..analysis.features import power_spectrum
from ..analysis.periodic import periodic_features
from ..signals import unit

__all__ = ["calibration_figure", "calibration_report"]

#: The absolute correlation beyond which a report names two parameters as strongly
#: correlated (and says what that means for their standard errors).
STRONG = 0.9


def calibration_report(fit) -> str:
    """The markdown report of a calibration.

    Parameters
    ----------
    fit : Calibration
        The fit (:func:`~compressor_control.calibration.calibrate`).
    """
    names = list(fit.values)
    rows = "\n".join(
        f"| {n} | {fit.start[n]:.6g} | {fit.values[n]:.6g} | {fit.stderr[n]:.3g} "
        f"({100 * fit.stderr[n] / abs(fit.values[n]):.2g} %) | {fit.bounds[n][0]:.6g} – "
        f"{fit.bounds[n][1]:.6g} |" for n in names)
    header = "| | " + " | ".join(names) + " |\n|" + " --- |" * (len(names) + 1)
    matrix = "\n".join(f"| {n} | " + " | ".join(f"{c:+.2f}" for c in row) + " |"
                       for n, row in zip(names, fit.correlation, strict=True))
    strong = [f"{a} and {b} ({fit.correlation[i, j]:+.2f})" for i, a in enumerate(names)
              for j, b in enumerate(names) if j > i and abs(fit.correlation[i, j]) > STRONG]
    features = []
    newline = "\n"
    for name in fit.outputs:
        measured = periodic_features(fit.record, name)
        model = periodic_features(fit.fitted, name)
        u = unit(name)
        features += [f"| {name}: surge frequency (Hz) | {measured.frequency:.4f} | "
                     f"{model.frequency:.4f} |",
                     f"| {name}: mean ({u}) | {measured.mean:.6g} | {model.mean:.6g} |",
                     f"| {name}: first harmonic ({u}) | {abs(measured.harmonics[0]):.4g} | "
                     f"{abs(model.harmonics[0]):.4g} |",
                     f"| {name}: unexplained RMS ({u}) | {measured.residual:.4g} | "
                     f"{model.residual:.4g} |"]
    verdict = "converged" if fit.converged else "**did not converge**"
    bounds = (" At a bound (widen it, or the record cannot place it): "
              f"{', '.join(fit.at_bounds)}." if fit.at_bounds else "")
    separable = ("No pair of parameters correlates strongly (|correlation| <= "
                 f"{STRONG})." if not strong else
                 f"Strongly correlated (|correlation| > {STRONG}): {'; '.join(strong)}. The "
                 "standard errors above are marginal (each with the others free), so they "
                 "include this trade-off: a small one means the record places the parameter "
                 "despite the correlation; large ones mean it places only their combination.")
    return f"""# Calibration

{verdict.capitalize() if fit.converged else verdict}: {fit.message} ({fit.evaluations} model
runs). Outputs fitted: {', '.join(fit.outputs)}. Throttle opening
{fit.throttle_opening:.6g}.{bounds}

| parameter | start | fitted | standard error | bounds |
| --- | --- | --- | --- | --- |
{rows}

## Correlations

{header}
{matrix}

{separable}

## Record and fit

| feature | measured | fitted |
| --- | --- | --- |
{newline.join(features)}
"""


def _aligned(t, measured, model, frequency):
    """The model shifted by the lag (within one period) that best matches the measurement."""
    period = max(1, round(1.0 / (frequency * (t[1] - t[0]))))
    n = min(measured.size, model.size) - period
    lags = [float(np.dot(measured[:n] - measured[:n].mean(), model[k:k + n] - model[:n].mean()))
            for k in range(period)]
    k = int(np.argmax(lags))
    return model[k:k + n], n


def calibration_figure(fit):
    """Per output, the time series (four cycles, the fit shifted onto the measurement) and the
    PSD of both. Returns the figure.

    Parameters
    ----------
    fit : Calibration
        The fit (:func:`~compressor_control.calibration.calibrate`).
    """
    outputs = fit.outputs
    fig, axes = plt.subplots(2, len(outputs), figsize=(8.0 * len(outputs), 6.0),
                             layout="constrained", squeeze=False)
    for col, name in enumerate(outputs):
        t = np.asarray(fit.record.time)
        measured = np.asarray(fit.record.outputs)[list(fit.record.output_labels).index(name)]
        model = np.asarray(fit.fitted.outputs)[list(fit.fitted.output_labels).index(name)]
        frequency = periodic_features(fit.record, name).frequency
        shifted, n = _aligned(t, measured, model, frequency)
        show = t[:n] <= 4.0 / frequency
        scale, u = (1e3, "kPa") if unit(name) == "Pa" else (1.0, unit(name))
        ax = axes[0, col]
        ax.plot(t[:n][show], measured[:n][show] / scale, lw=1.0, label="measured")
        ax.plot(t[:n][show], shifted[show] / scale, "--", lw=1.2, label="fitted")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{name} ({u})")
        ax.set_title(f"(a) {name}, four cycles")
        ax.legend(fontsize="small", loc="upper right")
        ax = axes[1, col]
        power_spectrum(fit.record, name).plot(ax=ax, label="measured", lw=1.0)
        power_spectrum(fit.fitted, name).plot(ax=ax, label="fitted", lw=1.0, ls="--")
        ax.set_title(f"(b) {name}, power spectral density")
        ax.legend(fontsize="small", loc="upper right")
    return fig
