"""The paper's surge study (van Helvoirt & de Jager 2007, §2.3 and §4) in one call.

Greitzer model (Table 1) and combined Greitzer-pipeline model (Table 2) of the
test rig, driven into surge by closing the butterfly valve, at 15,723 and
19,512 rev/min; the combined model with ω_l = 2/τ and with the §4 variant
(pressure-dependent line parameters and ω_l switched between 1.4/τ and 4/τ by
the sign of the flow); and beyond the paper, the combined model whose line carries
Vardy–Brown turbulent friction instead of the low-pass (issue #11), against the method of
characteristics with the same friction. Figures and ``REPORT.md`` are written to one folder.
"""

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from . import _atomic
from .analysis import features as analysis
from .analysis import plotting
from .analysis.transients import ReversalTransients, reversal_transients, ring_down
from .calibration.calibrate import into_surge
from .calibration.sensitivity import feature_values
from .components.friction import VardyBrownFriction
from .components.line import SwitchedCutoff
from .components.rotor import Rotor
from .errors import ConvergenceError
from .rigs import MEASURED_SPEEDS, van_helvoirt_2007
from .simulation.moc import Boundary, simulate_line

__all__ = ["PAPER_SPEEDS", "SurgeRun", "run_paper_study"]

PAPER_SPEEDS = (15723.0, 19512.0)
SWITCHED = SwitchedCutoff(positive=1.4, negative=4.0, hysteresis=0.05)
SURGE_HEADER = ("| speed (rev/min) | model | throttle opening | surge frequency (Hz) "
                "| transient into reverse (Hz) | 3-6 Hz band (dB re Greitzer) |\n"
                "| --- | --- | --- | --- | --- | --- |")
LINE_HEADER = ("| speed (rev/min) | Greitzer opening | Greitzer ṁ (kg/s) | coupled opening "
               "| coupled ṁ (kg/s) |\n| --- | --- | --- | --- | --- |")
PIPELINE_BAND = (3.0, 6.0)  # Hz: "the signal components around 4 Hz" of the paper's Fig. 16
ROTOR_HEADER = ("| k_r | drive torque (N·m) | speed (rev/min), swing | mean dN/dt in reverse flow "
                "(rev/min/s) | in forward flow | surge frequency (Hz) |\n"
                "| --- | --- | --- | --- | --- | --- |")
MODELS = ("Greitzer (Table 1)", "Greitzer + line, ω_l = 2/τ", "Greitzer + line, §4 variant",
          "Greitzer + line, Vardy–Brown friction")
#: The free spool of the rotor section: inertia in kg·m² (the paper gives none: the order of
#: a 1 MW motor's rotor referred through its gearbox) and the reverse-flow torque ratios.
ROTOR_INERTIA, REVERSE_TORQUE_RATIOS = 1.0, (1.0, 6.0)
#: Air at the line's 302.6 K: 1.86e-5 Pa·s (Sutherland's law).
AIR_VISCOSITY = 1.86e-5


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
    transients : ReversalTransients
        The pipeline transients after the flow reversals
        (:func:`~compressor_control.analysis.reversal_transients`).
    transient_frequency : float
        Their mean damped frequency after the reversals into reverse flow, in Hz (NaN where
        none was found: the Greitzer model has no line).
    band_power : float
        p_c's power in the 3-6 Hz band in dB re the Greitzer model's.
    """

    model: str
    speed: float
    throttle_opening: float
    response: ct.TimeResponseData
    surge_frequency: float
    transients: ReversalTransients
    transient_frequency: float
    band_power: float



def _run(model, rig, speed, opening, record, t_start, **options):
    res = rig.simulate(record, speed, into_surge(opening), **options)
    transients = reversal_transients(res, t_start=t_start)
    try:
        transient = transients.into_reverse.mean_frequency
    except ConvergenceError:  # the Greitzer model has no line transients
        transient = math.nan
    spectrum = analysis.power_spectrum(res, t_start=t_start)
    return SurgeRun(model, speed, opening, res, analysis.surge_frequency(res, t_start=t_start),
                    transients, transient, spectrum.band_power(*PIPELINE_BAND))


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
    frictional = friction_rig(coupled, lines[1])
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
            _run(MODELS[3], frictional, speed, y_surge, record, t_start),
        ]
    log("line transients (the MOC reference) ...")
    reversal = _reversal_transients(runs, frictional, t_start)
    lines_alone = line_transients(coupled.pipeline, frictional.pipeline)
    log("figures ...")
    with _atomic.file_set(out) as staging:  # the figures and REPORT.md appear together
        _figures(staging, runs, lines, greitzer, coupled, t_start)
        _reversal_figure(staging, reversal)
        (staging / "REPORT.md").write_text(
            _report(runs, lines, greitzer, coupled, record)
            + _friction_report(frictional.pipeline, lines_alone)
            + _transient_report(runs)
            + _mode_report(coupled, frictional, runs)
            + _rotor_report(coupled, runs, record, t_start), encoding="utf-8")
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
    ax.set_title("Reconstructed map, load lines and surge lines (x: the runs' operating "
                 "points)")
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

Surge frequency: the inverse of the mean period between flow reversals. Transient into
reverse: the damped frequency of the line's ringing after each reversal into reverse flow, a
damped-mode fit (see "Pipeline transients after the flow reversals" below), mean over the
reversals. 3-6 Hz band: p_c power between 3 and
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
- `line_transient.png`: the line's transient after a flow reversal, the paper's low-pass
  against Vardy–Brown friction and the MOC line
"""


