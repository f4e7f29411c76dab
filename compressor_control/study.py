"""The paper's surge study (van Helvoirt & de Jager 2007, §2.3 and §4) in one call.

Greitzer model (Table 1) and combined Greitzer-pipeline model (Table 2) of the
test rig, driven into surge by closing the butterfly valve, at 15,723 and
19,512 rev/min; the combined model with ω_l = 2/τ and with the §4 variant
(pressure-dependent line parameters and ω_l switched between 1.4/τ and 4/τ by
the sign of the flow). Figures and ``REPORT.md`` are written to one folder.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from . import _atomic
from .analysis import features as analysis
from .analysis import plotting
from .components.line import SwitchedCutoff
from .errors import ConvergenceError
from .rigs import MEASURED_SPEEDS, van_helvoirt_2007
from .simulation.pack import piecewise_linear

__all__ = ["PAPER_SPEEDS", "SurgeRun", "run_paper_study"]

PAPER_SPEEDS = (15723.0, 19512.0)
SWITCHED = SwitchedCutoff(positive=1.4, negative=4.0, hysteresis=0.05)
SURGE_HEADER = ("| speed (rev/min) | model | throttle opening | surge frequency (Hz) "
                "| pipeline transients (Hz) | 3-6 Hz band (dB re Greitzer) |\n"
                "| --- | --- | --- | --- | --- | --- |")
LINE_HEADER = ("| speed (rev/min) | Greitzer opening | Greitzer ṁ (kg/s) | coupled opening "
               "| coupled ṁ (kg/s) |\n| --- | --- | --- | --- | --- |")
PIPELINE_BAND = (3.0, 6.0)  # Hz: "the signal components around 4 Hz" of the paper's Fig. 16
MODELS = ("Greitzer (Table 1)", "Greitzer + line, ω_l = 2/τ", "Greitzer + line, §4 variant")


@dataclass(frozen=True, eq=False)
class SurgeRun:
    """One simulated surge experiment and its analysis.

    Parameters
    ----------
    model : str
        Which model ran (one of the study's three).
    speed : float
        Rotor speed in rev/min.
    throttle_opening : float
        The throttle opening the run closed to.
    response : control.TimeResponseData
        The simulation.
    surge_frequency : float
        In Hz (NaN without surge).
    transient_frequency : float
        Of the pipeline transients after the flow reversals, in Hz (NaN without them).
    band_power : float
        p_c's power in the 3-6 Hz band in dB re the Greitzer model's.
    """

    model: str
    speed: float
    throttle_opening: float
    response: ct.TimeResponseData
    surge_frequency: float
    transient_frequency: float
    band_power: float


def _closing(start, end, duration=2.0):
    """Throttle opening closing linearly from ``start`` to ``end`` over ``duration`` s (its
    corner declared, so the simulation tracks it)."""
    return piecewise_linear([0.0, duration], [start, end])


def _run(model, rig, speed, opening, record, t_start, **options):
    res = rig.simulate(record, speed, _closing(0.6, opening), **options)
    try:
        transient = 1.0 / analysis.flow_reversals(res, t_start=t_start).mean_transient_period
    except ConvergenceError:  # the Greitzer model has no line transients
        transient = math.nan
    spectrum = analysis.power_spectrum(res, t_start=t_start)
    return SurgeRun(model, speed, opening, res, analysis.surge_frequency(res, t_start=t_start),
                    transient, spectrum.band_power(*PIPELINE_BAND))


def run_paper_study(out, *, record: float = 128.0, log=print):
    """Simulate the paper's surge study and write figures and ``REPORT.md`` to ``out``.

    Parameters
    ----------
    out : path-like
        Output folder (created).
    record : float, default 128.0
        Simulated time per run in s (the paper's 128 s records).
    log : callable
        Progress messages.

    Returns
    -------
    list of SurgeRun
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    greitzer, coupled = van_helvoirt_2007(pipeline=False), van_helvoirt_2007(pipeline=True)
    log("surge lines ...")
    lines = [greitzer.surge_line(MEASURED_SPEEDS), coupled.surge_line(MEASURED_SPEEDS)]
    t_start = min(20.0, 0.25 * record)
    runs = []
    for speed in PAPER_SPEEDS:
        # Throttle at 75 % of the Greitzer surge-line opening: well inside surge for all models.
        y_surge = 0.75 * float(np.interp(speed, lines[0].speed, lines[0].throttle_opening))
        log(f"simulating {speed:,.0f} rev/min, throttle opening {y_surge:.3f} ...")
        runs += [
            _run(MODELS[0], greitzer, speed, y_surge, record, t_start),
            _run(MODELS[1], coupled, speed, y_surge, record, t_start),
            _run(MODELS[2], coupled, speed, y_surge, record, t_start, pressure_dependent=True,
                 switched_cutoff=SWITCHED),
        ]
    log("figures ...")
    with _atomic.file_set(out) as staging:  # the figures and REPORT.md appear together
        _figures(staging, runs, lines, greitzer, coupled, t_start)
        (staging / "REPORT.md").write_text(_report(runs, lines, greitzer, coupled, record),
                                           encoding="utf-8")
    log(f"wrote {out / 'REPORT.md'} and figures")
    return runs


def _figures(out, runs, lines, greitzer, coupled, t_start):
    for speed in PAPER_SPEEDS:
        sel = {r.model: r.response for r in runs if r.speed == speed}
        fig = plotting.surge_figure(sel, t_window=(t_start, t_start + 8.0), t_start=t_start)
        fig.suptitle(f"Surge at {speed:,.0f} rev/min: compressor outlet pressure")
        fig.savefig(out / f"surge_{speed:.0f}.png", dpi=110)
        plt.close(fig)
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.5), layout="constrained", sharey=True)
    for ax, speed in zip(axes, PAPER_SPEEDS, strict=True):
        for r in (r for r in runs if r.speed == speed):
            analysis.limit_cycle(r.response, greitzer.p_ambient, label=r.model).plot(ax=ax)
        m = np.linspace(-2.5, 9.0, 300)
        ax.plot(m, greitzer.compressor.pressure_rise(m, speed) / 1e3, "k:", lw=1,
                label="characteristic")
        ax.set_title(f"{speed:,.0f} rev/min")
        ax.legend(fontsize="x-small")
    fig.suptitle("Surge limit cycles")
    fig.savefig(out / "limit_cycles.png", dpi=110)
    plt.close(fig)
    ax = plotting.compressor_map_plot(greitzer.compressor)
    ax.set_ylim(0.0, 140.0)
    plotting.throttle_lines_plot(coupled, [0.2, 0.3, 0.4, 0.6, 1.0], ax=ax)
    plotting.surge_line_plot(lines[0], ax=ax, color="k")
    plotting.surge_line_plot(lines[1], ax=ax, color="tab:red", ls="--", marker="^")
    for r in runs:
        if r.model == MODELS[0]:
            ax.plot(*_equilibrium_point(greitzer, r), "kx")
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))  # off the map
    ax.set_title("Reconstructed map, load lines and surge lines (x: simulated surge points)")
    ax.figure.savefig(out / "surge_line.png", dpi=110)
    plt.close(ax.figure)
    omega = np.logspace(-1, np.log10(300.0), 600)
    pick = ("p_c", "throttle_opening")
    cplt = None
    for label, rig in (("Greitzer (Table 1)", greitzer),
                       ("Greitzer + line, exact delay", coupled)):
        op = rig.equilibrium(PAPER_SPEEDS[0], 0.5)
        frd = rig.frequency_response(op, omega)[pick]
        cplt = ct.bode_plot(frd, label=label, ax=None if cplt is None else cplt.axes,
                            title=f"throttle opening → p_c, linearised at "
                                  f"{PAPER_SPEEDS[0]:,.0f} rev/min, y = 0.5")
    plotting.label_bode_axes(cplt, *pick)
    cplt.axes[0, 0].legend(loc="lower left", fontsize="small")  # below the curves
    cplt.figure.savefig(out / "bode.png", dpi=110)
    plt.close(cplt.figure)


