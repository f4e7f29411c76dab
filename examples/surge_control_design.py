"""
Surge-controller design on the coupled model
============================================

A blow-off (bleed) valve at the compressor outlet, driven by a proportional controller on
the plenum pressure p_2, stabilises the van Helvoirt & de Jager (2007) rig at 15,723 rev/min
with the throttle at 0.30 — 3.3 % of compressor flow beyond the Greitzer model's natural
surge line, 2.7 % beyond the coupled model's. The design is done on the Greitzer model
(Table 1) and on the coupled Greitzer-pipeline model (Table 2): the root locus of the exact
characteristic roots (the line's delays exact), Bode and Nyquist with exact delays,
stability from the exact roots beside the Padé model's closed-loop poles and the Nyquist
count with the open-loop unstable poles, and the sign of stable integral action on either
side of the surge line. A gain chosen on the Greitzer model is then checked on the coupled
one, a line-aware gain is designed, and both are verified by nonlinear simulation: holding
the point beyond the surge line, quenching surge that is under way, and an industrial anti-
surge PI on a surge control line holding the rig off surge while it is throttled. Prints the
numbers and writes ``surge_control_*.png``.

Run: ``python examples/surge_control_design.py [--out DIR]``
"""

import argparse
import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from compressor_control import Actuator, IECValve, piecewise_linear
from compressor_control import surge_control as sc
from compressor_control.analysis import flow_reversals
from compressor_control.rigs import MEASURED_SPEEDS, van_helvoirt_2007

SPEED, THROTTLE, BIAS = 15723.0, 0.30, 0.1
BLEED = IECValve(kv=300.0, x_t=0.7, temperature=302.6)     # blow-off valve to atmosphere
VALVE = Actuator(time_constant=0.02, opening_rate=5.0, closing_rate=0.1)   # quick open, slow close


def rig(pipeline):
    return dataclasses.replace(van_helvoirt_2007(pipeline=pipeline), bleed_valve=BLEED,
                               actuators={"bleed_opening": VALVE})


closing = piecewise_linear([0.0, 5.0], [0.5, THROTTLE])


def p_control(gain, op, **options):
    return sc.proportional(gain, measurement="p_2", actuator="bleed_opening", setpoint=op.p_2,
                           bias=BIAS, **options)


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    rigs = {"Greitzer": rig(False), "Greitzer + line": rig(True)}
    ops = {k: r.equilibrium(SPEED, THROTTLE, bleed_opening=BIAS) for k, r in rigs.items()}
    # Each model has its own natural surge line (the line moves it: Sect. 4 of the paper).
    natural = {key: r.surge_line([SPEED]).m_dot[0] for key, r in rigs.items()}
    print(f"Operating point: {SPEED:,.0f} rev/min, throttle {THROTTLE}, bleed {BIAS}")
    windows = {}
    for key, r in rigs.items():
        op = ops[key]
        windows[key] = sc.stable_gain_range(r, op, actuator="bleed_opening", measurement="p_2")
        print(f"  {key}: compressor flow {op.m_dot:.3f} kg/s "
              f"({100 * (1 - op.m_dot / natural[key]):.1f} % below its natural surge line's "
              f"{natural[key]:.3f}); open-loop poles {np.round(r.poles(op)[:2], 3)}; "
              f"stable P gains {windows[key][0]:.3g} to {windows[key][1]:.3g} per Pa")
    k_greitzer = float(np.sqrt(np.prod(windows["Greitzer"])))
    k_line = float(np.sqrt(np.prod(windows["Greitzer + line"])))
    k_aggressive = 3e-4
    designs = {"Greitzer design": k_greitzer, "line-aware design": k_line,
               "aggressive Greitzer design": k_aggressive}
    print("Loop analysis (exact characteristic roots; P = open-loop RHP poles, N = CCW "
          "encirclements of -1, exact delays; the Padé-8 poles):")
    analyses = {}
    for name, gain in designs.items():
        for key, r in rigs.items():
            a = sc.analyse_loop(r, ops[key], p_control(gain, ops[key]))
            analyses[name, key] = a
            lo, hi = windows[key]
            print(f"  {name:27s} K = {gain:.3g} on {key:15s}: P = {a.open_loop_unstable}, "
                  f"N = {a.encirclements}, {'stable' if a.stable else 'UNSTABLE'}; gain range "
                  f"x{lo / gain:.2f} to x{hi / gain:.2f} "
                  f"({20 * np.log10(max(lo / gain, 1e-12)):+.1f} / "
                  f"{20 * np.log10(hi / gain):+.1f} dB); rightmost exact root "
                  f"{a.exact_roots[0]:.3f} (Padé 8: {a.closed_loop_poles[0]:.3f}); verdicts "
                  f"{'agree' if not a.disagreeing else 'disagree: ' + ', '.join(a.disagreeing)}")
    y_cl, m_cl, found = sc.closed_loop_surge_opening(rigs["Greitzer + line"], SPEED,
                                                     p_control(k_line, ops["Greitzer + line"]))
    print(f"Stable range with the line-aware controller (coupled model): down to throttle "
          f"{y_cl:.4f}, compressor flow {m_cl:.3f} kg/s "
          f"({100 * (1 - m_cl / natural['Greitzer + line']):.1f} % below the coupled model's "
          f"natural surge line, {100 * (1 - m_cl / natural['Greitzer']):.1f} % below the "
          f"Greitzer model's{'' if found else '; the end of the scanned range'})")
    _integral_action(rigs["Greitzer + line"], k_line)
    _root_locus(rigs, ops, designs, windows, analyses, out)
    _frequency_plots(analyses, out)
    _closed_loop(rigs, ops, k_line, k_aggressive, out)
    _anti_surge(out)


