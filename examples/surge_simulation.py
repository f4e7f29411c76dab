"""
Surge with and without the discharge line
=========================================

Drives the van Helvoirt & de Jager (2007) rig into surge at 15,723 rev/min by closing the
butterfly valve (0.6 to 0.25 in 2 s) and simulates 60 s with exact delays: the Greitzer model
(Table 1) against the combined Greitzer-pipeline model (Table 2). Prints the surge frequency
and the frequency and damping ratio of the pipeline transient after each reversal into reverse
flow, and writes
``surge_simulation.png`` (time series and PSD in the style of the paper's Figs. 14-17) and
``surge_limit_cycles.png``.

Run: ``python examples/surge_simulation.py [--out DIR]``
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")


from compressor_control import piecewise_linear
from compressor_control.analysis import (
    limit_cycle,
    reversal_transients,
    surge_figure,
    surge_frequency,
)
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0


#: Throttle opening: 0.6 closed to 0.25 over 2 s (the surge line is at 0.333); the corners
#: are declared, so the simulation lands its steps on them.
closing = piecewise_linear([0.0, 2.0], [0.6, 0.25])


def main(out: Path) -> None:
    rigs = {"Greitzer (Table 1)": van_helvoirt_2007(pipeline=False),
            "Greitzer + line (Table 2)": van_helvoirt_2007(pipeline=True)}
    responses = {label: rig.simulate(60.0, SPEED, closing) for label, rig in rigs.items()}
    for label, res in responses.items():
        print(f"{label}: surge frequency {surge_frequency(res, t_start=20.0):.3f} Hz")
    into_reverse = reversal_transients(responses["Greitzer + line (Table 2)"],
                                       t_start=20.0).into_reverse
    print(f"pipeline transient after each reversal into reverse flow: "
          f"{into_reverse.mean_frequency:.3f} ± {into_reverse.frequency_spread:.3f} Hz, "
          f"damping ratio {into_reverse.mean_damping_ratio:.3f} "
          f"({into_reverse.times.size} reversals)")
    out.mkdir(parents=True, exist_ok=True)
    fig = surge_figure(responses, t_window=(20.0, 28.0))
    fig.suptitle(f"Surge at {SPEED:,.0f} rev/min")
    fig.savefig(out / "surge_simulation.png", dpi=110)
    ax = None
    for (label, res), rig in zip(responses.items(), rigs.values(), strict=True):
        ax = limit_cycle(res, rig.p_ambient, label=label).plot(ax=ax)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the cycles, off them
    ax.set_title("Surge limit cycles")
    ax.figure.savefig(out / "surge_limit_cycles.png", dpi=110)
    print(f"wrote {out / 'surge_simulation.png'} and {out / 'surge_limit_cycles.png'}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Surge with and without the discharge line")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    main(parser.parse_args().out)
