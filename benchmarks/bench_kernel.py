"""Benchmark: simulate() against its peers on the closed-form model, side by side in one run.

Workload: 128 s (the paper's record) of the benchmarks' closed-form model (``closed_form.py``:
Moore–Greitzer cubic, square-root throttle at 0.25, the Table 2 line, the kinked start), p_c
and m_c at 256 Hz, for ω_l = 2/τ and ω_l = ∞. Peers:

* the minimal hand-written numba loop of the same model (``minimal_loop.py``), at the same
  step τ/23: the compiled limit for this model (also with its parameters in a NamedTuple, the
  kind of structure the kernel takes, to show what naming costs);
* jitcdde (``dde_reference.py``, the ``bench`` extra), at tolerances from 1e-5 down: the
  loosest one at which it is as accurate as simulate() is the one it is timed at;
* simulate() itself in two threads (``concurrent.futures.ThreadPoolExecutor(2)``), eight
  runs, against the same eight in series: the kernel releases the GIL.

Accuracy: the largest p_c difference at the 256 Hz samples from jitcdde at tolerance 1e-12,
relative to the p_c peak-to-peak. Times: best of ``--repeat`` (the machines are shared and
noisy), compilation excluded (numba's is cached; jitcdde's is done once per model).

Run by hand:  pip install -e ".[bench]" && python benchmarks/bench_kernel.py
(``--no-jitcdde``: simulate() and the loop only, without importing jitcdde.)
"""

import argparse
import concurrent.futures
import math
import os
import platform
from typing import NamedTuple

import closed_form
import minimal_loop
import numba
import numpy as np
from timing import best_of

RECORD = 128.0
TOLERANCES = (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11)


class LoopParameters(NamedTuple):
    """The minimal loop's parameter tuple, by name: what named structures cost in numba."""

    kd: float
    kp: float
    p1: float
    c3: float
    c2: float
    c0: float
    gain: float
    rho: float
    z0: float
    r: float
    wd: float
    ratio: float
    wl: float
    lowpass: bool


def error(p_c, reference):
    return float(np.max(np.abs(p_c - reference)) / np.ptp(reference))


def compare(omega_l_tau, repeat, with_jitcdde=True):
    rig = closed_form.system(omega_l_tau)
    x0 = closed_form.initial_state(rig)

    def ours():
        return rig.simulate(RECORD, closed_form.SPEED, closed_form.OPENING, initial_state=x0)

    arguments = closed_form.minimal_loop_arguments(rig, RECORD)
    named = (*arguments[:-1], LoopParameters(*arguments[-1]))
    ours()  # numba: load from the cache (or compile)
    minimal_loop.record(*arguments)
    minimal_loop.record(*named)
    t_ours, response = best_of(ours, repeat)
    t_loop, (p_c_loop, _) = best_of(lambda: minimal_loop.record(*arguments), repeat)
    t_named, _ = best_of(lambda: minimal_loop.record(*named), repeat)
    p_c = np.asarray(response.outputs[list(response.output_labels).index("p_c")])
    times = response.time
    result = {"omega_l_tau": omega_l_tau, "ours": (t_ours, math.nan), "loop": (t_loop, math.nan),
              "named": t_named, "jitcdde": [],
              "steps_per_delay": response.params["steps_per_delay"]}
    if not with_jitcdde:
        return result
    from dde_reference import Reference  # jitcdde: its import alone changes the heap

    with Reference(rig) as solver:
        reference = solver.p_c(times, tolerance=1e-12)
        e_ours, e_loop = error(p_c, reference), error(p_c_loop[:times.size], reference)
        peer = []
        for tolerance in TOLERANCES:
            t_dde, p_c_dde = best_of(lambda tol=tolerance: solver.p_c(times, tol), 1)
            peer.append((tolerance, t_dde, error(p_c_dde, reference)))
            if peer[-1][2] <= e_ours:
                break
    return {**result, "ours": (t_ours, e_ours), "loop": (t_loop, e_loop), "jitcdde": peer}


def threads(repeat, runs=8):
    """(serial, two threads) seconds for ``runs`` 128 s runs of the ω_l = 2/τ model."""
    rig = closed_form.system(2.0)
    x0 = closed_form.initial_state(rig)

    def one(_):
        return rig.simulate(RECORD, closed_form.SPEED, closed_form.OPENING, initial_state=x0)

    one(0)
    serial, _ = best_of(lambda: [one(k) for k in range(runs)], repeat)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        parallel, _ = best_of(lambda: list(pool.map(one, range(runs))), repeat)
    return serial, parallel


def main(repeat, thread_repeat, with_jitcdde):
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}; "
          f"Python {platform.python_version()}, numpy {np.__version__}, numba "
          f"{numba.__version__}")
    for omega_l_tau in (2.0, math.inf):
        r = compare(omega_l_tau, repeat, with_jitcdde)
        (t_ours, e_ours), (t_loop, e_loop) = r["ours"], r["loop"]
        label = "inf" if math.isinf(omega_l_tau) else f"{omega_l_tau:g}/tau"
        print(f"\nomega_l = {label}, {RECORD:g} s at 256 Hz, step tau/{r['steps_per_delay']}; "
              f"p_c error against jitcdde at 1e-12, of the peak-to-peak:")
        print(f"  simulate()       {1e3 * t_ours:8.1f} ms   error {e_ours:.1e}")
        print(f"  minimal loop     {1e3 * t_loop:8.1f} ms   error {e_loop:.1e}   "
              f"simulate()/loop = {t_ours / t_loop:.2f}")
        print(f"  the same loop, parameters in a NamedTuple: {1e3 * r['named']:.1f} ms "
              f"({r['named'] / t_loop:.2f} of the tuple's)")
        for tolerance, t_dde, e_dde in r["jitcdde"]:
            print(f"  jitcdde {tolerance:.0e}    {1e3 * t_dde:8.1f} ms   error {e_dde:.1e}")
        if not r["jitcdde"]:
            continue
        tolerance, t_dde, e_dde = r["jitcdde"][-1]
        verdict = (f"jitcdde/simulate() = {t_dde / t_ours:.0f} at equal or better accuracy "
                   f"(tolerance {tolerance:.0e})" if e_dde <= e_ours else
                   "jitcdde did not reach simulate()'s accuracy at the tolerances tried")
        print(f"  {verdict}")
    serial, parallel = threads(thread_repeat)
    print(f"\neight 128 s runs: serial {serial:.3f} s, ThreadPoolExecutor(2) {parallel:.3f} s, "
          f"ratio {parallel / serial:.2f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    # Eight runs take ~0.1 s, short against the machine's noise: more repeats.
    parser.add_argument("--thread-repeat", type=int, default=40)
    parser.add_argument("--no-jitcdde", action="store_true",
                        help="time simulate() and the loop only, in a process that has not "
                             "imported jitcdde (no accuracy figures)")
    args = parser.parse_args()
    main(args.repeat, args.thread_repeat, not args.no_jitcdde)
