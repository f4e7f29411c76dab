"""
Compressor map and surge lines
==============================

The reconstructed compressor map of the van Helvoirt & de Jager (2007) rig:
draws the five speed lines (with the points they were fitted to), the load
lines of the butterfly valve at several openings, and the natural surge line
of the Greitzer model (Table 1) and of the combined Greitzer + pipeline model
(Table 2). Writes ``surge_line.png`` and prints the surge-line points.

Run: ``python examples/surge_line.py [--out DIR]``
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from compressor_control.analysis import (
    compressor_map_plot,
    surge_line_plot,
    throttle_lines_plot,
)
from compressor_control.rigs import MEASURED_SPEEDS, van_helvoirt_2007


def main(out: Path) -> None:
    greitzer = van_helvoirt_2007(pipeline=False)
    coupled = van_helvoirt_2007(pipeline=True)
    lines = [rig.surge_line(MEASURED_SPEEDS) for rig in (greitzer, coupled)]
    for line in lines:
        print(f"Surge line, {line.label}:")
        print("  speed (rev/min)  opening   m_dot (kg/s)  dp_c (kPa)  omega (rad/s)")
        for row in zip(line.speed, line.throttle_opening, line.m_dot, line.pressure_rise,
                       line.frequency, strict=True):
            print(f"  {row[0]:15,.0f}  {row[1]:7.4f}  {row[2]:12.4f}  {row[3] / 1e3:10.3f}"
                  f"  {row[4]:13.3f}")
    ax = compressor_map_plot(greitzer.compressor)
    ax.set_ylim(0.0, 140.0)
    throttle_lines_plot(coupled, [0.2, 0.3, 0.4, 0.6, 1.0], ax=ax)
    surge_line_plot(lines[0], ax=ax, color="k")
    surge_line_plot(lines[1], ax=ax, color="tab:red", ls="--", marker="^")
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))  # off the map
    ax.set_title("van Helvoirt & de Jager (2007) rig: reconstructed map and surge lines")
    out.mkdir(parents=True, exist_ok=True)
    path = out / "surge_line.png"
    ax.figure.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Compressor map and surge lines")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    main(parser.parse_args().out)
