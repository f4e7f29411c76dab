"""Benchmark: the parts of a second ``compressor-control paper`` (caches warm), each timed in
one process after a warm-up: the surge lines of both models, the MOC reference run, the load
lines of the map figure and the pipeline-transient fits of one 128 s record.

Run by hand:  PYTHONPATH=<tree> python benchmarks/bench_paper.py [--repeat 2]
(the tree to measure first on ``PYTHONPATH``, e.g. a worktree of the previous main, with its
own ``NUMBA_CACHE_DIR``; alternate the trees, the machines are noisy.)
"""

import argparse
import time

import matplotlib.pyplot as plt

from compressor_control import study
from compressor_control.analysis import plotting, reversal_transients
from compressor_control.rigs import van_helvoirt_2007


def timed(call):
    start = time.perf_counter()
    call()
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    greitzer, coupled = van_helvoirt_2007(pipeline=False), van_helvoirt_2007(pipeline=True)
    speeds = study.MEASURED_SPEEDS
    lines = [greitzer.surge_line(speeds), coupled.surge_line(speeds)]  # the warm-up
    frictional = study.friction_rig(coupled, lines[1])
    opening = 0.75 * float(lines[0].throttle_opening[0])
    record = coupled.simulate(128.0, speeds[0], study.into_surge(opening))
    parts = {
        "surge lines, both models": lambda: [greitzer.surge_line(speeds),
                                             coupled.surge_line(speeds)],
        "MOC reference run (24 s, 32 reaches)": lambda: frictional.simulate(
            24.0, speeds[0], study.into_surge(opening), line_model="moc", reaches=32),
        "load lines, 5 openings": lambda: plotting.throttle_lines_plot(
            coupled, [0.2, 0.3, 0.4, 0.6, 1.0], ax=plotting.compressor_map_plot(
                greitzer.compressor)),
        "reversal_transients, one 128 s record": lambda: reversal_transients(
            record, t_start=20.0),
    }
    for call in parts.values():
        call()
    plt.close("all")
    for name, call in parts.items():
        seconds = [timed(call) for _ in range(args.repeat)]
        plt.close("all")
        print(f"  {name}: {' / '.join(f'{s:.3f}' for s in seconds)} s")


if __name__ == "__main__":
    main()
