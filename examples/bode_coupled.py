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
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import control as ct
import numpy as np

from compressor_control import ApproximationWarning
from compressor_control.analysis import label_bode_axes
from compressor_control.rigs import van_helvoirt_2007

SPEED, OPENING = 15723.0, 0.5


def responses(omega):
    """Throttle opening → p_c FRDs, keyed by legend label."""
    greitzer, coupled = van_helvoirt_2007(pipeline=False), van_helvoirt_2007(pipeline=True)
    op_g = greitzer.equilibrium(SPEED, OPENING)
    op_c = coupled.equilibrium(SPEED, OPENING)
    pick = ("p_c", "throttle_opening")
    frds = {"Greitzer (Table 1)": greitzer.frequency_response(op_g, omega)[pick],
            "Greitzer + line, exact delay": coupled.frequency_response(op_c, omega)[pick]}
    # The Padé models are shown beyond the frequencies their delays are good for (1 % up to
    # ωτ = 1.5 for order 2, 10.6 for order 8): the point of the figure, so not warned of.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ApproximationWarning)
        for order in (2, 8):
            frds[f"Greitzer + line, Padé {order}"] = coupled.frequency_response(
                op_c, omega, delay="pade", pade_order=order)[pick]
    return frds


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
    label_bode_axes(cplt, "p_c", "throttle_opening", dB=True)
    axes[0, 0].legend(loc="lower left", fontsize="small")  # below the curves, off the data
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
