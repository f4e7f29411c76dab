"""A 1,000-run sweep of 128 s records and a calibration's wall time (issue #10, item 7;
issue #22: beside busy processes).

    python benchmarks/bench_sweep.py [--what sweep|calibration|all] [--record 30] [--busy 2]

The sweep: the paper's coupled rig into surge at 15,723 rev/min, a 10 x 10 x 10 grid of line
length, plenum volume and throttle opening, 128 s each (analysis from 20 s), run in series,
on a thread pool of two (the kernel releases the GIL) and on a Dask LocalCluster of two
single-threaded worker processes (when dask.distributed is installed). The calibration: the
tests' case (four parameters from ±30 % on a 30 s record with 1 % noise), in series and with
the Jacobian's runs on two threads; ``--record`` sets the record's length in s (issue #22
asks a 52 s record beside two busy processes in <= 30 s).
"""

import argparse
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from bench_startup import busy

from compressor_control.calibration import calibrate, grid, sweep, with_parameters
from compressor_control.calibration.calibrate import into_surge
from compressor_control.rigs import van_helvoirt_2007

RIG = van_helvoirt_2007()
SPEED = 15723.0
CASES = grid({"pipeline.length": np.linspace(10.0, 20.0, 10),
              "plenum_volume": np.linspace(6.0, 9.0, 10),
              "throttle_opening": np.linspace(0.22, 0.30, 10)})


def timed_sweep(executor):
    result = sweep(RIG, CASES, speed=SPEED, throttle_opening=0.25, executor=executor)
    return result.seconds, len(result.failed)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--what", choices=["sweep", "calibration", "all"], default="all")
    parser.add_argument("--record", type=float, default=30.0)
    parser.add_argument("--busy", type=int, default=0)
    args = parser.parse_args()
    sweep(RIG, CASES[:4], speed=SPEED, throttle_opening=0.25)  # compile / load the kernel
    with busy(args.busy):
        if args.what in ("sweep", "all"):
            sweeps()
        if args.what in ("calibration", "all"):
            calibration(args.record, args.busy)


def sweeps():
    serial = timed_sweep(_Serial())
    with ThreadPoolExecutor(2) as pool:
        threads = timed_sweep(pool)
    print(f"1,000 runs of 128 s: in series {serial[0]:.1f} s, two threads {threads[0]:.1f} s "
          f"({threads[0] / serial[0]:.2f}), failed cases {serial[1]}")
    try:
        import distributed
    except ImportError:
        print("dask.distributed not installed: no cluster run")
    else:
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            executor = client.get_executor()
            sweep(RIG, CASES[:4], speed=SPEED, throttle_opening=0.25, executor=executor)
            dask = timed_sweep(executor)
        print(f"Dask LocalCluster, 2 workers: {dask[0]:.1f} s ({dask[0] / serial[0]:.2f})")


def calibration(seconds, busy_count):
    import control as ct

    hidden = {"duct_length": 1.1 * RIG.duct_length, "plenum_volume": 0.92 * RIG.plenum_volume,
              "pipeline.length": 1.07 * RIG.pipeline.length, "throttle_opening": 0.26}
    system, opening = with_parameters(RIG, hidden)
    res = system.simulate(20.0 + seconds, SPEED, into_surge(opening), output_rate=256.0)
    keep = res.time >= 20.0
    p_c = np.asarray(res.outputs)[1][keep]
    p_c = p_c + 0.01 * np.ptp(p_c) * np.random.default_rng(7).standard_normal(p_c.size)
    record = ct.TimeResponseData(res.time[keep], p_c[None, :], output_labels=["p_c"],
                                 issiso=False)
    bounds = {"duct_length": (7.42, 13.78), "plenum_volume": (5.334, 9.906),
              "pipeline.length": (10.78, 20.02), "throttle_opening": (0.175, 0.325)}
    for label, executor in (("in series", None), ("two threads", ThreadPoolExecutor(2))):
        start = time.perf_counter()
        fit = calibrate(RIG, record, speed=SPEED, throttle_opening=0.25, parameters=bounds,
                        executor=executor)
        print(f"calibration of a {seconds:g} s record beside {busy_count} busy processes, "
              f"{label}: {time.perf_counter() - start:.1f} s, "
              f"{fit.evaluations} model runs, converged {fit.converged}")
        if executor is not None:
            executor.shutdown()


class _Serial:
    """An executor that runs each case at once, in this thread."""

    def submit(self, fn, *args):
        from concurrent.futures import Future

        future = Future()
        future.set_result(fn(*args))
        return future


if __name__ == "__main__":
    main()