# -- beyond the paper: the line with physical friction (issue #11) ----------------------------

def friction_rig(coupled, surge_line):
    """The coupled rig with Vardy–Brown friction in the line instead of the low-pass: about
    the line's flow on the coupled surge line at the first paper speed (Re ≈ 9e5), its
    resistance the tangent of Blasius' law there."""
    flow = float(np.interp(PAPER_SPEEDS[0], surge_line.speed, surge_line.m_dot))
    line = coupled.pipeline
    turbulent = dataclasses.replace(line, omega_l=math.inf, resistance=None,
                                    friction=VardyBrownFriction(AIR_VISCOSITY, 1e5))
    return dataclasses.replace(coupled, pipeline=turbulent.at_flow(flow / line.density))


def line_transients(paper_line, friction_line):
    """The line alone after a 1 % cut of its mean flow (the pressure held at the plenum end):
    the frequency (1/period) and the log decrements over the first and the first five cycles
    of p_i, for the paper's low-pass, the
    friction lead-lags and the MOC with the same friction (128 reaches)."""
    law = friction_line.friction
    q0 = law.mean_flow(friction_line.density, friction_line.area)
    inflow = lambda t: q0 if t <= 0 else 0.99 * q0  # noqa: E731
    t_final = 12 * 4 * friction_line.tau
    moc = simulate_line(friction_line, t_final, reaches=128, inlet=Boundary("flow", inflow),
                        outlet=Boundary("pressure", 0.0))
    drop = float(law.secant(0.99 * q0, friction_line.density, friction_line.area)) \
        * friction_line.length * 0.99 * q0
    paper = paper_line
    found = {}
    for label, response, final, cycles in (
            ("ω_l = 2/τ (the paper)", paper.simulate(t_final, q_i=inflow),
             paper.resistance * 0.99 * q0, 5),
            ("Vardy–Brown lead-lags", friction_line.simulate(t_final, q_i=inflow),
             friction_line.resistance * 0.99 * q0, 5),
            ("MOC, Vardy–Brown friction", moc, drop, 5)):
        ring = ring_down(response, "p_i", final=final, cycles=cycles + 1)
        found[label] = (1.0 / ring.period, ring.decrement(1), ring.decrement(cycles))
    return found


def _reversal_transients(runs, frictional, t_start):
    """p_c about the first reversal into reverse flow after ``t_start`` at the first paper
    speed: the ω_l = 2/τ and friction runs, and the rig with the MOC line (32 reaches)."""
    speed = PAPER_SPEEDS[0]
    picked = {r.model: r for r in runs if r.speed == speed and r.model in MODELS[1::2]}
    moc = frictional.simulate(t_start + 4.0, speed,
                              into_surge(picked[MODELS[3]].throttle_opening),
                              line_model="moc", reaches=32)
    responses = {"ω_l = 2/τ (the paper)": picked[MODELS[1]].response,
                 "Vardy–Brown lead-lags": picked[MODELS[3]].response,
                 "MOC line, Vardy–Brown friction": moc}
    windows = {}
    for label, response in responses.items():
        t0 = analysis.flow_reversals(response, t_start=t_start).to_reverse[0]
        keep = (response.time >= t0 - 0.2) & (response.time <= t0 + 1.2)
        p_c = np.asarray(response.outputs)[list(response.output_labels).index("p_c")]
        windows[label] = (response.time[keep] - t0, p_c[keep])
    return windows


def _reversal_figure(out, windows):
    fig, ax = plt.subplots(figsize=(8.0, 4.0), layout="constrained")
    for (label, (t, p_c)), style in zip(windows.items(), ("-", "-", "--"), strict=True):
        ax.plot(t, p_c / 1e3, style, lw=1.2, label=label)
    ax.set_xlabel("time since the flow reversal (s)")
    ax.set_ylabel("p_c (kPa)")
    ax.set_title(f"The line's transient after a flow reversal, {PAPER_SPEEDS[0]:,.0f} rev/min")
    ax.legend(fontsize="small", loc="upper right")
    fig.savefig(out / "line_transient.png", dpi=110)
    plt.close(fig)


