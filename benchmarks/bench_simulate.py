"""Benchmark: exact-delay simulate() against control.input_output_response, side by side.

Workload: the coupled rig (Table 2) driven into surge at 15,723 rev/min, outputs at
256 Hz. simulate() runs the paper's record length, 128 s; input_output_response runs
a shorter span (``--reference-span``, default 8 s) of the same case on the project's
nonlinear_system(pade_order=8), at a tolerance where the two agree to below 1e-5 of the
p_c peak-to-peak; its time is scaled to 128 s. A third run times the same kernel
interpreted (numba disabled) in a subprocess, to show what the compiled kernel buys.

Run by hand:  python benchmarks/bench_simulate.py
"""

import argparse
import os
import subprocess
import sys
import time

import control as ct
import numpy as np
from timing import best_of

from compressor_control.rigs import van_helvoirt_2007

SPEED, RECORD = 15723.0, 128.0


def into_surge(t):
    return np.where(t < 1.0, 0.5 - 0.25 * t, 0.25)


def interpreted_seconds(span):
    """simulate() over ``span`` s with NUMBA_DISABLE_JIT=1, timed in a subprocess."""
    code = ("import time, numpy as np; from compressor_control.rigs import van_helvoirt_2007;"
            "r = van_helvoirt_2007(pipeline=True); t0 = time.perf_counter();"
            f"r.simulate({span}, {SPEED}, lambda t: np.where(t < 1, 0.5 - 0.25 * t, 0.25));"
            "print(time.perf_counter() - t0)")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip())


def main(reference_span, repeat):
    rig = van_helvoirt_2007(pipeline=True)
    t0 = time.perf_counter()
    rig.simulate(1.0, SPEED, 0.5)
    first_call = time.perf_counter() - t0
    ours, _ = best_of(lambda: rig.simulate(RECORD, SPEED, into_surge), repeat)
    short, res_short = best_of(lambda: rig.simulate(reference_span, SPEED, into_surge), repeat)

    system = rig.nonlinear_system(pade_order=8)
    x0 = rig.steady_state(rig.equilibrium(SPEED, 0.5), pade_order=8)
    t = res_short.time
    u = np.vstack([np.full_like(t, SPEED), into_surge(t)])
    reference, ref = best_of(lambda: ct.input_output_response(
        system, t, u, x0, solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-6}), 1)
    error = np.max(np.abs(ref.outputs[1] - res_short.outputs[1])) / np.ptp(res_short.outputs[1])
    interpreted = interpreted_seconds(reference_span)

    scaled = reference * RECORD / reference_span
    print(f"simulate(), first call in a process (numba cache load or compile): {first_call:.2f} s")
    print(f"simulate(), {RECORD:g} s coupled surge at 256 Hz: {ours:.3f} s (best of {repeat})")
    print(f"simulate(), {reference_span:g} s: {short:.4f} s")
    print(f"input_output_response(nonlinear_system(pade_order=8)), {reference_span:g} s: "
          f"{reference:.2f} s -> {scaled:.0f} s scaled to {RECORD:g} s")
    print(f"  max |p_c difference| / p_c peak-to-peak over {reference_span:g} s: {error:.1e}")
    print(f"speed-up at the same accuracy, same span: {reference / short:.0f}x; "
          f"128 s against scaled reference: {scaled / ours:.0f}x")
    print(f"same kernel interpreted (NUMBA_DISABLE_JIT=1), {reference_span:g} s: "
          f"{interpreted:.2f} s -> numba speed-up {interpreted / short:.0f}x")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference-span", type=float, default=8.0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    main(args.reference_span, args.repeat)