def _integral_action(coupled, kp):
    """The DC gain from bleed to p_2 changes sign at the surge line: so does the sign of
    integral action that is stable."""
    print("PI on the coupled model (kp of the line-aware design, ki = ±1e-6 per Pa s):")
    for throttle in (0.45, THROTTLE):
        op = coupled.equilibrium(SPEED, throttle, bleed_opening=BIAS)
        g0 = np.real(sc.plant(coupled, op, actuator="bleed_opening", measurement="p_2")(0))
        verdicts = []
        for ki in (1e-6, -1e-6):
            pi = sc.pi_controller(kp, ki, measurement="p_2", actuator="bleed_opening",
                                  setpoint=op.p_2, bias=BIAS)
            a = sc.analyse_loop(coupled, op, pi)
            verdicts.append(f"ki = {ki:+.0e}: {'stable' if a.stable else 'UNSTABLE'} "
                            f"(P = {a.open_loop_unstable}, N = {a.encirclements})")
        print(f"  throttle {throttle}: DC gain {g0:+.0f} Pa per unit opening; "
              + "; ".join(verdicts))


def _root_locus(rigs, ops, designs, windows, analyses, out):
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.5), layout="constrained", sharey=True)
    for ax, (key, r) in zip(axes, rigs.items(), strict=True):
        # The exact characteristic roots over the gains, traced (python-control's
        # PoleZeroData); the closed-loop roots of each design from its loop analysis.
        gains = np.linspace(0.0, 2.0 * windows[key][1], 300)
        locus = sc.root_locus(r, ops[key], actuator="bleed_opening", measurement="p_2",
                              gains=gains)
        locus.plot(ax=ax, title=None)
        handles = []
        for name, gain in designs.items():
            roots = analyses[name, key].exact_roots
            handles += ax.plot(roots.real, roots.imag, "o", mfc="none",
                               label=f"{name}, K = {gain:.2g}")
        ax.set_xlim(-25, 10)
        ax.set_ylim(-45, 45)
        ax.set_title(f"{key}: root locus of the P gain (exact roots)")
        ax.set_xlabel("Re s (rad/s)")
        ax.set_ylabel("Im s (rad/s)")
        ax.legend(handles=handles, fontsize="x-small", loc="lower left")
    fig.savefig(out / "surge_control_root_locus.png", dpi=110)


def _frequency_plots(analyses, out):
    fig = plt.figure(figsize=(11.0, 5.0), layout="constrained")
    grid = fig.add_gridspec(2, 2)
    ax_m, ax_p, ax_n = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[1, 0]), fig.add_subplot(
        grid[:, 1])
    for (name, key), a in analyses.items():
        if name != "line-aware design":
            continue
        w = a.loop.omega[1:]
        L = a.loop.frdata[0, 0, 1:]
        (line,) = ax_m.loglog(w, np.abs(L), label=key)
        ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(L))), color=line.get_color())
        ax_n.plot(L.real, L.imag, color=line.get_color(), label=f"{key}, ω > 0")
        ax_n.plot(L.real, -L.imag, color=line.get_color(), lw=0.6, ls="--")
    ax_m.axhline(1.0, color="0.6", lw=0.8)
    ax_m.set_ylabel("|L(jω)|")
    ax_m.set_title("line-aware P design, L = -K G with exact delays")
    ax_m.legend(fontsize="small")
    ax_p.set_ylabel("∠L (deg)")
    ax_p.set_xlabel("ω (rad/s)")
    ax_p.set_xlim(ax_m.get_xlim())
    ax_n.plot([-1], [0], "r+", ms=12)
    ax_n.set_xlim(-3, 1.5)
    ax_n.set_ylim(-2.5, 2.5)
    ax_n.set_title("Nyquist: P = 2, so 2 CCW encirclements of -1")
    ax_n.set_xlabel("Re L")
    ax_n.set_ylabel("Im L")
    ax_n.legend(fontsize="small")
    fig.savefig(out / "surge_control_nyquist.png", dpi=110)


