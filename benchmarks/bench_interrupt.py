"""Benchmark: how soon Ctrl-C stops a long simulation (the kernel runs in chunks), or a
sweep (its waiting cases are cancelled; the running ones finish their chunk).

A fresh process starts a 50,000 s run of the coupled preset at 1 Hz outputs (about a minute
of stepping), or ``--what sweep`` an 80-case sweep of 600 s cases on a thread per core
(about 25 s), prints when it steps, and gets SIGINT 3 s later; the time from the signal to
the process's exit is the latency. ``--busy N`` beside N busy processes of its own.

Run by hand:  python benchmarks/bench_interrupt.py [--what sweep] [--busy 2] [--repeat 5]
"""

import argparse
import signal
import subprocess
import sys
import time

from bench_startup import busy

RUN = """
import sys
from compressor_control.rigs import van_helvoirt_2007
rig = van_helvoirt_2007(pipeline=True)
rig.simulate(1.0, 15723.0, 0.5)  # compiled or loaded from the cache
print("stepping", flush=True)
try:
    rig.simulate(50000.0, 15723.0, 0.5, output_rate=1.0)
except KeyboardInterrupt:
    sys.exit(130)
"""


SWEEP = """
import sys
from compressor_control.calibration import grid, sweep
from compressor_control.rigs import van_helvoirt_2007
rig = van_helvoirt_2007(pipeline=True)
rig.simulate(1.0, 15723.0, 0.5)  # compiled or loaded from the cache
cases = grid({"pipeline.length": [10.0 + k for k in range(10)],
              "plenum_volume": [6.0 + 0.5 * k for k in range(8)]})
print("stepping", flush=True)
try:
    sweep(rig, cases, speed=15723.0, throttle_opening=0.25, t_final=600.0, t_start=20.0)
except KeyboardInterrupt:
    sys.exit(130)
"""


def latency(script):
    process = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                               text=True)
    assert process.stdout.readline().strip() == "stepping"
    time.sleep(3.0)
    process.send_signal(signal.SIGINT)
    sent = time.perf_counter()
    process.wait(timeout=120)
    if process.returncode != 130:
        raise RuntimeError(f"the run ended with {process.returncode}, not by the interrupt")
    return time.perf_counter() - sent


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--what", choices=["simulate", "sweep"], default="simulate")
    parser.add_argument("--busy", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    with busy(args.busy):
        script = SWEEP if args.what == "sweep" else RUN
        times = [latency(script) for _ in range(args.repeat)]
    print(f"Ctrl-C to exit ({args.what}) beside {args.busy} busy processes: best "
          f"{min(times):.3f} s, worst {max(times):.3f} s over {args.repeat}")


if __name__ == "__main__":
    main()
