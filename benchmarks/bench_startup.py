"""Benchmark: what a new user meets first — compilation included.

From an empty numba cache (``NUMBA_CACHE_DIR`` set to a new folder, so nothing compiled
before counts): the first ``compressor-control paper``, the second, then the first 30 s run
of each new configuration, each in a fresh process (interpreter start, imports, cache loads
and any compilation included): a bleed valve with an actuator and a P controller, a chain
line-volume-line, a free rotor, a Vardy–Brown friction line, a line ending in the throttle,
and ``examples/anti_surge.toml`` through the CLI. ``--busy N`` runs it all beside N busy
processes of its own (a plain Python loop each), the machine a user works on.

Run by hand:  python benchmarks/bench_startup.py [--busy 2] [--tree PATH]
(``--tree``: the source tree to measure, e.g. a worktree of the previous main, put first on
``PYTHONPATH``; default this checkout.)
"""

import argparse
import contextlib
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

CONFIGURATION = '''
import dataclasses, math, sys
import compressor_control as cc
from compressor_control import surge_control as sc
from compressor_control.components.friction import VardyBrownFriction
from compressor_control.components.piping import Volume
from compressor_control.rigs import van_helvoirt_2007
rig, SPEED, name = van_helvoirt_2007(pipeline=True), 15723.0, sys.argv[1]
if name == "bleed valve, actuator, P controller":
    rig = dataclasses.replace(rig, bleed_valve=cc.IECValve(kv=300.0, x_t=0.7, temperature=302.6),
                              actuators={"bleed_opening": cc.Actuator(time_constant=0.02)})
    op = rig.equilibrium(SPEED, 0.30, bleed_opening=0.1)
    ctrl = sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=op.p_2,
                           bias=0.1)
    rig.simulate(30.0, SPEED, 0.30, bleed_opening=0.1, controller=ctrl)
elif name == "chain line-volume-line":
    second = dataclasses.replace(rig.pipeline, length=10.0, area=0.126)
    dataclasses.replace(rig, pipeline=[rig.pipeline, Volume(2.0, rig.sound_speed), second]
                        ).simulate(30.0, SPEED, 0.3)
elif name == "free rotor":
    dataclasses.replace(rig, rotor=cc.Rotor(inertia=1.0)).simulate(30.0, SPEED, 0.5)
elif name == "Vardy-Brown friction line":
    line = dataclasses.replace(rig.pipeline, omega_l=math.inf, resistance=None,
                               friction=VardyBrownFriction(viscosity=1.86e-5, reynolds=7e5))
    dataclasses.replace(rig, pipeline=line).simulate(30.0, SPEED, 0.5)
elif name == "line ending in the throttle":
    dataclasses.replace(rig, plenum_volume=None).simulate(30.0, SPEED, 0.5)
'''
CONFIGURATIONS = ["bleed valve, actuator, P controller", "chain line-volume-line",
                  "free rotor", "Vardy-Brown friction line", "line ending in the throttle"]


def timed(command, env, cwd):
    start = time.perf_counter()
    done = subprocess.run(command, env=env, cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{command} failed:\n{done.stderr[-2000:]}")
    return time.perf_counter() - start


@contextlib.contextmanager
def busy(count):
    loops = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]
    try:
        yield
    finally:
        for loop in loops:
            loop.kill()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", type=int, default=0)
    parser.add_argument("--tree", type=Path, default=HERE.parent)
    args = parser.parse_args()
    tree = args.tree.resolve()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}; "
          f"tree {tree}; beside {args.busy} busy processes")
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as work, \
            busy(args.busy):
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(tree)}
        cli = [sys.executable, "-m", "compressor_control.cli"]
        for run in ("first", "second"):
            seconds = timed([*cli, "paper", "--out", "out"], env, work)
            print(f"  {run} `compressor-control paper`: {seconds:6.1f} s")
        for name in CONFIGURATIONS:
            seconds = timed([sys.executable, "-c", CONFIGURATION, name], env, work)
            print(f"  first 30 s run, {name}: {seconds:6.1f} s")
        rig = tree / "examples" / "anti_surge.toml"
        seconds = timed([*cli, "simulate", str(rig), "--out", "anti"], env, work)
        print(f"  examples/anti_surge.toml through the CLI: {seconds:6.1f} s")


if __name__ == "__main__":
    main()
