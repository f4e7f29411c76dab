import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from compressor_control.cli import main
from compressor_control.config import ConfigError, load_config
from compressor_control.rigs import van_helvoirt_2007

EXAMPLE = Path(__file__).parent.parent / "examples" / "van_helvoirt_2007.toml"


def test_example_rig_file_reproduces_the_preset():
    system, run = load_config(EXAMPLE)
    preset = van_helvoirt_2007(pipeline=True)
    ours, theirs = system.equilibrium(15723.0, 0.4), preset.equilibrium(15723.0, 0.4)
    # Map points are written with 6-9 significant digits: 1e-7 relative.
    assert ours.m_dot == pytest.approx(theirs.m_dot, rel=1e-7)
    assert ours.p_c == pytest.approx(theirs.p_c, rel=1e-9)
    assert system.pipeline.tau == pytest.approx(preset.pipeline.tau, rel=1e-12)
    assert run.throttle_opening(np.array([0.0, 1.0, 5.0])) == pytest.approx([0.6, 0.425, 0.25])


def test_simulate_command_writes_csv_and_npz(tmp_path, capsys):
    config = tmp_path / "rig.toml"
    config.write_text(EXAMPLE.read_text().replace("t_final = 60.0", "t_final = 8.0"))
    assert main(["simulate", str(config), "--out", str(tmp_path / "out")]) == 0
    data = np.loadtxt(tmp_path / "out" / "rig.csv", delimiter=",", skiprows=1)
    npz = np.load(tmp_path / "out" / "rig.npz")
    assert data.shape == (8 * 256 + 1, 7)
    np.testing.assert_allclose(data[:, 0], npz["time"], rtol=1e-12)
    np.testing.assert_allclose(data[:, 2], npz["outputs"][1], rtol=1e-11)
    assert list(npz["output_labels"]) == ["m_c", "p_c", "p_2", "m_t", "m_p", "omega_l"]
    # Units in brackets: what a reader of the CSV needs, and the NPZ says the same.
    header = (tmp_path / "out" / "rig.csv").read_text().splitlines()[0]
    assert header == ("time [s],m_c [kg/s],p_c [Pa],p_2 [Pa],m_t [kg/s],m_p [kg/s],"
                      "omega_l [rad/s]")
    assert list(npz["output_units"]) == ["kg/s", "Pa", "Pa", "kg/s", "kg/s", "rad/s"]
    assert set(npz["state_units"]) == {"kg/s", "Pa"}
    assert list(npz["input_units"]) == ["rev/min", "1"]
    assert "surge frequency" in capsys.readouterr().out


def test_failed_run_leaves_no_file(tmp_path, capsys):
    config = tmp_path / "rig.toml"
    text = EXAMPLE.read_text().replace("volume = 7.62", "volume = 1e-9")
    config.write_text(text.replace("max_step = 2e-3", "max_step = 5e-3"))
    status = main(["simulate", str(config), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert status == 1
    assert err.startswith("compressor-control: error:") and "\n" not in err
    out = tmp_path / "out"
    assert not out.exists() or not any(out.iterdir())  # not even a temporary file


@pytest.mark.parametrize(("old", "new", "key"), [
    ("length = 10.6", "length = -1.0", "duct.length"),
    ("kv = 1500.0", 'kv = "big"', "throttle.kv"),
    ('type = "iec"', 'type = "gate"', "throttle.type"),
    ("[duct]", "[ductwork]", "ductwork"),
    ("kappa = 1.25", "kappa = 1.25\nkapa = 1.0", "line.kapa"),
    ("omega_l_tau = 2.0", 'omega_l_tau = "two"', "line.omega_l_tau"),
    ("speed = 15723.0", "speed = 30000.0", "run.speed"),
    ("opening = [0.6, 0.25]", "opening = [0.6, 1.25]", "run.throttle_opening"),
    ("degree = 3", "degree = 1", "compressor.degree"),
    ("points = [", "points = [[1.0, 2.0],", "compressor.points"),
    ("pressure_dependent = false", "pressure_dependent = 1", "run.pressure_dependent"),
    ("resistance_per_length = 0.674", "resistance = 5.0\nresistance_per_length = 0.674",
     "line.resistance"),
])
def test_every_config_error_names_its_key(tmp_path, old, new, key):
    assert old in EXAMPLE.read_text()
    config = tmp_path / "rig.toml"
    config.write_text(EXAMPLE.read_text().replace(old, new, 1))
    with pytest.raises(ConfigError, match=f"^{re.escape(key)}:"):
        load_config(config)


def test_missing_section_and_bad_toml(tmp_path):
    config = tmp_path / "rig.toml"
    config.write_text("[run]\nt_final = 1.0\n")
    with pytest.raises(ConfigError, match="^ambient: missing section"):
        load_config(config)
    config.write_text("[run\n")
    with pytest.raises(ConfigError, match="is not valid TOML"):
        load_config(config)


def test_missing_file_is_a_one_line_error(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "none.toml"), "--out", str(tmp_path)]) == 1
    assert "none.toml" in capsys.readouterr().err


def test_help_and_usage_errors(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "paper" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        main(["paper"])  # --out is required
    assert exc.value.code == 2


@pytest.mark.slow
def test_paper_command_writes_the_report_and_figures(tmp_path):
    assert main(["paper", "--out", str(tmp_path), "--record", "30"]) == 0
    for name in ("REPORT.md", "surge_15723.png", "surge_19512.png", "limit_cycles.png",
                 "surge_line.png", "bode.png", "line_transient.png"):
        assert (tmp_path / name).stat().st_size > 1000
    report = (tmp_path / "REPORT.md").read_text()
    assert "44.16 ms" in report and "surge frequency" in report
    # The line alone: the friction lead-lags ring as the MOC line with the same friction
    # (measured 5.657 and 5.657 Hz, decrements 0.089 and 0.088: the 1 % and 10 %).
    rows = {line.split("|")[1].strip(): [float(v) for v in line.split("|")[2:5]]
            for line in report.splitlines() if line.startswith(("| Vardy", "| MOC"))}
    lead_lags, moc = rows["Vardy–Brown lead-lags"], rows["MOC, Vardy–Brown friction"]
    assert lead_lags[0] == pytest.approx(moc[0], rel=0.01)
    assert lead_lags[1:] == pytest.approx(moc[1:], rel=0.10)
    # A free spool: the rotor slows in reverse flow with k_r = 6, speeds up with k_r = 1.
    rotor = {line.split("|")[1].strip(): float(line.split("|")[4])
             for line in report.split("## Rotor-speed variation")[1].splitlines()
             if line.startswith(("| 1 |", "| 6 |"))}
    assert rotor["1"] > 0.0 > rotor["6"]
    assert not list(tmp_path.glob(".*"))  # no temporary files left
    shutil.rmtree(tmp_path)


def test_paper_rejects_a_short_record(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path), "--record", "5"]) == 1
    assert "--record" in capsys.readouterr().err
