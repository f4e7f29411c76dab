"""Rig files with controllers computed at their samples: a P law on an
estimate (Kalman or the mass-flow observer), LQG and MPC, each the object the Python API
builds, written back as given, checked by ``compressor-control check``, bad keys named."""

import re
from pathlib import Path

import numpy as np
import pytest

from compressor_control import surge_control as sc
from compressor_control.cli import main
from compressor_control.config import ConfigError, load_config, same_rig, save_rig

ANTI_SURGE = Path(__file__).parents[1] / "examples" / "anti_surge.toml"
RIG = ANTI_SURGE.read_text()[:ANTI_SURGE.read_text().index("[controller]")]
RUN = """
[run]
t_final = 2.0
speed = 15723.0
throttle_opening = { time = [0.0, 3.0], opening = [0.34, 0.30] }
bleed_opening = 0.1
"""
KALMAN = ('estimator = { measurements = ["p_2"], process_noise = { throttle_opening = 1e-6 }, '
          "sensor_noise = { p_2 = 1.0 } }")
CONTROLLERS = {
    "observer": 'type = "proportional"\nmeasurement = "m_c"\ngain = -10.0\nbias = 0.1\n'
                'sample_time = 0.001\nestimator = { type = "mass_flow_observer" }',
    "kalman": 'type = "proportional"\nmeasurement = "m_c"\ngain = -5.0\nbias = 0.1\n'
              f"sample_time = 0.01\n{KALMAN}",
    "lqg": f'type = "lqg"\nsample_time = 0.01\nweights = {{ m_c = 1.0 }}\n{KALMAN}',
    "mpc": f'type = "mpc"\nmeasurement = "p_2"\nsample_time = 0.01\n{KALMAN}\n'
           "mpc = { horizon = 30, bounds = [0.0, 0.6], rate_limit = 2.0, "
           "output_weight = 1e-6 }",
}


def _file(tmp_path, body, name="rig.toml"):
    path = tmp_path / name
    path.write_text(f'{RIG}[controller]\nactuator = "bleed_opening"\n'
                    f"design_throttle = 0.30\n{body}\n{RUN}")
    return path


def _python(kind, rig, op):
    noise = {"process_noise": {"throttle_opening": 1e-6}, "sensor_noise": {"p_2": 1.0}}
    if kind == "observer":
        return sc.ObserverController(sc.mass_flow_observer(rig, op, dt=0.001), {"m_c": -10.0},
                                     actuator="bleed_opening", bias=0.1)
    if kind == "kalman":
        est = sc.kalman_estimator(rig, op, measurements=["p_2"], dt=0.01, **noise)
        return sc.ObserverController(est, {"m_c": -5.0}, actuator="bleed_opening", bias=0.1)
    if kind == "lqg":
        return sc.lqg_controller(rig, op, actuator="bleed_opening", measurements=["p_2"],
                                 dt=0.01, weights={"m_c": 1.0}, **noise)
    return sc.mpc_controller(rig, op, actuator="bleed_opening", measurement="p_2", dt=0.01,
                             horizon=30, bounds=(0.0, 0.6), rate_limit=2.0,
                             weights={"output": 1e-6, "input": 1.0}, **noise)


@pytest.mark.parametrize("kind", list(CONTROLLERS))
def test_a_file_builds_the_controller_the_python_api_builds(tmp_path, kind):
    """Designed at the equilibrium of design_throttle with the run's speed and bleed
    command: the same gains to the bit, the same 2 s closed-loop run to the bit, and a file
    written back that loads to the same."""
    system, run = load_config(_file(tmp_path, CONTROLLERS[kind]))
    design = system.equilibrium(15723.0, 0.30, bleed_opening=0.1)
    read, built = run.options["controller"], _python(kind, system, design)
    assert type(read) is type(built)
    est_read, est_built = read.estimator, built.estimator
    np.testing.assert_array_equal(est_read.gain, est_built.gain)
    if kind != "mpc":
        assert same_rig(read.gain, built.gain)
    a = system.simulate(run.t_final, run.speed, run.throttle_opening, **run.options)
    options = {**run.options, "controller": built}
    b = system.simulate(run.t_final, run.speed, run.throttle_opening, **options)
    np.testing.assert_array_equal(a.outputs, b.outputs)
    again = load_config(save_rig(tmp_path / "again.toml", system, run))
    assert same_rig(again[1], run)


def test_check_says_what_each_computed_controller_is_and_its_loop(tmp_path, capsys):
    expected = {
        "observer": r"closing at 0\.1/s once the command is 0\.002 below the position\): a "
                    r"linear loop analysis holds for smaller excursions only.*\n"
                    r".*P on the mass-flow observer's m_c_hat, gain -10.*circle criterion.*\n"
                    r".*controller loop \(as the law on a measured m_c\) at throttle 0\.34.*"
                    r"stable",
        "lqg": r"state feedback on a Kalman estimate from \['p_2'\]\n.*design point.*stable, "
               r"max \|z\| = 0\.98",
        "mpc": r"MPC of p_2 \(horizon 30, command in \[0\.0, 0\.6\]\).*\n.*not analysed",
    }
    for kind, pattern in expected.items():
        assert main(["check", str(_file(tmp_path, CONTROLLERS[kind], f"{kind}.toml"))]) == 0
        assert re.search(pattern, capsys.readouterr().out), kind


@pytest.mark.parametrize(("old", "new", "key"), [
    ("sample_time = 0.01\n", "", "controller.sample_time"),
    (KALMAN, "", "controller.estimator"),
    ("weights = { m_c = 1.0 }", "weights = { q = 1.0 }", "controller.weights"),
    ("weights = { m_c = 1.0 }", "weights = { m_c = -1.0 }", "controller.weights.m_c"),
    ('measurements = ["p_2"], ', "", "controller.estimator.measurements"),
    ("throttle_opening = 1e-6", "throttle_opening = 0", "controller.estimator.process_noise"
                                                       ".throttle_opening"),
    ("sensor_noise = { p_2 = 1.0 } }", "sensor_noise = { p_2 = 1.0 }, flow_noise = 1.0 }",
     "controller.estimator.flow_noise"),
    ('estimator = { measurements', 'estimator = { type = "mass_flow_observer", measurements',
     "controller.estimator.measurements"),
    ("sample_time = 0.01\n", "sample_time = 0.01\ncomputation_delay = 0.01\n",
     "controller.computation_delay"),
])
def test_bad_lqg_keys_are_named(tmp_path, old, new, key):
    body = CONTROLLERS["lqg"]
    assert old in body
    with pytest.raises(ConfigError, match=f"^{re.escape(key)}:"):
        load_config(_file(tmp_path, body.replace(old, new, 1)))


@pytest.mark.parametrize(("kind", "old", "new", "key"), [
    ("observer", 'measurement = "m_c"', 'measurement = "p_2"', "controller.measurement"),
    ("observer", "gain = -10.0", "gain = -10.0\nsensor_noise = { p_2 = 5.0 }",
     "controller.sensor_noise"),
    ("mpc", "horizon = 30", "horizon = 0", "controller.mpc.horizon"),
    ("mpc", ", output_weight = 1e-6", "", "controller.mpc.output_weight"),
    ("mpc", KALMAN, 'estimator = { type = "mass_flow_observer" }', "controller.estimator.type"),
    ("kalman", "design_throttle = 0.30", "design_throttle = 1.5",
     "controller.design_throttle"),
])
def test_bad_estimator_and_mpc_keys_are_named(tmp_path, kind, old, new, key):
    path = _file(tmp_path, CONTROLLERS[kind])
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError, match=f"^{re.escape(key)}:"):
        load_config(path)
