"""Calibration to a record: hidden parameters recovered from a noisy
synthetic p_c record; the periodic features it compares; parameters by dotted name; bad
input refused by name, a fit that cannot converge saying so."""

import math
from concurrent.futures import ThreadPoolExecutor

import control as ct
import matplotlib.pyplot as plt
import numpy as np
import pytest

from compressor_control import ParameterError
from compressor_control.analysis.periodic import periodic_features
from compressor_control.calibration import calibrate, get_parameter, with_parameters
from compressor_control.calibration.calibrate import into_surge
from compressor_control.rigs import van_helvoirt_2007

SPEED = 15723.0
BASE = van_helvoirt_2007()
HIDDEN = {"duct_length": 1.1 * BASE.duct_length, "plenum_volume": 0.92 * BASE.plenum_volume,
          "pipeline.length": 1.07 * BASE.pipeline.length, "throttle_opening": 0.26}
START = {"duct_length": BASE.duct_length, "plenum_volume": BASE.plenum_volume,
         "pipeline.length": BASE.pipeline.length, "throttle_opening": 0.25}


def measured(values, *, seed, t_record=30.0, noise=0.01):
    """A 'measured' p_c record: the rig with ``values`` in surge, 256 Hz, after 20 s, with
    white measurement noise of ``noise`` times its peak-to-peak (seeded)."""
    system, opening = with_parameters(BASE, values)
    res = system.simulate(20.0 + t_record, SPEED, into_surge(opening), output_rate=256.0)
    keep = res.time >= 20.0
    p_c = np.asarray(res.outputs)[1][keep]
    p_c = p_c + noise * np.ptp(p_c) * np.random.default_rng(seed).standard_normal(p_c.size)
    return ct.TimeResponseData(res.time[keep], p_c[None, :], output_labels=["p_c"],
                               issiso=False)


@pytest.fixture(scope="module")
def fit():
    bounds = {name: (0.7 * v, 1.3 * v) for name, v in START.items()}  # ±30 %
    with ThreadPoolExecutor(2) as executor:
        return calibrate(BASE, measured(HIDDEN, seed=7), speed=SPEED, throttle_opening=0.25,
                         parameters=bounds, executor=executor)


def test_calibration_recovers_hidden_parameters_within_their_errors(fit):
    # The acceptance: from ±30 % bounds, L_c, V_2 and L_p within 3 %, the opening
    # within 2 %, every error within 3 standard errors, in under 90 s. Measured: 0.08 %,
    # 0.06 %, 0.18 %, 0.04 %; errors/stderr 1.0, 1.4, 1.9, 1.8; 55 model runs in 5 s.
    assert fit.converged and not fit.at_bounds
    for name, truth in HIDDEN.items():
        tolerance = 0.02 if name == "throttle_opening" else 0.03
        assert fit.values[name] == pytest.approx(truth, rel=tolerance), name
        assert abs(fit.values[name] - truth) < 3 * fit.stderr[name], name
    assert fit.system.duct_length == fit.values["duct_length"]
    assert fit.system.pipeline.length == fit.values["pipeline.length"]
    assert fit.throttle_opening == fit.values["throttle_opening"]
    # Identifiability from p_c alone: L_c and V_2 correlate (their product sets ω_H) but stay
    # separable; the correlation matrix is symmetric with a unit diagonal.
    np.testing.assert_allclose(np.diag(fit.correlation), 1.0, rtol=1e-12)
    np.testing.assert_allclose(fit.correlation, fit.correlation.T, atol=1e-12)
    assert -0.95 < fit.correlation[0, 1] < -0.5


def test_calibration_report_and_figure(fit):
    report = fit.report()
    assert report.startswith("# Calibration\n\nConverged")
    for name in HIDDEN:
        assert f"| {name} |" in report
    # |r| 0.83 < 0.9: no pair named; a strong one is explained by its marginal errors (the
    # trial's report said "not separable" at 1.00 with both recovered to 0.07 %).
    assert "No pair of parameters correlates strongly" in report
    fig = fit.plot()
    assert [ax.get_ylabel() for ax in fig.axes[:1]] == ["p_c (kPa)"]
    plt.close(fig)


