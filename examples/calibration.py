"""
Calibration: fit the rig to a measured surge record
===================================================

The paper tuned L_c, the characteristic and the throttle opening "by an optimization and
search routine", then L_p and V_2, and ω_l by hand. Here a "measured" record is synthesised
from hidden values (the rig with L_c, V_2 and L_p off by +10 %, -8 % and +7 %, the throttle
at 0.26, white measurement noise of 1 % of p_c's peak-to-peak, 30 s at 256 Hz), and
:func:`~compressor_control.calibration.calibrate` fits the four from bounds of ±30 % around
the rig's own values, from p_c alone. Then the normalised sensitivities answer the paper's
question: which parameter sets the surge frequency, the line's mode and its damping.
Writes ``calibration.png``, ``sensitivities.png`` and ``calibration.md``.

Run: ``python examples/calibration.py [--out DIR]``
"""

import argparse
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from compressor_control import piecewise_linear
from compressor_control.calibration import calibrate, with_parameters
from compressor_control.calibration.sensitivity import sensitivity
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0


def measured_record(rig, hidden, seed=7):
    """p_c of the rig with the hidden values, in surge, with 1 % measurement noise."""
    system, opening = with_parameters(rig, hidden)
    res = system.simulate(50.0, SPEED, piecewise_linear([0.0, 2.0], [0.6, opening]),
                          output_rate=256.0)
    keep = res.time >= 20.0
    p_c = np.asarray(res.outputs)[list(res.output_labels).index("p_c")][keep]
    p_c = p_c + 0.01 * np.ptp(p_c) * np.random.default_rng(seed).standard_normal(p_c.size)
    return ct.TimeResponseData(res.time[keep], p_c[None, :], output_labels=["p_c"],
                               issiso=False)


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    rig = van_helvoirt_2007()
    hidden = {"duct_length": 1.10 * rig.duct_length, "plenum_volume": 0.92 * rig.plenum_volume,
              "pipeline.length": 1.07 * rig.pipeline.length, "throttle_opening": 0.26}
    start = {"duct_length": rig.duct_length, "plenum_volume": rig.plenum_volume,
             "pipeline.length": rig.pipeline.length, "throttle_opening": 0.25}
    bounds = {name: (0.7 * value, 1.3 * value) for name, value in start.items()}
    with ThreadPoolExecutor(2) as executor:  # the Jacobian's runs, two at a time
        fit = calibrate(rig, measured_record(rig, hidden), speed=SPEED,
                        throttle_opening=0.25, parameters=bounds, executor=executor)
    for name, truth in hidden.items():
        print(f"{name:17s} hidden {truth:8.4f}  fitted {fit.values[name]:8.4f} "
              f"± {fit.stderr[name]:.2g}  ({100 * (fit.values[name] / truth - 1):+.2f} %)")
    print(f"{fit.evaluations} model runs; converged: {fit.converged}")
    (out / "calibration.md").write_text(fit.report(), encoding="utf-8")
    fig = fit.plot()
    fig.savefig(out / "calibration.png", dpi=110)

    found = sensitivity(fit.system, speed=SPEED, throttle_opening=fit.throttle_opening,
                        parameters=["duct_length", "plenum_volume", "pipeline.length",
                                    "pipeline.omega_l", "compressor.shutoff_scale",
                                    "throttle_opening"],
                        features=["surge_frequency", "p_c_peak_to_peak",
                                  "transient_frequency", "transient_damping"])
    print(found.table())
    ax = found.plot()
    ax.figure.savefig(out / "sensitivities.png", dpi=110)
    plt.show()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Calibration to a measured surge record")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    main(parser.parse_args().out)