def _friction_report(line, transients):
    rows = "\n".join(f"| {label} | {f:.3f} | {d1:.3f} | {d5:.3f} |"
                     for label, (f, d1, d5) in transients.items())
    return f"""
## Line damping from physics (beyond the paper)

The model "{MODELS[3]}" replaces the low-pass by Vardy–Brown turbulent friction
about the line's flow on the coupled surge line at {PAPER_SPEEDS[0]:,.0f} rev/min
(Re = {line.friction.reynolds:.3g}, μ = {AIR_VISCOSITY:g} Pa·s), realised as
{line.friction_count} lead-lags in G per end, with the tangent of Blasius' law there,
R = {line.resistance:.1f} Pa·s/m³ (the paper's secant at its own flow: 146.8). Its surge rows
are in the table above. The line alone after a 1 % cut of that flow, the plenum pressure held
(frequency 1/period; log decrements over the first cycle and the first five):

| line model | transient frequency (Hz) | log decrement, 1st cycle | log decrement, 5 cycles |
| --- | --- | --- | --- |
{rows}

`line_transient.png`: p_c after a flow reversal in the coupled rig with each line.
"""


def _transient_report(runs):
    """The damped-mode fits of the line's ringing after the reversals, by direction."""
    rows = []
    for r in (r for r in runs if r.model != MODELS[0]):
        into, recovery = r.transients.into_reverse, r.transients.recovery
        rows.append(f"| {r.speed:,.0f} | {r.model} | {_fit_cells(into)} | "
                    f"{_found(recovery)} |")
    by_speed = {r.speed: r for r in runs if r.model == MODELS[1]}
    low, high = (by_speed[speed].transient_frequency for speed in PAPER_SPEEDS)
    scatter = [np.median(by_speed[speed].transients.into_reverse.window_scatter)
               if by_speed[speed].transients.into_reverse.times.size else math.nan
               for speed in PAPER_SPEEDS]
    recovered = sum(by_speed[speed].transients.recovery.times.size for speed in PAPER_SPEEDS)
    window = by_speed[PAPER_SPEEDS[0]].transients
    recovery = ("The recovery has no free ring-down to fit: the flow is still climbing to the "
                "forward branch while p_c oscillates, so the fitted mode moves with the window "
                "by more than 10 % and every recovery is reported as missed." if recovered == 0
                else f"After the recovery the paper's line gives a free ring-down at "
                     f"{recovered} reversals only (see the table): the flow is still climbing "
                     f"to the forward branch while p_c oscillates.")
    return f"""
## Pipeline transients after the flow reversals

After each flow reversal, eight damped exponentials are fitted to p_c (the matrix pencil)
over the first 70, 80, 90 and 100 % of a window of 0.3 surge periods (cut at the next
reversal; {window.window:.3f} s at {PAPER_SPEEDS[0]:,.0f} rev/min); the transient is the ringing
mode (ζ ≤ 0.5) between 3 surge frequencies ({window.band[0]:.2f} Hz there) and a quarter of the
sampling rate ({window.band[1]:g} Hz) that carries most of the whole window, followed into
the shorter three; the medians are reported. A reversal counts only where the mode stays within
10 % of its pole in all four (window scatter: the largest distance over the pole's magnitude):
a free ring-down does not depend on the window, a response still forced by the flow's change
does, and so does a line whose damping changes within the window (the §4 variant's relay
switches ω_l at each reversal). Greitzer's model has no line (not listed).
Frequencies are damped, Im(s)/2π, in Hz; ± is the spread over the reversals; the recovery
column gives the reversals where a transient was found.

| speed (rev/min) | model | into reverse: f (Hz) | ζ | window scatter | found | recovery |
| --- | --- | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

{_speed_comparison(low, high, scatter)} {recovery}
"""


def _speed_comparison(low, high, scatter):
    """The paper line's transient into reverse at the two speeds, against the estimate's own
    window scatter (a difference below it is not resolved)."""
    if math.isnan(low) or math.isnan(high):
        return "Into reverse the paper's line (ω_l = 2/τ) gave no transient at one speed."
    apart, resolution = abs(high / low - 1), max(scatter)
    verdict = (f"less than the fit's own window scatter ({scatter[0]:.1%} and {scatter[1]:.1%}):"
               " these fits do not resolve a speed dependence at that level (other window "
               "lengths and estimators move each frequency by several per cent)"
               if apart < resolution else
               f"more than the fit's window scatter ({scatter[0]:.1%} and {scatter[1]:.1%})")
    return (f"Into reverse, the paper's line (ω_l = 2/τ) rings at {low:.3f} Hz at "
            f"{PAPER_SPEEDS[0]:,.0f} and {high:.3f} Hz at {PAPER_SPEEDS[1]:,.0f} rev/min: "
            f"{apart:.1%} apart, {verdict} (the paper measured the duration independent of "
            "speed within 1.5 %).")


