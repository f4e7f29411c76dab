"""Ctrl-C: the kernel runs in chunks, so Python sees an interrupt between them; a long run
or a starting command stops with one line.

Each test here failed on main before the fix it guards.
"""

import math

import numpy as np
import pytest
from rig_files import EXAMPLE, listing, short_rig_file

from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0


def test_the_kernel_is_called_in_chunks_python_sees_ctrl_c_between(monkeypatch):
    """Ctrl-C was honoured only when the kernel returned (14.7 s late): the kernel is called
    for at most CHUNK_STEPS steps at a time. (The latency is measured in
    benchmarks/bench_interrupt.py, not asserted: a timed test fails on a busy machine.)"""
    from compressor_control.simulation import kernel, simulator

    stops = []
    run = kernel.run

    def recording(*args):
        stops.append(args[7])  # u_stop, in steps
        return run(*args)

    monkeypatch.setattr(kernel, "run", recording)
    res = van_helvoirt_2007(pipeline=True).simulate(1200.0, SPEED, 0.5, output_rate=1.0)
    steps = 1200.0 / res.params["step"]
    assert len(stops) == math.ceil(steps / simulator.CHUNK_STEPS) >= 3
    assert np.all(np.diff([0.0, *stops]) <= simulator.CHUNK_STEPS + 1)


def test_ctrl_c_stops_a_long_run_while_it_steps(tmp_path):
    """SIGINT in the middle of a run: exit 130, the message, and no results on disk."""
    import signal
    import subprocess
    import sys
    import time

    # 50,000 s: minutes of stepping, at 1 Hz outputs (a small record).
    config = short_rig_file(tmp_path, t_final=50000.0,
                            **{"output_rate = 256.0": "output_rate = 1.0"})
    van_helvoirt_2007(pipeline=True).simulate(1.0, SPEED, 0.5)  # the kernel is compiled
    process = subprocess.Popen(
        [sys.executable, "-m", "compressor_control.cli", "simulate", str(config), "--out",
         str(tmp_path / "out")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The run starts after its announcement (imports and file checks done); the cached
    # kernel loads within a second or two of it, so 3 s later it is stepping.
    assert process.stdout.readline().startswith("simulating rig.toml: 50000 s")
    time.sleep(3.0)
    assert process.poll() is None
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)  # a guard against a hang, not a speed
    assert process.returncode == 130
    assert err.strip() == "compressor-control: interrupted; no results written"
    assert not (tmp_path / "out").exists() or listing(tmp_path / "out") == []


@pytest.mark.parametrize("delay", [0.3, 0.6, 1.0])  # the check itself takes seconds
def test_ctrl_c_while_the_command_starts_exits_with_one_line(delay):
    """SIGINT in the first 0.3 s printed a KeyboardInterrupt traceback: the package's import
    runs inside the launcher's handler."""
    import signal
    import subprocess
    import sys
    import time

    command = [sys.executable, "-c", "import sys, compressor_control_launcher as l; "
               "sys.argv = ['compressor-control', 'check', sys.argv[1]]; sys.exit(l.main())",
               str(EXAMPLE)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    time.sleep(delay)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=600)
    assert process.returncode == 130 and "Traceback" not in err, err
    assert err.strip() == "compressor-control: interrupted; no results written"


@pytest.mark.parametrize("cause", [KeyboardInterrupt(), None])
def test_ctrl_c_inside_an_extension_module_s_import_is_an_interrupt(monkeypatch, capsys, cause):
    """Ctrl-C while a C extension initialises (scipy's HiGHS, in CI under load) surfaced as
    ``ImportError: initialization failed`` from the KeyboardInterrupt, with a traceback: it
    exits 130 with the one line; an ImportError of another cause still propagates."""
    import builtins

    import compressor_control_launcher as launcher

    real_import = builtins.__import__

    def failing_import(name, *args, **kwargs):
        if name == "compressor_control.cli":
            raise ImportError("initialization failed") from cause
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", failing_import)
    if cause is None:
        with pytest.raises(ImportError, match="initialization failed"):
            launcher.main()
        return
    assert launcher.main() == 130
    assert capsys.readouterr().err.strip() == ("compressor-control: interrupted; no results "
                                               "written")
