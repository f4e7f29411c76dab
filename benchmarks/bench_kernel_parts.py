"""Benchmark: where the kernel's time goes, against the minimal loop's (issue #22's 2x target).

For the benchmarks' closed-form model (``closed_form.py``, the Table 2 line, ω_l = 2/τ) and the
paper's rig without and with its line (constant inputs, 128 s), in one process:

* a step of ``kernel.run``: the kernel's time over the samples it took (each an RK4 step);
* one evaluation of the right-hand side, ``kernel.rhs``, called a million times at the last
  sample of that run by a compiled loop of this file (the outputs written, as at a step's
  end): four of them per step are the right-hand side's share of a step, the rest is the
  stepping machinery (kinks, events, the record's interpolation, the samples' store);
* the minimal loop (``minimal_loop.py``) of the closed-form model: its time per step (five
  evaluations of its right-hand side).

Run by hand:  python benchmarks/bench_kernel_parts.py [--repeat 5] [--busy 1]
(compiles its own loop over ``kernel.rhs`` once: about a minute the first time; ``--busy N``
measures beside N busy processes.)
"""

import argparse
import time

import closed_form
import minimal_loop
import numpy as np
from bench_startup import busy
from numba import njit
from timing import best_of

from compressor_control._jit import KERNEL
from compressor_control.rigs import van_helvoirt_2007
from compressor_control.simulation import kernel
from compressor_control.simulation.structures import LAST, SAMPLES

RECORD = 128.0
CALLS = 1_000_000


@njit(**KERNEL)
def _evaluations(m, inputs, grid, p, work, st, n):
    """``n`` evaluations of the right-hand side at the run's last sample (step times a little
    apart, so that the delayed look-up is not always its cached one)."""
    last = p.ints[LAST]
    u = grid.T[last]
    total = 0.0
    for s in range(n):
        kernel.rhs(m, inputs, grid, last, u - 1e-3 * (s % 7), u, p, st.x, st.k2, last, work,
                   True)
        total += st.k2[0]
    return total


class _Capture:
    """``kernel.run`` timed, and its arguments kept (the last call's)."""

    def __init__(self):
        self.run, self.seconds, self.arguments = kernel.run, 0.0, None

    def __call__(self, *arguments):
        start = time.perf_counter()
        status = self.run(*arguments)
        self.seconds += time.perf_counter() - start
        self.arguments = arguments
        return status


def measure(name, simulate, capture, repeat):
    simulate()
    best = np.inf
    for _ in range(repeat):
        capture.seconds = 0.0
        simulate()
        best = min(best, capture.seconds)
    m, inputs, grid, p, work, st = capture.arguments[:6]
    steps = int(p.ints[SAMPLES])
    _evaluations(m, inputs, grid, p, work, st, 10)
    t_rhs, _ = best_of(lambda: _evaluations(m, inputs, grid, p, work, st, CALLS), repeat)
    per_step, per_rhs = best / steps * 1e9, t_rhs / CALLS * 1e9
    print(f"  {name:34s} step {per_step:5.0f} ns = 4 right-hand sides x {per_rhs:4.0f} ns "
          f"+ {per_step - 4 * per_rhs:4.0f} ns of stepping ({steps} steps)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--busy", type=int, default=0)
    args = parser.parse_args()
    with busy(args.busy):
        _measure_all(args.repeat, args.busy)


def _measure_all(repeat, neighbours):
    capture = _Capture()
    kernel.run = capture  # the simulator calls the kernel through its module
    rig = closed_form.system(2.0)
    x0 = closed_form.initial_state(rig)
    print(f"kernel.run, per step (beside {neighbours} busy processes):")
    measure("closed form, omega_l = 2/tau", lambda: rig.simulate(
        RECORD, closed_form.SPEED, closed_form.OPENING, initial_state=x0), capture, repeat)
    for pipeline in (False, True):
        paper = van_helvoirt_2007(pipeline=pipeline)
        measure(f"paper rig, {'with' if pipeline else 'without'} its line",
                lambda paper=paper: paper.simulate(RECORD, 15723.0, 0.6), capture, repeat)
    arguments = closed_form.minimal_loop_arguments(rig, RECORD)
    minimal_loop.record(*arguments)
    t_loop, _ = best_of(lambda: minimal_loop.record(*arguments), repeat)
    steps = arguments[3]
    print(f"  {'minimal loop, closed form':34s} step {t_loop / steps * 1e9:5.0f} ns "
          f"(5 right-hand sides; {steps} steps, the record's interpolation included)")


if __name__ == "__main__":
    main()
