"""Rig-file errors: every bad value of every key is named as written, once, without
internals; check finds what simulate would refuse.

Each test here failed on main before the fix it guards.
"""


import numpy as np
import pytest
from rig_files import EXAMPLE, short_rig_file

from compressor_control import ConfigError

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