def test_periodic_features_of_a_known_waveform():
    # 3 + cos(φ + 0.4) + 0.3 cos(3φ + 1.3), φ = 2π f (t + start), started anywhere: the
    # frequency to 1e-8 (measured 7e-9: the bounded search on a quadratic minimum), the
    # turned harmonics independent of the start (to 1e-6).
    f = 0.617
    t = np.arange(0.0, 30.0, 1 / 256)
    found = []
    for start in (0.0, 0.37, 1.1):
        phase = 2 * np.pi * f * (t + start)
        y = 3.0 + np.cos(phase + 0.4) + 0.3 * np.cos(3 * phase + 1.3)
        res = ct.TimeResponseData(t, y[None, :], output_labels=["y"], issiso=False)
        found.append(periodic_features(res, "y", harmonics=4))
    for features in found:
        assert features.frequency == pytest.approx(f, rel=1e-8)
        assert features.mean == pytest.approx(3.0, rel=1e-8)
        np.testing.assert_allclose(np.abs(features.harmonics), [1, 0, 0.3, 0], atol=1e-6)
        np.testing.assert_allclose(features.harmonics, found[0].harmonics, atol=1e-6)
    # Turned: the third harmonic's phase relative to three times the fundamental's.
    assert np.angle(found[0].harmonics[2]) == pytest.approx(1.3 - 3 * 0.4, abs=1e-6)


def test_parameters_by_dotted_name():
    system, opening = with_parameters(BASE, {"pipeline.length": 16.0, "throttle.kv": 1600.0,
                                             "compressor.shutoff_scale": 0.9})
    assert system.pipeline.length == 16.0 and opening is None
    # As dataclasses.replace: the resistance and the numeric ω_l stay.
    assert system.pipeline.resistance == BASE.pipeline.resistance
    assert system.pipeline.omega_l == BASE.pipeline.omega_l
    for new, old in zip(system.compressor.lines, BASE.compressor.lines, strict=True):
        assert new.shutoff_pressure == pytest.approx(0.9 * old.shutoff_pressure, rel=1e-15)
    assert get_parameter(system, "throttle.kv") == 1600.0
    for bad, match in (("pipeline.lenght", "TransmissionLine has no field 'lenght'"),
                       ("gas", "is not a number"), ("volume", "has no field 'volume'")):
        with pytest.raises(ParameterError, match=f"^parameters: .*{bad}.*{match}"):
            with_parameters(BASE, {bad: 1.0})


def test_bad_calibration_input_is_refused_by_name():
    record = measured(START, seed=1, t_record=8.0)
    ok = {"duct_length": (9.0, 12.0)}

    def run(**changes):
        kwargs = dict(speed=SPEED, throttle_opening=0.25, parameters=ok)
        kwargs.update(changes)
        return calibrate(BASE, kwargs.pop("record", record), **kwargs)

    with pytest.raises(ParameterError, match="^parameters: 'duct_lenght' is not"):
        run(parameters={"duct_lenght": (9.0, 12.0)})
    with pytest.raises(ParameterError, match=r"^parameters: 'duct_length': the start 10.6 "):
        run(parameters={"duct_length": (11.0, 12.0)})
    with pytest.raises(ParameterError, match="^parameters: 'duct_length': bounds"):
        run(parameters={"duct_length": (12.0, 11.0)})
    with pytest.raises(ParameterError, match="^outputs: 'm_c' is not an output"):
        run(outputs=("m_c",))
    with pytest.raises(ParameterError, match="^outputs: name at least one"):
        run(outputs=())
    short = ct.TimeResponseData(record.time[:300], np.atleast_2d(record.outputs)[:, :300],
                                output_labels=["p_c"], issiso=False)  # 1.2 s: < 2 cycles
    with pytest.raises(ParameterError, match="^record: too short for two surge cycles"):
        run(record=short)
    with pytest.raises(ParameterError, match="^t_start:"):
        run(t_start=1e3)


def test_a_fit_out_of_budget_says_it_did_not_converge(capsys):
    record = measured(START, seed=2, t_record=8.0)
    fit = calibrate(BASE, record, speed=SPEED, throttle_opening=0.25,
                    parameters={"duct_length": (9.0, 12.0)}, max_evaluations=1,
                    progress=True)
    assert "2 model runs, cost" in capsys.readouterr().err
    assert not fit.converged
    assert "did not converge" in fit.report()
    assert math.isfinite(fit.values["duct_length"])


def test_calibrate_command_writes_report_figure_and_fitted_rig(tmp_path, capsys):
    from compressor_control.calibration import write_record
    from compressor_control.cli import main
    from compressor_control.config import load_config

    rig_file = "examples/van_helvoirt_2007.toml"
    system, _ = load_config(rig_file)
    hidden, opening = with_parameters(system, {"duct_length": 11.5, "throttle_opening": 0.26})
    res = hidden.simulate(40.0, SPEED, into_surge(opening), output_rate=256.0)
    write_record(res, tmp_path / "record")
    out = tmp_path / "fit"
    status = main(["calibrate", rig_file, str(tmp_path / "record.csv"), "--fit",
                   "duct_length,throttle_opening=0.2:0.3", "--speed", "15723",
                   "--throttle-opening", "0.25", "--t-start", "20", "--out", str(out)])
    assert status == 0
    assert "converged: duct_length = 11.5" in capsys.readouterr().out
    assert (out / "calibration.png").stat().st_size > 1000
    assert "| duct_length |" in (out / "REPORT.md").read_text()
    fitted, run = load_config(out / "fitted.toml")
    # A noise-free record of the same model: recovered to 1e-4 (measured 7e-6).
    assert fitted.duct_length == pytest.approx(11.5, rel=1e-4)
    assert run.throttle_opening == pytest.approx(0.26, rel=1e-4)
    assert main(["calibrate", rig_file, str(tmp_path / "record.csv"), "--fit", "volume",
                 "--speed", "15723", "--throttle-opening", "0.25", "--out", str(out)]) == 1
    assert "parameters: 'volume'" in capsys.readouterr().err


