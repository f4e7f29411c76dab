"""
The Table 2 discharge line
==========================

Prints the line's parameters and the first acoustic resonances, and writes
``line_model.png``: the input impedance ``|p_i/q_i|`` with the plenum end at
constant pressure, for ω_l = 2/τ, 4/τ and ∞ against the exact Eq. 8.

Run: ``python examples/line_model.py [--out DIR]``
"""

import argparse
import dataclasses
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from compressor_control.analysis import input_impedance_plot
from compressor_control.rigs import van_helvoirt_2007_line


def main(out: Path) -> None:
    line = van_helvoirt_2007_line()
    print("Table 2 discharge line (preset discharge state 1.5 bar, 302.6 K)")
    print(f"  L = {line.length} m, A = {line.area} m², rho0 = {line.density:.4f} kg/m³, "
          f"c0 = {line.speed_of_sound:.2f} m/s")
    print(f"  R = R'·L/A = {line.resistance:.1f} Pa·s/m³ (R' = 0.674 kg/(m³ s))")
    print(f"  tau = {line.tau * 1e3:.2f} ms, Z0 = {line.Z0:.1f} Pa·s/m³, kappa = {line.kappa}")
    print(f"  omega_d = {line.omega_d:.2f}, omega_n = {line.omega_n:.2f}, "
          f"omega_l = 2/tau = {line.omega_l:.2f} rad/s; 1.4/tau = {1.4 / line.tau:.2f} rad/s")
    variants = {f"Krus, ω_l = {label}": dataclasses.replace(line, omega_l=value)
                for label, value in (("2/τ", 2 / line.tau), ("4/τ", 4 / line.tau),
                                     ("∞", math.inf))}
    print("First impedance peaks (rad/s, and ω·τ; lossless quarter-wave: π/2 = 1.5708):")
    lossless = math.pi / (2 * line.tau)
    for label, variant in variants.items():
        w1 = variant.resonances(1)[0]
        print(f"  {label:<16} {w1:7.2f} rad/s = {w1 / (2 * math.pi):5.2f} Hz, "
              f"ω·τ = {w1 * line.tau:.4f}, shift {100 * (w1 / lossless - 1):+6.1f} %")
    w1 = line.resonances(1, model="exact")[0]
    print(f"  {'Eq. 8 exact':<16} {w1:7.2f} rad/s = {w1 / (2 * math.pi):5.2f} Hz, "
          f"ω·τ = {w1 * line.tau:.4f}, shift {100 * (w1 / lossless - 1):+6.1f} %")
    ax = input_impedance_plot(variants, exact=line)
    ax.set_title("Table 2 discharge line: input impedance, plenum end at constant pressure")
    out.mkdir(parents=True, exist_ok=True)
    path = out / "line_model.png"
    ax.figure.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="The Table 2 discharge line")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    main(parser.parse_args().out)
