"""Benchmark: a 1000-point frequency response of the coupled preset's linearisation (issue
#24 item 6), best of ``--repeat``: the exact-delay ``DelayStateSpace`` (8 states and the
line's two delays), the package's exact ``frequency_response`` (its own interconnection), and
python-control's FRD of the Padé-8 model (24 states) -- what a user would take instead.
``--busy N`` beside N busy processes of its own.

Run by hand:  python benchmarks/bench_delays.py [--busy 2] [--repeat 5]
"""

import argparse

import control as ct
import numpy as np
from bench_startup import busy
from timing import best_of

from compressor_control.rigs import van_helvoirt_2007


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(15723.0, 0.5)
    exact, pade = rig.linearize(op, delay="exact"), rig.linearize(op, pade_order=8)
    omega = np.logspace(-1, 2.5, 1000)
    with busy(args.busy):
        ours, frd = best_of(lambda: exact.frequency_response(omega), args.repeat)
        package, reference = best_of(lambda: rig.frequency_response(op, omega), args.repeat)
        peer, _ = best_of(lambda: ct.frd(pade, omega), args.repeat)
    apart = np.max(np.abs(frd.frdata - reference.frdata)) / np.max(np.abs(reference.frdata))
    print(f"1000-point FRD beside {args.busy} busy processes, best of {args.repeat}:")
    print(f"  DelayStateSpace ({exact.nstates} states, {exact.tau.size} delays), exact: "
          f"{1e3 * ours:.1f} ms")
    print(f"  rig.frequency_response, exact: {1e3 * package:.1f} ms ({apart:.1e} apart)")
    print(f"  ct.frd of the Padé-8 model ({pade.nstates} states): {1e3 * peer:.1f} ms")


if __name__ == "__main__":
    main()
