"""
Bode diagram: Greitzer against Greitzer + line
==============================================

The Bode diagram from throttle opening to the compressor outlet pressure p_c at
one operating point. Compares the Greitzer model (Table 1) with the combined Greitzer + pipeline
model (Table 2), the latter with exact delays (an FRD) and with Padé delays of
order 2 and 8. The operating point is stable (15,723 rev/min, opening 0.5).
Writes ``bode_coupled.png`` and prints the Padé errors against the exact delay.

Run: ``python examples/bode_coupled.py [--out DIR]``
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import control as ct
import numpy as np

from compressor_control.rigs import van_helvoirt_2007

SPEED, OPENING = 15723.0, 0.5


def responses(omega):
    """Throttle opening → p_c FRDs, keyed by legend label."""
    greitzer, coupled = van_helvoirt_2007(pipeline=False), van_helvoirt_2007(pipeline=True)
    op_g = greitzer.equilibrium(SPEED, OPENING)
    op_c = coupled.equilibrium(SPEED, OPENING)
    pick = ("p_c", "throttle_opening")
    return {
        "Greitzer (Table 1)": greitzer.frequency_response(op_g, omega)[pick],
        "Greitzer + line, exact delay": coupled.frequency_response(op_c, omega)[pick],
        "Greitzer + line, Padé 2": coupled.frequency_response(
            op_c, omega, delay="pade", pade_order=2)[pick],
        "Greitzer + line, Padé 8": coupled.frequency_response(
            op_c, omega, delay="pade", pade_order=8)[pick],
    }


def main(out: Path) -> None:
    omega = np.logspace(-1, np.log10(300.0), 800)
    frds = responses(omega)
    exact = frds["Greitzer + line, exact delay"].frdata[0, 0]
    print(f"Operating point: {SPEED:,.0f} rev/min, throttle opening {OPENING}")
    for label in ("Greitzer + line, Padé 2", "Greitzer + line, Padé 8"):
        err = np.abs(frds[label].frdata[0, 0] - exact) / np.max(np.abs(exact))
        print(f"  {label}: max error {err.max():.2e} relative to the peak (0.1-300 rad/s)")
    styles = {"Greitzer + line, exact delay": {"lw": 4.0, "alpha": 0.35, "color": "k"},
              "Greitzer + line, Padé 2": {"ls": "--"}, "Greitzer + line, Padé 8": {"ls": ":"}}
    title = (f"throttle opening → p_c (dB re 1 Pa per unit opening), "
             f"{SPEED:,.0f} rev/min, y = {OPENING}")
    axes = None
    for label, frd in frds.items():
        cplt = ct.bode_plot(frd, label=label, dB=True, ax=axes, title=title,
                            **styles.get(label, {}))
        axes = cplt.axes
    fig = cplt.figure
    fig.set_size_inches(8.5, 6.5)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "bode_coupled.png"
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Bode diagram: Greitzer against Greitzer + line")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    main(parser.parse_args().out)