def test_sweep_command_writes_a_table_and_names_bad_keys(tmp_path, capsys):
    from compressor_control.cli import main

    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text('speed = 15723.0\nthrottle_opening = 0.25\nt_final = 30.0\n'
                          't_start = 10.0\n[grid]\n"pipeline.length" = [14.0, 16.0]\n'
                          'duct_length = [10.0, -1.0]\n')
    out = tmp_path / "out"
    assert main(["sweep", "examples/van_helvoirt_2007.toml", str(sweep_file), "--out",
                 str(out)]) == 0
    rows = (out / "sweep.csv").read_text().splitlines()
    assert rows[0].startswith("pipeline.length [m],duct_length [m],surge_frequency [Hz]")
    assert len(rows) == 5 and rows[2].endswith('must be > 0, got -1.0"')  # reported in place
    assert "4 cases" in capsys.readouterr().out
    sweep_file.write_text("speed = 15723.0\nthrottle_opening = 0.25\nspeeds = 1\n")
    assert main(["sweep", "examples/van_helvoirt_2007.toml", str(sweep_file), "--out",
                 str(out)]) == 2
    assert f"{sweep_file}: speeds: unknown key" in capsys.readouterr().err


def test_calibration_tolerates_flow_noise():
    # Flow noise: the hidden rig's throttle fluctuates by 1 % (white, held over 1/32 s) as well
    # as the 1 % measurement noise. Measured: errors 0.07 %, 0.06 %, 0.24 %, 0.01 %,
    # errors/stderr 0.9, 1.2, 2.4, 0.5 (60 model runs); the bounds as above.
    system, opening = with_parameters(BASE, HIDDEN)
    t = np.arange(0.0, 50.0 + 1e-9, 1 / 256)
    held = np.repeat(np.random.default_rng(3).standard_normal(t.size // 8 + 1), 8)[:t.size]
    throttle = np.where(t < 2.0, 0.6 + (opening - 0.6) * t / 2.0, opening * (1 + 0.01 * held))
    res = system.simulate(t, SPEED, throttle)
    keep = res.time >= 20.0
    p_c = np.asarray(res.outputs)[1][keep]
    p_c = p_c + 0.01 * np.ptp(p_c) * np.random.default_rng(7).standard_normal(p_c.size)
    record = ct.TimeResponseData(res.time[keep], p_c[None, :], output_labels=["p_c"],
                                 issiso=False)
    fit = calibrate(BASE, record, speed=SPEED, throttle_opening=0.25,
                    parameters={name: (0.7 * v, 1.3 * v) for name, v in START.items()})
    assert fit.converged
    for name, truth in HIDDEN.items():
        assert fit.values[name] == pytest.approx(truth, rel=0.02 if "throttle" in name
                                                 else 0.03), name
        assert abs(fit.values[name] - truth) < 3 * fit.stderr[name], name


def test_a_strong_correlation_is_explained_not_called_inseparable():
    """The report said "not separable" at |corr| 1.00 while both parameters were recovered to
    0.07 %: it names the pair and says what the marginal standard errors mean."""
    from types import SimpleNamespace

    from compressor_control.calibration.report import calibration_report

    names = ("duct_length", "plenum_volume")
    fit = SimpleNamespace(values=dict(zip(names, (10.6, 7.6), strict=True)),
                          start=dict(zip(names, (10.0, 7.0), strict=True)),
                          stderr=dict(zip(names, (0.007, 0.005), strict=True)),
                          bounds={n: (1.0, 20.0) for n in names},
                          correlation=np.array([[1.0, -0.998], [-0.998, 1.0]]), outputs=[],
                          converged=True, message="ok", evaluations=10,
                          throttle_opening=0.25, at_bounds=[])
    report = calibration_report(fit)
    assert "Strongly correlated (|correlation| > 0.9): duct_length and plenum_volume (-1.00)" \
        in report
    assert "marginal" in report and "not separable" not in report
