"""Benchmark: what a new user meets first — compilation included.

From an empty numba cache (``NUMBA_CACHE_DIR`` set to a new folder, so nothing compiled
before counts): the first ``compressor-control paper``, the second, then the first 30 s run
of each new configuration, each in a fresh process (interpreter start, imports, cache loads
and any compilation included): a bleed valve with an actuator and a P controller, a chain
line-volume-line, a free rotor, a Vardy–Brown friction line, a line ending in the throttle,
and ``examples/anti_surge.toml`` through the CLI. ``--busy N`` runs it all beside N busy
processes of its own (a plain Python loop each), the machine a user works on.

``--against REV`` measures a fresh checkout of the revision REV too (the previous main), the
two trees taking turns at every row, and prints them side by side with their ratio.
``--fresh-venv`` gives each tree a new virtual environment with ``pip install -e`` of it,
as the README's Quick start does (the install's time is printed too; the package registry
must be reachable); without it both run on this interpreter, the tree first on
``PYTHONPATH``.

Run by hand:  python benchmarks/bench_startup.py [--busy 2] [--against REV] [--fresh-venv]
              [--tree PATH]
(``--tree``: the source tree to measure, default this checkout as it is, uncommitted changes
included.)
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


ROWS = ("first `compressor-control paper`", "second `compressor-control paper`",
        *(f"first 30 s run, {name}" for name in CONFIGURATIONS),
        "examples/anti_surge.toml through the CLI")


class Tree:
    """A source tree to measure: its interpreter, environment and scratch folders."""

    def __init__(self, label, path, python, stack):
        self.label, self.path, self.python = label, path, python
        cache = stack.enter_context(tempfile.TemporaryDirectory())
        self.work = stack.enter_context(tempfile.TemporaryDirectory())
        self.env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        if python == sys.executable:  # this interpreter: the tree first on the path
            self.env["PYTHONPATH"] = str(path)

    def commands(self):
        """Each row's command, in the order of :data:`ROWS`."""
        cli = [self.python, "-m", "compressor_control.cli"]
        rig = self.path / "examples" / "anti_surge.toml"
        return [[*cli, "paper", "--out", "out"], [*cli, "paper", "--out", "out"],
                *([self.python, "-c", CONFIGURATION, name] for name in CONFIGURATIONS),
                [*cli, "simulate", str(rig), "--out", "anti"]]


def checkout(revision, stack):
    """A fresh checkout of ``revision`` of this repository (a detached git worktree,
    removed at the end)."""
    folder = Path(stack.enter_context(tempfile.TemporaryDirectory())) / "tree"
    subprocess.run(["git", "-C", str(HERE.parent), "worktree", "add", "--quiet", "--detach",
                    str(folder), revision], check=True)
    stack.callback(subprocess.run, ["git", "-C", str(HERE.parent), "worktree", "remove",
                                    "--force", str(folder)], check=False)
    return folder


def fresh_venv(tree, stack):
    """A new virtual environment with ``pip install -e tree``: its python, and the
    install's seconds."""
    folder = Path(stack.enter_context(tempfile.TemporaryDirectory())) / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(folder)], check=True)
    python = str(folder / "bin" / "python")
    start = time.perf_counter()
    done = subprocess.run([python, "-m", "pip", "install", "--quiet", "-e", str(tree)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"pip install -e {tree} failed:\n{done.stderr[-2000:]}")
    return python, time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", type=int, default=0)
    parser.add_argument("--tree", type=Path, default=HERE.parent)
    parser.add_argument("--against", metavar="REV", default=None)
    parser.add_argument("--fresh-venv", action="store_true")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}; "
          f"beside {args.busy} busy processes")
    with contextlib.ExitStack() as stack:
        paths = [("this", args.tree.resolve())]
        if args.against:
            paths.append((args.against, checkout(args.against, stack)))
        trees = []
        for label, path in paths:
            python = sys.executable
            if args.fresh_venv:
                python, seconds = fresh_venv(path, stack)
                print(f"  {label}: `pip install -e` into a new venv: {seconds:.1f} s")
            trees.append(Tree(label, path, python, stack))
            print(f"  {label}: {path}")
        stack.enter_context(busy(args.busy))
        width = max(len(name) for name in ROWS)
        print(f"  {'':{width}s}" + "".join(f"{tree.label[:12]:>13s}" for tree in trees)
              + ("      ratio" if len(trees) == 2 else ""))
        commands = [tree.commands() for tree in trees]
        for row, name in enumerate(ROWS):
            seconds = [timed(commands[k][row], tree.env, tree.work)
                       for k, tree in enumerate(trees)]
            ratio = f"{seconds[0] / seconds[1]:11.2f}" if len(seconds) == 2 else ""
            print(f"  {name:{width}s}" + "".join(f"{t:11.1f} s" for t in seconds) + ratio)


if __name__ == "__main__":
    main()
