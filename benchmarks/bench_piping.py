"""Benchmark: what piping chains cost the compiled simulation, side by side.

Workload: the coupled rig driven into surge at 15,723 rev/min as bench_simulate does, 128 s
at 256 Hz, with the Table 2 line; the same line in two halves joined directly; three
segments with a volume; Table 2 with a suction line; and Table 2's line ending in the
throttle without a plenum (its end a valve junction solved at every evaluation). The step
is set by the shortest line (τ/8 or max_step), so a chain of short pieces takes more steps:
the table gives the time per step and line as well. Best of ``--repeat`` runs each,
compilation excluded.

Run by hand:  python benchmarks/bench_piping.py
"""

import argparse
import dataclasses

import numpy as np
from timing import best_of

from compressor_control.components.piping import Volume
from compressor_control.rigs import van_helvoirt_2007

SPEED, RECORD = 15723.0, 128.0


def into_surge(t):
    return np.where(t < 1.0, 0.5 - 0.25 * t, 0.25)


def piece(line, length):
    part = dataclasses.replace(line, length=length,
                               resistance=line.resistance * length / line.length)
    return dataclasses.replace(part, omega_l=2.0 / part.tau)


def main(repeat):
    rig = van_helvoirt_2007()
    line = rig.pipeline
    cases = {
        "one line (Table 2)": rig,
        "two halves, joined directly": dataclasses.replace(
            rig, pipeline=[piece(line, 7.7), piece(line, 7.7)]),
        "three segments and a volume": dataclasses.replace(
            rig, pipeline=[piece(line, 5.4), piece(line, 5.0), Volume(1.0, rig.sound_speed),
                           piece(line, 5.0)]),
        "Table 2 and a suction line": dataclasses.replace(
            rig, suction_line=piece(dataclasses.replace(line, density=1.2), 7.7)),
        "Table 2's line to the throttle, no plenum": dataclasses.replace(
            rig, plenum_volume=None),
    }
    for system in cases.values():
        system.simulate(1.0, SPEED, 0.5)  # compile (once for all)
    reference = None
    for label, system in cases.items():
        seconds, res = best_of(lambda s=system: s.simulate(RECORD, SPEED, into_surge), repeat)
        lines = len(system.suction) + sum(1 for e in system.discharge if not isinstance(
            e, Volume))
        steps = RECORD / res.params["step"]
        per = seconds / steps / lines * 1e9
        reference = reference or per
        print(f"{label}: {seconds:.4f} s, {steps:,.0f} steps, {per:.0f} ns per step and line "
              f"({per / reference:.2f}x)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    main(parser.parse_args().repeat)
