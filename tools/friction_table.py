"""The line models side by side against the exact F(s) response and the MOC with unsteady
friction: the table of docs/line_model.rst ("Line damping from physics").

    python tools/friction_table.py

Cases as in tests/test_friction.py: the issue's water line (L = 600 m, D = 0.1 m) in laminar
(Zielke, Re 2000) and turbulent flow (Vardy–Brown, Re 5e4) and Table 2's gas line (Vardy–Brown,
Re 1.5e5). Time domain: the flow at i stopped (laminar) or cut by 1 % (turbulent), the pressure
at j held; the period and the log decrements of p_i over the first and the first five cycles
against the MOC at 128 reaches. Frequency domain: the first five peaks of |p_i/q_i| against
Eq. 8 with the law's F(s), the largest error.
"""

import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))
from test_friction import CASES, flow_step

from compressor_control import ConvergenceError
from compressor_control.analysis import ring_down
from compressor_control.moc import Boundary, simulate_line


def models(line):
    steady = dataclasses.replace(line, friction=None)
    return {"ω_l = 2/τ": dataclasses.replace(steady, omega_l=2.0 / line.tau),
            "ω_l = 4/τ": dataclasses.replace(steady, omega_l=4.0 / line.tau),
            "ω_l = ∞": steady, "friction lead-lags": line}


def peaks(model, line):
    exact = line.resonances(5, model="exact")
    try:
        found = model.resonances(5)
    except ConvergenceError:
        return "fewer than 5 peaks", ""
    heights = np.abs(model.input_impedance(found)) / np.abs(line.input_impedance(exact,
                                                                                 "exact"))
    return (f"{100 * np.max(np.abs(found / exact - 1)):.2f}",
            f"{100 * np.max(np.abs(heights - 1)):.0f}")


def main():
    rows = []
    for case, (line, reynolds) in CASES.items():
        inflow, q1 = flow_step(line, reynolds)
        t_final = 12 * 4 * line.tau
        moc = simulate_line(line, t_final, reaches=128, inlet=Boundary("flow", inflow),
                            outlet=Boundary("pressure", 0.0))
        final = float(line.friction.secant(q1, line.density, line.area)) * line.length * q1
        ref = ring_down(moc, "p_i", final=final)
        for name, model in models(line).items():
            ring = ring_down(model.simulate(t_final, q_i=inflow), "p_i",
                             final=model.resistance * q1)
            frequency, height = peaks(model, line)
            rows.append((case, name, f"{100 * (ring.period / ref.period - 1):+.2f}",
                         f"{100 * (ring.decrement(1) / ref.decrement(1) - 1):+.0f}",
                         f"{100 * (ring.decrement(5) / ref.decrement(5) - 1):+.0f}",
                         frequency, height))
    header = ("case", "model", "period (%)", "decrement, 1st cycle (%)",
              "decrement, 5 cycles (%)", "peak frequency (%)", "peak height (%)")
    widths = [max(len(r[k]) for r in [header, *rows]) for k in range(len(header))]
    rule = " ".join("=" * w for w in widths)
    print(rule)
    for row in [header, None, *rows]:
        if row is None:
            print(rule)
            continue
        print(" ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip())
    print(rule)


if __name__ == "__main__":
    main()