def _equilibrium_point(rig, run):
    op = rig.equilibrium(run.speed, run.throttle_opening)
    return op.m_dot, op.pressure_rise / 1e3


def _report(runs, lines, greitzer, coupled, record):
    line = coupled.pipeline
    reference = {r.speed: r.band_power for r in runs if r.model == MODELS[0]}
    rows = "\n".join(
        f"| {r.speed:,.0f} | {r.model} | {r.throttle_opening:.3f} | {r.surge_frequency:.3f} | "
        + ("–" if math.isnan(r.transient_frequency) else f"{r.transient_frequency:.2f}")
        + f" | {10 * math.log10(r.band_power / reference[r.speed]):+.1f} |" for r in runs)
    surge = "\n".join(
        f"| {s:,.0f} | {g_y:.4f} | {g_m:.3f} | {c_y:.4f} | {c_m:.3f} |"
        for s, g_y, g_m, c_y, c_m in zip(lines[0].speed, lines[0].throttle_opening,
                                         lines[0].m_dot, lines[1].throttle_opening,
                                         lines[1].m_dot, strict=True))
    greitzer_b = ", ".join(f"{rig.greitzer_b(speed):.2f} ({label} at {speed:,.0f} rev/min)"
                           for label, rig in (("Greitzer", greitzer), ("coupled", coupled))
                           for speed in PAPER_SPEEDS)
    h_g, h_c = greitzer.helmholtz_frequency, coupled.helmholtz_frequency
    parameters = "\n".join(f"| {name} | {value} |" for name, value in (
        ("τ = L_p/c0", f"{line.tau * 1e3:.2f} ms"),
        ("Z0 = ρ0 c0/A_p", f"{line.Z0:.1f} Pa·s/m³"),
        ("R = R'·L_p/A_p", f"{line.resistance:.1f} Pa·s/m³"),
        ("ω_d = 1/(κτ)", f"{line.omega_d:.2f} rad/s"),
        ("ω_n = ω_d e^(R/2Z0)", f"{line.omega_n:.2f} rad/s"),
        ("ω_l = 2/τ", f"{line.omega_l:.2f} rad/s"),
        ("ω_l switched, 1.4/τ and 4/τ", f"{1.4 / line.tau:.1f} and {4 / line.tau:.1f} rad/s"),
        ("ω_H, Greitzer (V2 = 9.82 m³)", f"{h_g:.3f} rad/s ({h_g / (2 * math.pi):.3f} Hz)"),
        ("ω_H, coupled plenum (V2 = 7.62 m³)", f"{h_c:.3f} rad/s ({h_c / (2 * math.pi):.3f} Hz)"),
        ("Greitzer B", greitzer_b)))
    return f"""# Surge study: van Helvoirt & de Jager (2007) rig

Generated by `compressor-control paper`. The compressor map is a documented
reconstruction (the paper shows its map only as a figure), so the numbers below are the
model's, not measurements. Each run: {record:g} s at 256 Hz, the throttle closed from 0.6 to
the opening shown over 2 s; analysis from t = {min(20.0, 0.25 * record):g} s.

## Rig parameters

| quantity | value |
| --- | --- |
{parameters}

## Surge

Surge frequency: the inverse of the mean period between flow reversals. Pipeline
transients: frequency of the p_c oscillation after each flow reversal (high-passed at 1.5 Hz,
median spacing of its maxima, mean over the reversals). 3-6 Hz band: p_c power between 3 and
6 Hz (the paper's "signal components around 4 Hz") relative to the Greitzer model at the same
speed.

{SURGE_HEADER}
{rows}

## Natural surge line

{LINE_HEADER}
{surge}

## Figures

- `surge_15723.png`, `surge_19512.png`: p_c time series and PSD (the paper's Figs. 14-17)
- `limit_cycles.png`: limit cycles in the (ṁ_c, Δp) plane (Fig. 7)
- `surge_line.png`: the map with its speed lines, load lines and both surge lines
- `bode.png`: Bode of the linearised coupled system against the Greitzer model
"""
