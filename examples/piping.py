"""
Piping chains: a second segment, a volume, a suction line, no plenum
====================================================================

The paper models its 41.9 m discharge piping only up to the first diameter change (15.4 m,
Table 2). Here the same rig with more of its piping: one discharge line (Table 2); the line
followed by a 2 m³ volume and a second, wider 10 m segment (3.3 m³ more for the compressor
to fill: its surge is slower); Table 2 with a 6 m suction line from the inlet reservoir; and
the second termination of the paper's Sect. 3.3, Table 2's line ending in the throttle
without a plenum (the line's own 1.1 m³ is then all the compressor fills). Writes
``piping_chain.png`` (how the elements are joined), ``piping_bode.png`` (throttle → p_c,
exact delays), ``piping_surge.png`` (p_c in deep surge) and prints the surge lines.

Run: ``python examples/piping.py [--out DIR]``
"""

import argparse
import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from compressor_control.analysis import surge_frequency
from compressor_control.calibration.calibrate import into_surge
from compressor_control.components.piping import Volume
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0


def rigs():
    table2 = van_helvoirt_2007()
    line = table2.pipeline
    wider = dataclasses.replace(line, length=10.0, area=0.126,
                                resistance=line.resistance * 10.0 / 15.4 * (0.0707 / 0.126) ** 2)
    wider = dataclasses.replace(wider, omega_l=2.0 / wider.tau)
    suction = dataclasses.replace(line, length=6.0, density=1.204, speed_of_sound=343.2,
                                  resistance=line.resistance * 6.0 / 15.4)
    suction = dataclasses.replace(suction, omega_l=2.0 / suction.tau)
    return {"one line (Table 2)": table2,
            "line, volume, second segment": dataclasses.replace(
                table2, pipeline=[line, Volume(2.0, table2.sound_speed), wider]),
            "Table 2 and a suction line": dataclasses.replace(table2, suction_line=suction),
            "Table 2's line to the throttle, no plenum": dataclasses.replace(
                table2, plenum_volume=None)}


def main(out: Path) -> None:
    systems = rigs()
    out.mkdir(parents=True, exist_ok=True)
    chain_figure().savefig(out / "piping_chain.png", dpi=110)
    omega = np.logspace(-1, np.log10(300.0), 500)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8.0, 6.0), layout="constrained")
    opening = None
    for label, system in systems.items():
        surge = system.surge_line([SPEED])
        opening = 0.75 * float(surge.throttle_opening[0]) if opening is None else opening
        print(f"{label}: surge line at {SPEED:,.0f} rev/min: throttle opening "
              f"{surge.throttle_opening[0]:.4f}, ṁ_c = {surge.m_dot[0]:.3f} kg/s")
        op = system.equilibrium(SPEED, 0.5)
        frd = system.frequency_response(op, omega)
        h = frd.frdata[system.outputs.index("p_c"), system.inputs.index("throttle_opening")]
        axes[0].semilogx(omega, 20 * np.log10(np.abs(h)), label=label)
        axes[1].semilogx(omega, np.degrees(np.unwrap(np.angle(h))))
    axes[0].set_ylabel("|p_c / y| (dB re 1 Pa)")
    axes[1].set_ylabel("phase (deg)")
    axes[1].set_xlabel("ω (rad/s)")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Throttle opening → p_c at {SPEED:,.0f} rev/min, y = 0.5, exact delays")
    fig.savefig(out / "piping_bode.png", dpi=110)
    fig, ax = plt.subplots(figsize=(8.0, 4.6), layout="constrained")
    for label, system in systems.items():
        res = system.simulate(40.0, SPEED, into_surge(opening))
        shown = (res.time >= 30.0) & (res.time <= 34.0)
        ax.plot(res.time[shown], res.outputs[1][shown] / 1e5, label=label)
        print(f"{label}: surge frequency {surge_frequency(res, t_start=20.0):.4f} Hz "
              f"(throttle {opening:.3f})")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("p_c (bar)")
    fig.legend(fontsize=8, ncols=2, loc="outside lower center")
    ax.set_title("Deep surge")
    fig.savefig(out / "piping_surge.png", dpi=110)
    print(f"wrote {out / 'piping_chain.png'}, {out / 'piping_bode.png'} and "
          f"{out / 'piping_surge.png'}")


def chain_figure():
    """How a chain is joined: every line end is characteristic, p = ψ + k ṁ; nodes set the
    pressure (a volume, the plenum, the reservoir), the flow (the compressor) or both by
    solving a junction (two lines joined directly, the throttle without a plenum)."""
    fig, ax = plt.subplots(figsize=(10.0, 4.6), layout="constrained")
    ax.set_xlim(0, 10.4)
    ax.set_ylim(-1.3, 3.2)
    ax.axis("off")
    boxes = [(0.2, 0.95, "reservoir\np = p_1\n(pressure)"), (2.3, 0.95, "compressor\nṁ_c out "
             "of the\nsuction line, into\nthe discharge"), (4.9, 0.95, "direct junction\none "
             "p, Σ ṁ = 0\n(solved, no state)"), (7.0, 0.95, "volume\n(V/c²) dp/dt\n= Σ ṁ\n"
             "(pressure)"), (9.1, 0.95, "plenum\np = p_2\n(pressure)"),
             (9.1, -1.0, "or throttle\nto p_1: p =\nψ − k ṁ_t(p)\n(solved,\nno state)")]
    for x, y, text in boxes:
        ax.add_patch(plt.Rectangle((x - 0.1, y), 1.3, 1.3, fill=False, lw=1.2))
        ax.text(x + 0.55, y + 0.65, text, ha="center", va="center", fontsize=9)
    ax.annotate("", (9.35, 0.32), (8.6, 1.55), arrowprops={"arrowstyle": "-", "lw": 3,
                                                            "color": "tab:blue", "ls": ":"})
    for x0, x1, label in ((1.4, 2.2, "suction"), (3.5, 4.8, "line"),
                          (6.1, 6.9, "line"), (8.2, 9.0, "line")):
        ax.annotate("", (x1, 1.6), (x0, 1.6), arrowprops={"arrowstyle": "-", "lw": 3,
                                                           "color": "tab:blue"})
        ax.text(0.5 * (x0 + x1), 1.75, label, ha="center", fontsize=9, color="tab:blue")
    ax.text(4.3, -0.35, "every line end: p = ψ + k ṁ (k = Z0/ρ; ψ from the line's filters\n"
            "and the wave that left its far end τ ago): either causality", ha="center",
            va="center", fontsize=9.5)
    ax.text(5.2, 2.75, "refused: two volumes in a row, a volume next to the plenum, before the "
            "throttle or at the\nreservoir (capacitances with nothing between)", ha="center",
            va="center", fontsize=9.5, color="tab:red")
    return fig


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Piping chains")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    main(parser.parse_args().out)
