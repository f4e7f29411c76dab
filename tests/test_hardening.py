"""Hardening (issue #12): bad input is refused by name, nothing fails silently or half-way.

Each test here failed on main before the fix it guards.
"""

import math
from fractions import Fraction
from math import factorial
from pathlib import Path

import numpy as np
import pytest

from compressor_control import ConfigError, ParameterError
from compressor_control.components.delay import MAX_ORDER, pade_ss, pade_tf
from compressor_control.rigs import van_helvoirt_2007, van_helvoirt_2007_line

SPEED = 15723.0


def exact_pade(order, omega):
    """The exact [n/n] Padé approximant of e^{-s} at s = jω: Q(-jω)/Q(jω) for the
    denominator Q with rational coefficients, its phase -2 arg Q(jω) evaluated in fractions."""
    c = [Fraction(factorial(2 * order - k) * factorial(order),
                  factorial(2 * order) * factorial(k) * factorial(order - k))
         for k in range(order + 1)]
    values = []
    for w in omega:
        x = Fraction(w)
        re = sum(c[k] * (-1) ** (k // 2) * x**k for k in range(0, order + 1, 2))
        im = sum(c[k] * (-1) ** ((k - 1) // 2) * x**k for k in range(1, order + 1, 2))
        scale = max(abs(re), abs(im))
        values.append(np.exp(-2j * math.atan2(float(im / scale), float(re / scale))))
    return np.array(values)


@pytest.mark.parametrize("order", [8, 40, 80, 150, MAX_ORDER])
def test_high_pade_orders_are_the_exact_approximant_and_stable(order):
    # Poles from the monomial coefficients lost all accuracy by order 30 and turned unstable
    # near 80; from the Bessel recurrence the realisation stays on the exact approximant.
    omega = np.linspace(0.05, 1.5 * order, 25)
    delay = pade_ss(1.0, order)
    response = np.array([complex(delay(1j * w)) for w in omega])
    np.testing.assert_allclose(response, exact_pade(order, omega), rtol=0, atol=1e-12)
    assert np.max(np.linalg.eigvals(delay.A).real) < 0


def test_pade_orders_beyond_double_precision_are_refused_by_name():
    with pytest.raises(ParameterError, match="^order:.*<= 20"):
        pade_tf(0.05, 80)  # the transfer-function form: poles from 1 to 1e51 coefficients
    with pytest.raises(ParameterError, match="^order:"):
        van_helvoirt_2007_line().delay(80)
    with pytest.raises(ParameterError, match="^order:"):
        pade_ss(0.05, MAX_ORDER + 1)
    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(SPEED, 0.5)
    for call in (lambda n: rig.linearize(op, pade_order=n),
                 lambda n: rig.pipeline.two_port(pade_order=n),
                 lambda n: rig.steady_state(op, pade_order=n),
                 lambda n: rig.frequency_response(op, [1.0], delay="pade", pade_order=n),
                 lambda n: rig.nonlinear_system(pade_order=n)):
        with pytest.raises(ParameterError, match="^pade_order:"):
            call(MAX_ORDER + 1)


def test_high_pade_orders_give_finite_stable_models():
    """Orders >= 76 returned NaN from linearize, two_port and steady_state."""
    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(SPEED, 0.5)
    omega = np.linspace(0.5, 60.0, 30)
    exact = rig.frequency_response(op, omega).frdata
    lin = rig.linearize(op, pade_order=80)
    assert np.all(np.isfinite(lin.A)) and np.all(np.isfinite(rig.steady_state(op, pade_order=80)))
    assert np.max(np.linalg.eigvals(lin.A).real) < 0  # below the surge line: stable
    pade = rig.frequency_response(op, omega, delay="pade", pade_order=80).frdata
    np.testing.assert_allclose(pade, exact, rtol=0, atol=1e-8 * np.max(np.abs(exact)))
    assert np.all(np.isfinite(rig.pipeline.two_port(pade_order=100).A))


# -- unvalidated state -----------------------------------------------------------------------

def test_hand_written_operating_points_and_speed_lines_are_checked():
    import dataclasses

    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(SPEED, 0.5)
    # A NaN slope once gave a NaN StateSpace.
    with pytest.raises(ParameterError, match="^compressor_slope:"):
        dataclasses.replace(op, compressor_slope=math.nan)
    with pytest.raises(ParameterError, match="^throttle_opening:"):
        dataclasses.replace(op, throttle_opening=1.5)
    line = rig.compressor.lines[0]
    with pytest.raises(ParameterError, match="^peak_pressure:"):
        dataclasses.replace(line, peak_pressure=line.peak_pressure * 1.1)  # off its polynomial
    with pytest.raises(ParameterError, match="^stable:"):
        dataclasses.replace(line, stable=[np.nan, 1.0, 2.0])
    with pytest.raises(ParameterError, match="^shutoff_pressure:"):
        dataclasses.replace(line, shutoff_pressure=2 * line.peak_pressure)


def test_controller_set_points_are_checked_by_name():
    from compressor_control import surge_control as sc

    # A NaN set-point once surfaced as "the plenum pressure p_2 fell to zero".
    with pytest.raises(ParameterError, match=r"^setpoint\['p_2'\]:"):
        sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=math.nan,
                        bias=0.1)
    with pytest.raises(ParameterError, match="^setpoint:.*not inputs"):
        sc.FeedbackController(sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening",
                                              setpoint=1.5e5, bias=0.1).system,
                              {"p_2": 1.5e5, "p_c": 1.6e5}, 0.1)
    with pytest.raises(ParameterError, match="^anti_windup:"):
        sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=1.5e5,
                        bias=0.1, anti_windup="no")


def test_frozen_objects_cannot_be_changed_through_what_they_hold():
    import dataclasses

    from compressor_control import Actuator, IECValve

    rig = van_helvoirt_2007(pipeline=True)
    with pytest.raises(ValueError, match="read-only"):
        rig.compressor.lines[1].stable[-1] += 2e4  # once changed later equilibria silently
    with pytest.raises(ValueError, match="read-only"):
        rig.compressor.table.coeffs[0, 0] = 0.0
    with pytest.raises(TypeError):
        rig.actuators["throttle_opening"] = "junk"
    surge_line = rig.surge_line([15723.0, 19512.0])
    with pytest.raises(ValueError, match="read-only"):
        surge_line.m_dot[0] = 0.0
    bleed = dataclasses.replace(rig, bleed_valve=IECValve(kv=300.0, x_t=0.7),
                                actuators={"bleed_opening": Actuator(time_constant=0.02)})
    from compressor_control import surge_control as sc

    ctrl = sc.proportional(1e-4, measurement="p_2", actuator="bleed_opening", setpoint=1.5e5,
                           bias=0.1)
    with pytest.raises(TypeError):
        ctrl.setpoint["p_2"] = 0.0
    assert bleed.actuator("bleed_opening").time_constant == 0.02


def test_inputs_controllers_and_run_settings_are_copies_nobody_can_edit():
    """pl.values could be rebound; a FeedbackController kept the caller's StateSpace (editing
    K.C afterwards changed the closed loop) and exposed it; RunSettings.options held
    writable arrays."""
    import control as ct

    from compressor_control import piecewise_linear
    from compressor_control import surge_control as sc
    from compressor_control.config.load import RunSettings

    times = np.array([0.0, 1.0])
    pl = piecewise_linear(times, [0.5, 0.4])
    times[1] = 5.0  # the caller's array is theirs
    assert pl.times[1] == 1.0
    with pytest.raises(AttributeError, match="immutable"):
        pl.values = np.array([0.1, 0.2])
    with pytest.raises(ValueError, match="read-only"):
        pl.values[0] = 0.1
    K = ct.ss([[-1.0]], [[1.0]], [[2e-5]], [[0.0]], inputs=["p_2"], outputs=["bleed_opening"])
    ctrl = sc.FeedbackController(K, setpoint={"p_2": 1.5e5})
    K.C[0, 0] = 1.0
    assert ctrl.system.C[0, 0] == 2e-5
    for matrix in (ctrl.system.A, ctrl.system.B, ctrl.system.C, ctrl.system.D):
        with pytest.raises(ValueError, match="read-only"):
            matrix[0, 0] = 1e3
    state = np.array([1.0, 2.0])
    run = RunSettings(1.0, SPEED, pl, {"initial_state": state})
    state[0] = 9.0
    assert run.options["initial_state"][0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        run.options["initial_state"][0] = 3.0


@pytest.mark.parametrize(("build", "name"), [
    (lambda: __import__("compressor_control").IECValve(kv=1.0, characteristic=["linear"]),
     "characteristic"),
    (lambda: __import__("compressor_control").IECValve(kv=1.0, gas="air"), "gas"),
    (lambda: __import__("dataclasses").replace(van_helvoirt_2007().compressor, extrapolate="no"),
     "extrapolate"),
    (lambda: van_helvoirt_2007(pipeline=False).equilibrium(SPEED, 0.5, bleed_opening=0.5),
     "bleed_opening"),
    (lambda: van_helvoirt_2007(pipeline=False).equilibrium(SPEED, 0.5, ccv_opening=0.5),
     "ccv_opening"),
    (lambda: van_helvoirt_2007().simulate(1.0, SPEED, 0.5, pressure_dependent="no"),
     "pressure_dependent"),
    (lambda: __import__("dataclasses").replace(van_helvoirt_2007(), gas="air"), "gas"),
    (lambda: __import__("dataclasses").replace(van_helvoirt_2007(), actuators=["x"]),
     "actuators"),
])
def test_strict_types_are_refused_by_name(build, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        build()


def test_a_line_without_low_pass_simulates_without_warnings():
    """With ω_l = ∞ every run emitted four RuntimeWarnings (ω_l interpolated); pytest turns
    warnings into errors here, and ω_l is reported as exactly what it is."""
    import dataclasses

    rig = van_helvoirt_2007(pipeline=True)
    rig = dataclasses.replace(rig, pipeline=dataclasses.replace(rig.pipeline, omega_l=math.inf))
    res = rig.simulate(1.0, SPEED, 0.5)
    outputs = np.asarray(res.outputs)
    labels = list(res.output_labels)
    assert np.all(outputs[labels.index("omega_l")] == math.inf)
    assert np.all(np.isfinite(np.delete(outputs, labels.index("omega_l"), axis=0)))


# -- size limits -------------------------------------------------------------------------------

@pytest.mark.parametrize(("t_final", "options", "name"), [
    (1e7, {}, "t_final"),                          # 5e9 steps
    (10.0, {"output_rate": 1e9}, "output_rate"),   # 1e10 samples
    (10.0, {"max_step": 1e-9}, "max_step"),        # 1e10 steps
    (60.0, {"max_step": 2e-7}, "max_step"),        # 3e8 steps: 10 GiB of tabulated input
])
def test_runs_too_big_for_memory_are_refused_before_they_start(t_final, options, name):
    """They ended in numpy's MemoryError, sometimes after the run."""
    from compressor_control.simulation.simulator import MAX_BYTES, MAX_STEPS

    assert MAX_BYTES == 4 * 1024**3 and MAX_STEPS == 10**9  # as documented
    rig = van_helvoirt_2007(pipeline=True)
    with pytest.raises(ParameterError, match=f"^{name}:.*MAX_"):
        rig.simulate(t_final, SPEED, lambda t: 0.5 + 0.0 * t, **options)


@pytest.mark.parametrize("run", [
    lambda rig: rig.simulate(1.0, SPEED, 0.5, line_model="moc", reaches=10**6),
    lambda rig: __import__("compressor_control.simulation.moc", fromlist=["x"]).simulate_line(
        rig.pipeline, 10.0, reaches=10**5,
        inlet=__import__("compressor_control.simulation.moc", fromlist=["x"]).Boundary(
            "flow", 0.01),
        outlet=__import__("compressor_control.simulation.moc", fromlist=["x"]).Boundary(
            "pressure", 2e5)),
])
def test_moc_runs_too_big_to_finish_are_refused_before_they_start(run):
    """reaches=10**6 ran for hours (> 120 s seen): 2.3e7 steps of a million nodes."""
    from compressor_control.simulation.moc import MAX_NODE_STEPS

    with pytest.raises(ParameterError, match=r"^reaches:.*MAX_NODE_STEPS"):
        run(van_helvoirt_2007(pipeline=True))
    assert MAX_NODE_STEPS == 2 * 10**9  # as documented


# -- results on disk ---------------------------------------------------------------------------

EXAMPLE = Path(__file__).parent.parent / "examples" / "van_helvoirt_2007.toml"


def short_rig_file(tmp_path, t_final=2.0, **replace):
    text = EXAMPLE.read_text().replace("t_final = 60.0", f"t_final = {t_final}")
    for old, new in replace.items():
        text = text.replace(old, new)
    path = tmp_path / "rig.toml"
    path.write_text(text)
    return path


def listing(directory):
    return sorted(p.name for p in directory.iterdir())


def test_an_interrupted_write_leaves_the_previous_set_untouched(tmp_path, monkeypatch, capsys):
    from compressor_control import cli

    out = tmp_path / "out"
    config = short_rig_file(tmp_path)
    assert cli.main(["simulate", str(config), "--out", str(out)]) == 0
    before = {name: (out / name).read_bytes() for name in listing(out)}
    assert list(before) == ["rig.csv", "rig.npz"]

    def interrupted(*args, **kwargs):  # Ctrl-C while the NPZ is written, after the CSV
        raise KeyboardInterrupt

    from compressor_control.calibration import records

    monkeypatch.setattr(records.np, "savez", interrupted)  # the writer the CLI uses
    config.write_text(config.read_text().replace("speed = 15723.0", "speed = 19512.0"))
    assert cli.main(["simulate", str(config), "--out", str(out)]) == 130
    assert capsys.readouterr().err.strip().count("\n") == 0  # one line
    assert listing(out) == ["rig.csv", "rig.npz"]  # no temporary or partial file
    assert {name: (out / name).read_bytes() for name in listing(out)} == before


def test_a_set_that_would_replace_a_folder_is_refused_whole(tmp_path, capsys):
    """The second file's move failed (rig.npz a folder) and left the new rig.csv beside the
    old results: every target is checked before the commit."""
    from compressor_control import cli

    out = tmp_path / "out"
    config = short_rig_file(tmp_path)
    assert cli.main(["simulate", str(config), "--out", str(out)]) == 0
    before = (out / "rig.csv").read_bytes()
    (out / "rig.npz").unlink()
    (out / "rig.npz").mkdir()
    config.write_text(config.read_text().replace("speed = 15723.0", "speed = 19512.0"))
    assert cli.main(["simulate", str(config), "--out", str(out)]) == 1
    assert "rig.npz is a folder" in capsys.readouterr().err
    assert listing(out) == ["rig.csv", "rig.npz"] and (out / "rig.csv").read_bytes() == before


KILLED_WHILE_MOVING = """
import os, sys
from compressor_control import _atomic, cli
moves = []
rename = os.rename
def replace(src, dst):
    if os.path.dirname(os.fspath(dst)) == sys.argv[2]:  # not numba's cache files
        moves.append(dst)
        if len(moves) == 2:
            os._exit(9)  # SIGKILL-like: no cleanup, between the set's two moves
    rename(src, dst)
os.replace = replace
sys.exit(cli.main(["simulate", sys.argv[1], "--out", sys.argv[2]]))
"""


def test_a_set_killed_while_its_files_move_is_completed_by_the_next_reader(tmp_path):
    """A kill between the two moves left a CSV of one run beside an NPZ of another (961 vs 81
    samples): the set is committed by one rename, and whoever comes next finishes it."""
    import subprocess
    import sys

    from compressor_control import _atomic, cli
    from compressor_control.calibration import read_record

    out = tmp_path / "out"
    assert cli.main(["simulate", str(short_rig_file(tmp_path, t_final=1.0)), "--out",
                     str(out)]) == 0
    longer = short_rig_file(tmp_path, t_final=3.0)
    run = subprocess.run([sys.executable, "-c", KILLED_WHILE_MOVING, str(longer), str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 9, run.stderr
    assert _atomic.PENDING in listing(out)  # committed, not yet in place
    csv, npz = read_record(out / "rig.csv"), read_record(out / "rig.npz")
    assert listing(out) == ["rig.csv", "rig.npz"]
    assert csv.time[-1] == npz.time[-1] == 3.0 and csv.time.size == npz.time.size


def test_ctrl_c_while_a_set_commits_completes_it_and_says_so(tmp_path, monkeypatch, capsys):
    """It completed the set but printed "no results written"."""
    import os
    import signal

    from compressor_control import _atomic, cli
    from compressor_control.calibration import read_record

    commit = _atomic._commit

    def interrupted(staging, directory):
        os.kill(os.getpid(), signal.SIGINT)  # held back until the set is in place
        commit(staging, directory)

    monkeypatch.setattr(_atomic, "_commit", interrupted)
    out = tmp_path / "out"
    assert cli.main(["simulate", str(short_rig_file(tmp_path)), "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert f"the complete results in {out} were written" in err and "no results" not in err
    assert listing(out) == ["rig.csv", "rig.npz"]
    assert read_record(out / "rig.npz").time[-1] == 2.0


def test_a_result_set_appears_whole_with_normal_permissions(tmp_path):
    import os

    from compressor_control import _atomic

    out = tmp_path / "out"
    stale = out / f"{_atomic.STAGING}killed"  # a killed run's staging folder
    stale.mkdir(parents=True)
    (stale / "rig.csv").write_text("partial")
    with _atomic.file_set(out) as staging:
        (staging / "a.csv").write_text("1")
        (staging / "a.npz").write_bytes(b"2")
        assert listing(out) == [staging.name]  # nothing visible before the end
    assert listing(out) == ["a.csv", "a.npz"]  # the stale folder is gone too
    umask = os.umask(0)
    os.umask(umask)
    assert (out / "a.csv").stat().st_mode & 0o777 == 0o666 & ~umask


def test_a_set_written_inside_another_joins_it(tmp_path):
    # save_rig into a command's staging folder: the inner set must not wait for the outer's
    # lock (it deadlocked once) and its file must appear with the outer set, not before.
    from compressor_control import _atomic
    from compressor_control.config import save_rig
    from compressor_control.config.load import RunSettings

    out = tmp_path / "out"
    with _atomic.file_set(out) as staging:
        (staging / "REPORT.md").write_text("report")
        save_rig(staging / "fitted.toml", van_helvoirt_2007(), RunSettings(1.0, 15723.0, 0.5,
                                                                           {}))
        assert listing(out) == [staging.name]
    assert listing(out) == ["REPORT.md", "fitted.toml"]


def test_result_sets_of_two_runs_commit_one_after_the_other(tmp_path):
    """Two runs into one folder: the second waits for the first's commit (a lock on the
    folder), so the files of one set are never mixed with the other's."""
    import threading

    from compressor_control import _atomic

    out = tmp_path / "out"
    out.mkdir()
    committed = threading.Event()

    def run():
        with _atomic.file_set(out) as staging:
            (staging / "a.csv").write_text("second")
            (staging / "a.npz").write_text("second")
        committed.set()

    with _atomic._locked(out, blocking=True):  # a first run, committing
        worker = threading.Thread(target=run)
        worker.start()
        assert not committed.wait(0.5)
        assert not (out / "a.csv").exists()
    worker.join(5.0)
    assert committed.is_set() and (out / "a.npz").read_text() == "second"


def test_a_failed_paper_study_leaves_no_figures_without_their_report(tmp_path, monkeypatch):
    from compressor_control import study

    def broken(*args, **kwargs):
        raise RuntimeError("report failed")

    monkeypatch.setattr(study, "_report", broken)
    with pytest.raises(RuntimeError, match="report failed"):
        study.run_paper_study(tmp_path / "out", record=30.0, log=lambda message: None)
    assert listing(tmp_path / "out") == []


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


# -- rig files ---------------------------------------------------------------------------------

def example_keys():
    """(file, section, key, line number) of every one-line ``key = value`` of the example
    files (the open-loop study and the closed-loop anti-surge scenario)."""
    found = []
    for path in (EXAMPLE, EXAMPLE.parent / "anti_surge.toml"):
        section = None
        for number, line in enumerate(path.read_text().splitlines()):
            text = line.split("#")[0].strip()
            if text.startswith("["):
                section = text.strip("[] ")
            elif "=" in text and not text.endswith("[") and section:
                found.append((path, section, text.split("=")[0].strip(), number))
    return found


BAD_VALUES = ['"text"', "[1, 2]", '["a"]', "{ x = 1 }", "true", "nan", "-inf", "-1.0"]


@pytest.mark.parametrize(("path", "section", "key", "number"), example_keys(),
                         ids=[f"{p.stem}:{s}.{k}" for p, s, k, _ in example_keys()])
def test_every_bad_value_of_every_key_is_named_as_written(tmp_path, path, section, key,
                                                          number):
    """A list where a string belongs once gave a traceback, an omega_l_tau of -1 an error
    about a derived ω_l of -22.64."""
    import tomllib

    from compressor_control.config import ConfigError, load_config

    accepted = {("run", "pressure_dependent", "true"), ("compressor", "extrapolate", "true"),
                ("controller", "anti_windup", "true"),
                ("controller", "kp", "-1.0"), ("controller", "ki", "-1.0")}  # signed gains
    for value in BAD_VALUES:
        if (section, key, value) in accepted:
            continue
        lines = path.read_text().splitlines()
        lines[number] = f"{key} = {value}"
        config = tmp_path / "rig.toml"
        config.write_text("\n".join(lines))
        given = tomllib.loads(f"v = {value}")["v"]
        try:
            load_config(config)
        except ConfigError as exc:
            assert exc.name == f"{section}.{key}" or exc.name.startswith(f"{section}.{key}."), \
                (value, str(exc))
            if "unknown key" not in str(exc):  # else the key itself is what is wrong
                assert repr(given)[:20] in str(exc), (value, str(exc))
        else:
            pytest.fail(f"{section}.{key} = {value} was accepted")


@pytest.mark.parametrize(("old", "new", "key"), [
    ("opening = [0.6, 0.25] }", 'opening = [0.6, 0.25], kind = "step" }',
     "run.throttle_opening.kind"),
    ('characteristic = "linear"', 'characteristic = "linear"\ngain = 0.04', "throttle.gain"),
    ("omega_l_tau = 2.0", "omega_l_tau = -1", "line.omega_l_tau"),
    ("kappa = 1.25", "kappa = 0.0", "line.kappa"),
    ("x_t = 0.4", "x_t = 1.5", "throttle.x_t"),
])
def test_rig_file_errors_name_the_key_as_written(tmp_path, old, new, key):
    from compressor_control.config import ConfigError, load_config

    assert old in EXAMPLE.read_text()
    config = tmp_path / "rig.toml"
    config.write_text(EXAMPLE.read_text().replace(old, new, 1))
    with pytest.raises(ConfigError, match=f"^{key}:"):
        load_config(config)


def test_a_bad_rig_file_exits_2_with_one_line(tmp_path, capsys):
    from compressor_control.cli import main

    config = tmp_path / "rig.toml"
    config.write_bytes(EXAMPLE.read_bytes().replace(b"Table 1", b"Table \xff"))  # not UTF-8
    assert main(["simulate", str(config), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "not UTF-8" in err and "\n" not in err
    config.write_text(EXAMPLE.read_text().replace('type = "iec"', 'type = ["iec"]'))
    assert main(["simulate", str(config), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "throttle.type" in err and "['iec']" in err and "\n" not in err



# -- NaN in, NaN out; sizes that cannot fit; wrong types (#27 items 6, 7, 9) ------------------

@pytest.mark.parametrize(("call", "name"), [
    (lambda rig: rig.pipeline.steady_state(math.nan, 2e5), "q_i"),
    (lambda rig: rig.pipeline.steady_state(1.0, math.inf), "p_j"),
    (lambda rig: __import__("compressor_control").Actuator(time_constant=0.1).derivative(
        math.nan, 0.5), "command"),
    (lambda rig: __import__("compressor_control").SquareRootThrottle(gain=3.0).pressure_drop(
        [1.0, math.nan], 0.5), "m_dot"),
    (lambda rig: rig.line_drop(math.nan), "m_dot"),
    (lambda rig: rig.line_drop("1.0"), "m_dot"),
])
def test_non_finite_arguments_are_refused_where_they_enter(call, name):
    """They came back as NaN."""
    with pytest.raises(ParameterError, match=f"^{name}: "):
        call(van_helvoirt_2007(pipeline=True))


def test_features_of_a_response_with_a_nan_sample_are_refused():
    """surge_frequency and power_spectrum returned NaN."""
    import control as ct

    from compressor_control.analysis import power_spectrum, surge_frequency

    t = np.linspace(0.0, 10.0, 2561)
    m = 3.0 + np.sin(2 * np.pi * 0.5 * t)
    y = np.vstack([m, 1.5e5 + 1e3 * np.sin(2 * np.pi * 0.5 * t)])
    y[1, 1000] = math.nan
    y[0, 1200] = math.nan
    response = ct.TimeResponseData(t, y, output_labels=["m_c", "p_c"], issiso=False)
    with pytest.raises(ParameterError, match=r"^response: p_c holds a NaN .*t = 3.90625 s"):
        power_spectrum(response)
    with pytest.raises(ParameterError, match=r"^response: m_c holds a NaN .*sample 1200"):
        surge_frequency(response)


@pytest.mark.parametrize(("call", "name", "limit"), [
    (lambda rig: rig.pipeline.frequency_response(np.linspace(0.0, 1e3, 10**7)), "omega",
     "MAX_FREQUENCIES"),
    (lambda rig: rig.pipeline.resonances(10**9), "count", "MAX_FREQUENCIES"),
    (lambda rig: rig.pipeline.simulate(1e9, 0.01, 2e5), "t_final", "MAX_BYTES"),
    (lambda rig: __import__("compressor_control.calibration", fromlist=["x"]).grid(
        {"duct_length": range(10**5), "plenum_volume": range(10**5)}), "axes", "MAX_CASES"),
])
def test_sizes_that_cannot_fit_are_refused_by_name_before_allocating(call, name, limit):
    with pytest.raises(ParameterError, match=f"^{name}: .*{limit}"):
        call(van_helvoirt_2007(pipeline=True))


@pytest.mark.parametrize(("executor", "message"), [
    ("threads", "executor: must be an Executor"),
    ("shut down", "executor: cannot take the cases"),
])
def test_a_sweep_without_a_working_executor_is_refused_by_name(executor, message):
    from concurrent.futures import ThreadPoolExecutor

    from compressor_control.calibration import sweep

    if executor == "shut down":
        executor = ThreadPoolExecutor(1)
        executor.shutdown()
    with pytest.raises(ParameterError, match=message):
        sweep(van_helvoirt_2007(pipeline=True), [{"duct_length": 10.0}], speed=SPEED,
              throttle_opening=0.25, t_final=2.0, t_start=1.0, executor=executor)


def test_strings_are_not_numbers():
    """'0.5' was parsed as 0.5 (piecewise_linear(['0', '1'], ...), frequencies 'abc')."""
    from compressor_control import piecewise_linear

    rig = van_helvoirt_2007(pipeline=True)
    for call, name in [(lambda: piecewise_linear(["0", "1"], [0.5, 0.4]), "times"),
                       (lambda: piecewise_linear([0, 1], ["a", "b"]), "values"),
                       (lambda: piecewise_linear([[0, 1], [2]], [0.5, 0.4]), "times"),
                       (lambda: rig.pipeline.frequency_response("abc"), "omega"),
                       (lambda: rig.pipeline.frequency_response([1.0, 2j]), "omega")]:
        with pytest.raises(ParameterError, match=f"^{name}: must be an array"):
            call()


ROW = "[13783.0, 3.097057, 44729.930]"


@pytest.mark.parametrize(("old", "new", "key"), [
    (ROW, '[13783.0, "3.097057", 44729.930]', "compressor.points"),
    ("time = [0.0, 2.0]", 'time = [0.0, "2"]', "run.throttle_opening"),
    ("t_final = 2.0", "t_final = " + "9" * 400, "run.t_final"),  # short_rig_file's 2 s
])
def test_rig_file_strings_and_huge_integers_are_refused_by_key(tmp_path, old, new, key):
    """A string in a map row or a schedule was parsed as a number; a 400-digit integer gave
    an OverflowError traceback."""
    from compressor_control.config import load_config

    with pytest.raises(ConfigError, match=f"^{key}: expected"):
        load_config(short_rig_file(tmp_path, **{old: new}))


def test_a_run_simulate_refuses_is_the_rig_files_error(tmp_path, capsys):
    """t_final = 1e12 exited 1 without the file's name; it is a usage error of the file."""
    from compressor_control import cli

    config = short_rig_file(tmp_path, t_final=1e12)
    assert cli.main(["simulate", str(config), "--out", str(tmp_path / "out")]) == 2
    assert f"{config}: run.t_final: the run would take" in capsys.readouterr().err


def test_a_rig_file_with_a_byte_order_mark_loads(tmp_path):
    from compressor_control.config import load_config

    path = short_rig_file(tmp_path)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    _, run = load_config(path)
    assert run.t_final == 2.0


def _rig_and_op():
    rig = van_helvoirt_2007(pipeline=True)
    return rig, rig.equilibrium(SPEED, 0.5)


@pytest.mark.parametrize(("call", "name"), [
    (lambda rig, op: rig.linearize(None), "op"),
    (lambda rig, op: rig.steady_state("op"), "op"),
    (lambda rig, op: rig.frequency_response("op", [1.0]), "op"),
    (lambda rig, op: rig.simulate(1.0, SPEED, lambda t: None), "throttle_opening"),
    (lambda rig, op: rig.simulate(1.0, SPEED, lambda t: "0.5"), "throttle_opening"),
    (lambda rig, op: rig.simulate(1.0, SPEED, lambda t: [0.5, 0.4]), "throttle_opening"),
    (lambda rig, op: rig.simulate(1.0, SPEED, lambda t: 0.5 + 1j), "throttle_opening"),
    (lambda rig, op: rig.simulate(1.0, lambda t: None, 0.5), "speed"),
    (lambda rig, op: rig.simulate(1.0, SPEED, 0.5, initial_state="eq"), "initial_state"),
    (lambda rig, op: rig.simulate(1.0, SPEED, 0.5, initial_state={"m_c": 1.0}),
     "initial_state"),
    (lambda rig, op: rig.simulate(["0", "1"], SPEED, 0.5), "t_final"),
    (lambda rig, op: rig.surge_line("15723"), "speeds"),
    (lambda rig, op: rig.actuator("bogus"), "name"),
    (lambda rig, op: __import__("compressor_control").surge_control.proportional(
        1e-4, measurement="p_2", actuator="bogus", setpoint=1.5e5, bias=0.1), "actuator"),
    (lambda rig, op: __import__("compressor_control").CompressorMap.from_points(
        [[13783.0, 3.0, 4e4], [13783.0, 3.5]], shutoff_pressure={13783.0: 3e4}), "points"),
    (lambda rig, op: __import__("compressor_control").IECValve(kv=300.0, x_t=0.7).mass_flow(
        [2e5, 2.1e5], [1e5, 1e5, 1e5], 0.5), "p_up"),
    (lambda rig, op: rig.compressor.pressure_rise("3.0", SPEED), "m_dot"),
])
def test_wrong_types_and_shapes_are_refused_by_name(call, name):
    """They reached numpy or python-control (AttributeError, TypeError, a broadcast
    ValueError), or a string was read as a number."""
    rig, op = _rig_and_op()
    with pytest.raises(ParameterError, match=f"^{name}: "):
        call(rig, op)


@pytest.mark.parametrize(("old", "new", "key"), [
    ("t_final = 2.0", "t_final = 1e12", "run.t_final"),
    ("output_rate = 256.0", "output_rate = 1e12", "run.output_rate"),
])
def test_check_finds_what_simulate_would_refuse(tmp_path, capsys, old, new, key):
    """check exited 0 on a t_final or an output_rate that simulate then refused."""
    from compressor_control import cli

    config = short_rig_file(tmp_path, **{old: new})
    assert cli.main(["check", str(config)]) == 2
    assert f"{config}: {key}: " in capsys.readouterr().err


def test_a_dry_run_plans_what_the_run_takes():
    rig = van_helvoirt_2007(pipeline=True)
    plan = rig.simulate(2.0, SPEED, 0.5, dry_run=True)
    res = rig.simulate(2.0, SPEED, 0.5)
    assert plan.samples == res.time.size and plan.step == res.params["step"]
    assert plan.steps == math.ceil(2.0 / plan.step - 1e-9)
    moc = rig.simulate(2.0, SPEED, 0.5, line_model="moc", reaches=16, dry_run=True)
    assert moc.step == pytest.approx(rig.pipeline.tau / 16, rel=1e-12)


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


# -- huge but finite parameters (#27 item 6) ---------------------------------------------------

@pytest.mark.parametrize(("build", "name"), [
    (lambda rig: __import__("compressor_control").Gas(gamma=1e308), "gamma"),
    (lambda rig: __import__("compressor_control").Gas(gamma=1e30), "gamma"),
    (lambda rig: __import__("compressor_control").Gas(gas_constant=1e30), "gas_constant"),
    (lambda rig: __import__("compressor_control").SquareRootThrottle(gain=1e308), "gain"),
    (lambda rig: __import__("dataclasses").replace(rig.pipeline, omega_l=1e308), "omega_l"),
    (lambda rig: __import__("dataclasses").replace(rig.pipeline, resistance=1e30),
     "resistance"),
    (lambda rig: __import__("compressor_control").components.friction.BlasiusFriction(
        viscosity=1e308), "viscosity"),
])
def test_huge_parameters_are_refused_where_they_enter(build, name):
    """1e308 gave NaN or inf results, or Overflow/ZeroDivision tracebacks deep inside."""
    with pytest.raises(ParameterError, match=f"^{name}: (must|R/Z0 = 1.17e\\+26 is over)"):
        build(van_helvoirt_2007(pipeline=True))


def test_a_line_filter_too_fast_to_step_is_refused_by_name():
    """ω_l = 1e30 ran into "p_2 fell to zero" (RK4 unstable on the low-pass); the line's
    fastest filter sets the steps per delay, and a need beyond 1e6 is refused."""
    import dataclasses

    rig = van_helvoirt_2007(pipeline=True)
    fast = dataclasses.replace(rig, pipeline=dataclasses.replace(rig.pipeline, omega_l=1e30))
    with pytest.raises(ParameterError, match=r"^line: its fastest filter needs 2.21e\+28 RK4"):
        fast.simulate(1.0, SPEED, 0.5)
    line = rig.pipeline  # the preset: ω_l τ = 2, ω_d τ = 0.8, κ = 1.25: one step is stable
    assert line.min_steps_per_delay == 1
    stiff = dataclasses.replace(line, omega_l=100.0 / line.tau)
    assert stiff.min_steps_per_delay == 50  # ω_l h <= 2


def test_rig_file_messages_name_the_file_once_and_show_no_internals(tmp_path, capsys):
    """"rig.toml: rig.toml: is not valid TOML"; "throttle.type: ... got 'required'"."""
    import re

    from compressor_control import _checks, cli

    broken = tmp_path / "broken.toml"
    broken.write_text(EXAMPLE.read_text() + "\n[[[bad")
    assert cli.main(["check", str(broken)]) == 2
    assert capsys.readouterr().err.count(str(broken)) == 1
    untyped = short_rig_file(tmp_path, **{'type = "iec"': ""})
    assert cli.main(["check", str(untyped)]) == 2
    err = capsys.readouterr().err
    assert "throttle.type: missing (one of ['iec', 'square_root'])" in err
    assert "required" not in err
    assert _checks.shown(np.float64(1.5)) == "1.5" and not re.search("np\\.", _checks.shown(
        [1.0]))


STATE_SPACE_CONTROLLER = """
[bleed_valve]
type = "iec"
kv = 300.0
x_t = 0.7
temperature = 302.6

[actuators.bleed_opening]
time_constant = 0.02

[controller]
type = "state_space"
actuator = "bleed_opening"
inputs = ["p_2"]
A = [[-1.0]]
B = {B}
C = [[1e-4]]
D = [[1e-4]]
setpoint = {{ p_2 = 1.5e5 }}
bias = 0.1
"""


def test_a_state_space_controller_whose_b_does_not_fit_a_is_named(tmp_path):
    """It gave python-control's ControlDimension traceback."""
    from compressor_control.config import load_config

    good = short_rig_file(tmp_path)
    good.write_text(good.read_text().replace(
        "[run]", STATE_SPACE_CONTROLLER.format(B="[[1.0]]") + "\n[run]"))
    _, run = load_config(good)
    assert run.options["controller"].system.B.shape == (1, 1)
    bad = short_rig_file(tmp_path)
    bad.write_text(bad.read_text().replace(
        "[run]", STATE_SPACE_CONTROLLER.format(B="[[1.0, 2.0]]") + "\n[run]"))
    with pytest.raises(ConfigError, match=r"^controller\.B: must have shape \(1, 1\) for 1 "
                                          r"states and 1 measurements \['p_2'\], got \(1, 2\)"):
        load_config(bad)


def test_a_shutoff_pressure_for_a_speed_the_map_lacks_is_refused():
    from compressor_control import CompressorMap

    points = [[13783.0, m, 4.5e4 - 2e3 * m * m] for m in (3.0, 3.5, 4.0, 4.5)]
    with pytest.raises(ParameterError, match="^shutoff_pressure: no speed line at 12345"):
        CompressorMap.from_points(points, shutoff_pressure={13783.0: 3e4, 12345.0: 3e4})
