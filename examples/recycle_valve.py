"""
Anti-surge control through a recycle valve
==========================================

The standard industrial anti-surge line: a valve from the discharge (the plenum) back to
the compressor's suction, so that the compressor keeps its flow while the process takes
less. The coupled rig (Table 2) gets a 5 m suction line from the reservoir into a 2 m³
suction drum at the compressor inlet, and a recycle valve (IEC, Kv 600 m³/h) from the
plenum into that drum, quick to open and slow to close. A PI controller on the distance to
a surge control line 10 % in flow to the right of the rig's surge line drives it while
the throttle closes from 0.6 to 0.2 in 30 s, far beyond the surge line. With the gains
that hold the bleed valve on its line (``examples/anti_surge.toml``, kp = 1, ki = 2) the
recycle valve keeps the rig out of surge but cycles on its closing-rate limit; with
kp = 0.3, ki = 0.5 it settles on the control line.

Prints the surge lines with the recycle valve shut and held half open, and per run the
flow reversals, the smallest surge margin, the valve's swing over the last 10 s and, where
it settles, the flows' balance (ṁ_c = ṁ_t + ṁ_r), the valve's opening and the
linearisation's rightmost pole there. Writes ``recycle_valve.png``.

Run: ``python examples/recycle_valve.py [--out DIR]``
"""

import argparse
import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from compressor_control import Actuator, IECValve, Volume, piecewise_linear
from compressor_control import surge_control as sc
from compressor_control.analysis import flow_reversals
from compressor_control.rigs import MEASURED_SPEEDS, van_helvoirt_2007

SPEED, T_FINAL = 15723.0, 60.0
RECYCLE = IECValve(kv=600.0, x_t=0.7, temperature=302.6)
VALVE = Actuator(time_constant=0.02, opening_rate=5.0, closing_rate=0.1)  # quick open


def rig():
    """Table 2's rig with a suction line into a drum at the inlet, and the recycle valve."""
    base = van_helvoirt_2007()
    line = base.pipeline
    suction = dataclasses.replace(line, length=5.0, density=1.2, omega_l=2.0 / (5.0 / 343.0),
                                  resistance=line.resistance * 5.0 / line.length)
    return dataclasses.replace(base, suction_line=[suction, Volume(2.0, 343.0)],
                               recycle_valve=RECYCLE, actuators={"recycle_opening": VALVE})


def main(out: Path) -> None:
    system = rig()
    surge_line = system.surge_line(MEASURED_SPEEDS)
    held = system.surge_line([SPEED], recycle_opening=0.5)
    k = list(MEASURED_SPEEDS).index(SPEED)
    print(f"surge line at {SPEED:,.0f} rev/min: throttle {surge_line.throttle_opening[k]:.3f} "
          f"(compressor flow {surge_line.m_dot[k]:.3f} kg/s) with the recycle valve shut; "
          f"throttle {held.throttle_opening[0]:.3f} (compressor flow {held.m_dot[0]:.3f} kg/s) "
          "with it half open")
    control_line = sc.SurgeControlLine(surge_line, margin=0.1)
    controllers = {"no control": None}
    for kp, ki in ((1.0, 2.0), (0.3, 0.5)):
        controllers[f"anti-surge PI, kp {kp:g}, ki {ki:g}"] = sc.anti_surge_controller(
            control_line, kp=kp, ki=ki, actuator="recycle_opening")
    throttling = piecewise_linear([0.0, 30.0], [0.6, 0.2])
    runs = {label: system.simulate(T_FINAL, SPEED, throttling, controller=c)
            for label, c in controllers.items()}
    for label, res in runs.items():
        out_ = {name: res.outputs[i] for i, name in enumerate(res.output_labels)}
        reversals = flow_reversals(res).to_reverse.size
        line = f"{label}: {reversals} flow reversals"
        if reversals == 0:
            margin = _margin(system, surge_line, out_)
            swing = np.ptp(out_["recycle_position"][res.time > T_FINAL - 10.0])
            line += (f", smallest surge margin {100 * margin[res.time > 5].min():.1f} %, valve "
                     f"swing {swing:.2g} over the last 10 s")
        if reversals == 0 and swing < 1e-3:
            opening = float(out_["recycle_position"][-1])
            op = system.equilibrium(SPEED, 0.2, recycle_opening=opening)
            line += (f"; at {T_FINAL:g} s ṁ_c = {out_['m_c'][-1]:.4f} = ṁ_t "
                     f"{out_['m_t'][-1]:.4f} + ṁ_r {out_['m_r'][-1]:.4f} kg/s, the valve "
                     f"{opening:.3f} open, rightmost pole there {system.poles(op)[0]:.3f} rad/s")
        print(line)
    out.mkdir(parents=True, exist_ok=True)
    figure(system, surge_line, control_line, runs, throttling).savefig(
        out / "recycle_valve.png", dpi=110)
    print(f"wrote {out / 'recycle_valve.png'}")


def _margin(system, surge_line, out_):
    """ṁ_c over the surge line's flow at the same pressure rise, less one."""
    rise = out_["p_c"] - system.p_ambient
    return out_["m_c"] / np.interp(rise, surge_line.pressure_rise, surge_line.m_dot) - 1.0


def figure(system, surge_line, control_line, runs, throttling):
    """The controlled runs in time, and every run in the compressor map."""
    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(11.0, 4.2), layout="constrained")
    time = next(iter(runs.values())).time
    ax_t.plot(time, 100 * throttling(time), "k:", label="throttle (%)")
    for (label, res), color in zip(list(runs.items())[1:], ("C1", "C2"), strict=True):
        out_ = {name: res.outputs[i] for i, name in enumerate(res.output_labels)}
        gains = label.removeprefix("anti-surge PI, ")
        ax_t.plot(res.time, 100 * _margin(system, surge_line, out_), color=color, lw=0.8,
                  label=f"surge margin (%), {gains}")
        ax_t.plot(res.time, 100 * out_["recycle_position"], color=color, ls="--", lw=0.8,
                  label=f"recycle valve (%), {gains}")
    ax_t.set_xlabel("time (s)")
    ax_t.set_ylabel("percent (%)")
    ax_t.legend(fontsize="small")
    dp = np.linspace(30e3, 70e3, 100)
    ax_m.plot(surge_line.m_dot, surge_line.pressure_rise / 1e3, "k-s", label="surge line")
    ax_m.plot(control_line.flow(dp), dp / 1e3, "g--", label="control line (+10 %)")
    for label, r in runs.items():
        ax_m.plot(r.outputs[0], (r.outputs[1] - system.p_ambient) / 1e3, lw=0.8, label=label)
    ax_m.set_xlim(-2.0, 9.0)
    ax_m.set_ylim(20.0, 75.0)
    ax_m.set_xlabel("ṁ_c (kg/s)")
    ax_m.set_ylabel("Δp_c = p_c - p_1 (kPa)")
    ax_m.legend(fontsize="small", loc="lower left")
    fig.suptitle("Anti-surge control through a recycle valve: PI on the surge control line")
    return fig


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Anti-surge control through a recycle valve")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    main(parser.parse_args().out)