def _found(fits):
    return f"{fits.times.size}/{fits.times.size + fits.missed.size}"


def _fit_cells(fits):
    """Four table cells: frequency, damping ratio, window scatter, reversals found."""
    if fits.times.size == 0:
        return f"– | – | – | {_found(fits)}"
    return (f"{fits.mean_frequency:.3f} ± {fits.frequency_spread:.3f} | "
            f"{fits.mean_damping_ratio:.3f} ± {fits.damping_spread:.3f} | "
            f"{np.median(fits.window_scatter):.1%} | {_found(fits)}")


def _mode_report(coupled, frictional, runs):
    """The line's first mode in the linearised coupled rig at each run's equilibrium."""
    rows = []
    for model, rig in ((MODELS[1], coupled), (MODELS[3], frictional)):
        for r in (r for r in runs if r.model == model):
            mode = feature_values(rig, speed=r.speed, throttle_opening=r.throttle_opening,
                                  features=["transient_frequency", "transient_damping"])
            rows.append(f"| {r.speed:,.0f} | {model} | {mode['transient_frequency']:.3f} | "
                        f"{mode['transient_damping']:.4f} |")
    return f"""
## The line's mode in the linearised rig

The pole of the coupled rig's linearisation (Padé order 12) at the equilibrium of each run's
throttle opening nearest the line's own first resonance (|s|/2π: the undamped frequency),
against which the fits of the records above can be read. The equilibria lie beyond the surge
line; a negative damping ratio is a mode that grows there, fed by the characteristic's
positive slope, which the low-pass at ω_l = 2/τ damps away and the physical friction does
not.

| speed (rev/min) | model | frequency (Hz) | damping ratio |
| --- | --- | --- | --- |
{chr(10).join(rows)}
"""


def _rotor_report(coupled, runs, record, t_start):
    """The coupled rig with a free spool at the paper's first speed: the speed swing and the
    surge frequency against constant speed, for two reverse-flow torque laws."""
    run = next(r for r in runs if r.model == MODELS[1])
    settled = run.response.time >= t_start
    rows = []
    for ratio in REVERSE_TORQUE_RATIOS:
        free = dataclasses.replace(coupled, rotor=Rotor(ROTOR_INERTIA,
                                                        reverse_torque_ratio=ratio))
        # The drive torque that holds the mean speed: the torque law's mean over the
        # constant-speed run's surge cycles.
        drive = float(np.mean(free.compressor_torque(run.response.outputs[0][settled],
                                                     run.speed)))
        res = free.simulate(record, run.speed, into_surge(run.throttle_opening),
                            drive_torque=drive)
        late = res.time >= t_start
        speed = res.outputs[res.output_labels.index("speed")][late]
        rate = np.gradient(speed, res.time[late])
        reverse = res.outputs[0][late] < 0.0
        frequency = analysis.surge_frequency(res, t_start=t_start)
        rows.append(f"| {ratio:g} | {drive:.1f} | {speed.min():,.0f}–{speed.max():,.0f} "
                    f"({np.ptp(speed) / run.speed:.1%}) | {rate[reverse].mean():+.0f} | "
                    f"{rate[~reverse].mean():+.0f} | {frequency:.4f} "
                    f"({frequency / run.surge_frequency - 1:+.1%}) |")
    return f"""
## Rotor-speed variation

The paper's first suspect for its remaining mismatch: the rotor slows during reverse flow. The
coupled rig (ω_l = 2/τ) at {run.speed:,.0f} rev/min with a free spool of J = {ROTOR_INERTIA:g}
kg·m² (the paper gives none) and Gravdahl & Egeland's compressor torque σ r_2² ω ṁ, k_r times
that per kg/s in reverse flow; the constant drive torque holds the mean speed (the torque
law's mean over the constant-speed cycles). Surge frequency at constant speed:
{run.surge_frequency:.4f} Hz.

{ROTOR_HEADER}
{chr(10).join(rows)}

With k_r = 1 the speed rises in reverse flow (|ṁ| there stays below its cycle mean); the
paper's observation takes a reverse-flow torque several times Euler's (k_r = 6 here).
"""
