"""Benchmark: the surge features of one paper record (128 s of the coupled preset at 256 Hz,
15,723 rev/min, into surge): ``reversal_transients`` (the matrix pencil after every flow
reversal, four windows each) and ``periodic_features`` (a whole call: the frequency search
and the harmonic fit), best of ``--repeat``; beside it the textbook pencil (the shift by a
pseudo-inverse, as the package computed it before), on the same windows, and how far its
frequencies are. ``--busy N`` beside N busy processes of its own. For the previous main,
run this file with ``PYTHONPATH`` at its checkout (from the benchmarks folder).

Run by hand:  python benchmarks/bench_features.py [--busy 2] [--repeat 5]
"""

import argparse

import numpy as np
from bench_startup import busy
from timing import best_of

from compressor_control.analysis import periodic_features, transients
from compressor_control.rigs import van_helvoirt_2007


def textbook_poles(t, y, order, step):
    """Hua & Sarkar's pencil, the shift solved by a pseudo-inverse (the package's before)."""
    hankel = np.lib.stride_tricks.sliding_window_view(y, y.size // 3 + 1)
    basis = np.linalg.svd(hankel, full_matrices=False)[2][:order].T
    z = np.linalg.eigvals(np.linalg.pinv(basis[:-1]) @ basis[1:])
    z = z[(np.abs(z) > 0) & (z.imag >= -1e-9 * np.abs(z))]
    poles = np.log(z) / step
    poles = np.where(np.abs(poles.imag) * step < 1e-9, poles.real, poles)
    return poles[np.abs(poles.real) * float(t[-1] - t[0]) < transients._MAX_DECAY]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rig = van_helvoirt_2007(pipeline=True)
    record = rig.simulate(128.0, 15723.0, lambda t: 0.5 if t < 1.0 else 0.25)
    with busy(args.busy):
        fits = transients.reversal_transients(record, t_start=20.0)
        ours, _ = best_of(lambda: transients.reversal_transients(record, t_start=20.0),
                       args.repeat)
        harmonic, _ = best_of(lambda: periodic_features(record, "p_c", t_start=20.0),
                           args.repeat)
        package = getattr(transients, "_pencil_poles", None)  # (None: an older tree)
        if package is not None:
            transients._pencil_poles = textbook_poles
            try:
                reference = transients.reversal_transients(record, t_start=20.0)
                textbook, _ = best_of(
                    lambda: transients.reversal_transients(record, t_start=20.0), args.repeat)
            finally:
                transients._pencil_poles = package
    print(f"beside {args.busy} busy processes, best of {args.repeat}:")
    print(f"  reversal_transients: {ours:.3f} s ({fits.into_reverse.times.size} reversals into "
          f"reverse found)")
    if package is not None:
        apart = np.max(np.abs(fits.into_reverse.frequency - reference.into_reverse.frequency))
        print(f"  with the textbook pencil's pseudo-inverse: {textbook:.3f} s; frequencies "
              f"{apart:.1e} Hz apart")
    print(f"  periodic_features: {1e3 * harmonic:.2f} ms")


if __name__ == "__main__":
    main()
