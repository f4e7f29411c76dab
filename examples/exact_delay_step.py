"""
Step responses with the line's delays exact
===========================================

A small throttle step at the plenum (15,723 rev/min, opening 0.5 -> 0.5005): the compressor
outlet pressure p_c hears of it only when the wave has crossed the line, τ = 44 ms later.
The exact-delay linearisation (``rig.linearize(op, delay="exact")``, stepped by
``compressor_control.delays.forced_response``) shows that; python-control's
``forced_response`` of the Padé models lets part of the step through at once (the Padé
delays' feedthrough) and rings around the front. The compiled nonlinear simulator is the
reference: the lower panel shows each linear model's distance from it (the exact one's is
the linearisation's own, quadratic in the step). Writes ``exact_delay_step.png`` and prints
each response's error.

Run: ``python examples/exact_delay_step.py [--out DIR]``
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from compressor_control.delays import forced_response
from compressor_control.rigs import van_helvoirt_2007

SPEED, OPENING, STEP = 15723.0, 0.5, 1e-4


def responses(t):
    """p_c's deviation (Pa) after the throttle step, keyed by legend label."""
    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(SPEED, OPENING)
    u = np.full_like(t, STEP)
    u[0] = 0.0  # the opening ramps over the first sample, in every model alike
    nonlinear = rig.simulate(t, SPEED, OPENING + u)
    p_c = nonlinear.outputs[nonlinear.output_labels.index("p_c")]
    out = {"nonlinear simulator": p_c - p_c[0]}
    exact = rig.linearize(op, delay="exact")
    U = np.vstack([np.zeros_like(t), u])
    out["linear, delays exact"] = forced_response(exact, t, U).outputs[
        exact.output_labels.index("p_c")]
    for order in (2, 8):
        pade = rig.linearize(op, pade_order=order)
        out[f"linear, Padé {order}"] = ct.forced_response(pade, t, U).outputs[
            pade.output_labels.index("p_c")]
    return out, rig.pipeline.tau


def main(out: Path) -> None:
    t = np.arange(0.0, 1.0 + 1e-9, 1.0 / 2048)
    curves, tau = responses(t)
    reference = curves["nonlinear simulator"]
    scale = np.max(np.abs(reference))
    print(f"p_c after a throttle step of {STEP} at {SPEED:,.0f} rev/min (τ = {1e3 * tau:.1f} ms)")
    for label, y in curves.items():
        if label != "nonlinear simulator":
            early = np.max(np.abs(y[t < tau]))
            print(f"  {label}: max error {np.max(np.abs(y - reference)) / scale:.1e} of the "
                  f"response; before the wave arrives |p_c| <= {early:.3g} Pa")
    fig, (ax, err) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True,
                                  layout="constrained")
    styles = {"nonlinear simulator": {"lw": 4.0, "alpha": 0.35, "color": "k"},
              "linear, delays exact": {"color": "C0"},
              "linear, Padé 2": {"ls": "--", "color": "C1"},
              "linear, Padé 8": {"ls": ":", "color": "C2"}}
    for label, y in curves.items():
        ax.plot(1e3 * t, y, label=label, **styles[label])
        if label != "nonlinear simulator":
            err.semilogy(1e3 * t, np.maximum(np.abs(y - reference), 1e-9), label=label,
                         **styles[label])
    for axis in (ax, err):
        axis.axvline(1e3 * tau, color="0.6", lw=0.8)
    ax.annotate("τ: the wave reaches the compressor", (1e3 * tau, 0.0),
                xytext=(1e3 * tau + 8, 0.25 * np.min(reference)), fontsize=8)
    ax.set(ylabel="p_c deviation (Pa)",
           title=f"throttle step {STEP}: p_c with the line's delays exact and by Padé")
    ax.legend(loc="lower left", fontsize=8)
    err.set(xlim=(0.0, 300.0), ylim=(1e-7, None), xlabel="time (ms)",
            ylabel="|linear - nonlinear| (Pa)")
    err.legend(loc="lower right", fontsize=8)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "exact_delay_step.png", dpi=120)
    print(f"wrote {out / 'exact_delay_step.png'}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Step responses with the line's delays exact")
    parser.add_argument("--out", type=Path, default=Path("out"))
    main(parser.parse_args().out)
