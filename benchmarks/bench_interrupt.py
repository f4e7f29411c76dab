"""Benchmark: how soon Ctrl-C stops a long simulation (the kernel runs in chunks).

A fresh process starts a 50,000 s run of the coupled preset at 1 Hz outputs (about a minute
of stepping), prints when it steps, and gets SIGINT 3 s later; the time from the signal to
the process's exit is the latency. ``--busy N`` beside N busy processes of its own.

Run by hand:  python benchmarks/bench_interrupt.py [--busy 2] [--repeat 5]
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


def latency():
    process = subprocess.Popen([sys.executable, "-c", RUN], stdout=subprocess.PIPE, text=True)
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
    parser.add_argument("--busy", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    with busy(args.busy):
        times = [latency() for _ in range(args.repeat)]
    print(f"Ctrl-C to exit beside {args.busy} busy processes: best {min(times):.3f} s, "
          f"worst {max(times):.3f} s over {args.repeat}")


if __name__ == "__main__":
    main()