def _closed_loop(rigs, ops, k_line, k_aggressive, out):
    fig, axes = plt.subplots(3, 1, figsize=(11.0, 8.0), layout="constrained", sharex=True)
    coupled, op = rigs["Greitzer + line"], ops["Greitzer + line"]
    runs = {
        "no control": coupled.simulate(60.0, SPEED, closing, bleed_opening=BIAS),
        "line-aware P from t = 0": coupled.simulate(
            60.0, SPEED, closing, bleed_opening=BIAS, controller=p_control(k_line, op)),
        "line-aware P switched on at 20 s": coupled.simulate(
            60.0, SPEED, closing, bleed_opening=BIAS,
            controller=p_control(k_line, op, start_time=20.0)),
        "aggressive Greitzer gain": coupled.simulate(
            60.0, SPEED, closing, bleed_opening=BIAS, controller=p_control(k_aggressive, op)),
    }
    print("Nonlinear closed loop on the coupled model (throttle 0.5 -> 0.30 in 5 s):")
    for label, res in runs.items():
        rev = flow_reversals(res).to_reverse
        late = res.time > 50.0
        print(f"  {label:34s}: flow reversals {rev.size:2d} (after 22 s: "
              f"{np.sum(rev > 22.0)}), min m_c {res.outputs[0].min():6.3f} kg/s, p_c "
              f"peak-to-peak over the last 10 s {np.ptp(res.outputs[1][late]):8.1f} Pa")
        i = res.output_labels.index("bleed_position")
        axes[0].plot(res.time, res.outputs[0], lw=1, label=label)
        axes[1].plot(res.time, res.outputs[1] / 1e3, lw=1)
        axes[2].plot(res.time, res.outputs[i], lw=1)
    axes[0].set_ylabel("ṁ_c (kg/s)")
    axes[1].set_ylabel("p_c (kPa)")
    axes[2].set_ylabel("bleed position (fraction of travel)")
    axes[2].set_xlabel("time (s)")
    axes[0].legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))  # off data
    axes[0].set_title("Coupled model, 15,723 rev/min, throttle closed to 0.30")
    fig.savefig(out / "surge_control_closed_loop.png", dpi=110)


def _anti_surge(out):
    coupled = dataclasses.replace(rig(True))
    surge_line = coupled.surge_line(MEASURED_SPEEDS)
    control_line = sc.SurgeControlLine(surge_line, margin=0.1)
    ctrl = sc.anti_surge_controller(control_line, kp=1.0, ki=2.0)

    throttling = piecewise_linear([0.0, 30.0], [0.6, 0.2])
    res = coupled.simulate(60.0, SPEED, throttling, controller=ctrl)
    m, p = res.outputs[0], res.outputs[1]
    margin = m / np.interp(p - coupled.p_ambient, surge_line.pressure_rise, surge_line.m_dot) - 1
    i = res.output_labels.index("bleed_position")
    print(f"Anti-surge PI (kp = 1, ki = 2 per kg/s, control line 10 % from the surge line), "
          f"throttle 0.6 -> 0.2 in 30 s: {flow_reversals(res).to_reverse.size} flow reversals, "
          f"smallest surge margin {100 * margin[res.time > 5].min():.1f} %, final margin "
          f"{100 * margin[-1]:.1f} % with the bleed {res.outputs[i][-1]:.3f} open")
    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(11.0, 4.2), layout="constrained")
    ax_t.plot(res.time, 100 * margin, label="surge margin (%)")
    ax_t.plot(res.time, 100 * res.outputs[i], label="bleed position (%)")
    ax_t.plot(res.time, 100 * throttling(res.time), label="throttle (%)")
    ax_t.set_xlabel("time (s)")
    ax_t.set_ylabel("percent (%)")
    ax_t.legend(fontsize="small")
    dp = np.linspace(30e3, 110e3, 100)
    ax_m.plot(surge_line.m_dot, surge_line.pressure_rise / 1e3, "k-s", label="surge line")
    ax_m.plot(control_line.flow(dp), dp / 1e3, "g--", label="control line (+10 %)")
    ax_m.plot(m, (p - coupled.p_ambient) / 1e3, lw=1, label="operating point")
    ax_m.set_xlabel("ṁ_c (kg/s)")
    ax_m.set_ylabel("Δp_c (kPa)")
    ax_m.legend(fontsize="small")
    fig.suptitle("Industrial anti-surge control: PI on the bleed valve, quick-open/slow-close")
    fig.savefig(out / "surge_control_anti_surge.png", dpi=110)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Surge-controller design on the coupled model")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    main(parser.parse_args().out)
