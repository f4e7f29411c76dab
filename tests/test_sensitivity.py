"""Sensitivities: central differences converge under step halving; the
line's mode is set by the line; Sobol indices through SALib; bad input refused by name."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from compressor_control import ParameterError
from compressor_control.calibration.sensitivity import (
    feature_values,
    sensitivity,
    sobol_indices,
)
from compressor_control.rigs import van_helvoirt_2007

RIG = van_helvoirt_2007()
POINT = dict(speed=15723.0, throttle_opening=0.25)
PARAMETERS = ("duct_length", "plenum_volume", "pipeline.length", "pipeline.omega_l")


def test_sensitivities_converge_under_step_halving_and_the_line_sets_its_mode():
    features = ("surge_frequency", "transient_frequency", "transient_damping")
    coarse = sensitivity(RIG, parameters=PARAMETERS, features=features, step=0.02, **POINT)
    fine = sensitivity(RIG, parameters=PARAMETERS, features=features, step=0.01, **POINT)
    # Central differences: the truncation error falls fourfold per halving; the steps 2 % and
    # 1 % differ by at most 2e-4 of each feature's largest sensitivity (measured): bound 2e-3.
    scale = np.max(np.abs(fine.values), axis=0)
    assert np.all(np.abs(coarse.values - fine.values) < 2e-3 * scale)
    row = dict(zip(PARAMETERS, fine.values, strict=True))
    # The line's first mode (4.95 Hz) is the line's: its length moves it most, the duct and
    # the plenum little; the surge frequency is the plenum's and the duct's.
    assert row["pipeline.length"][1] < -0.5
    assert abs(row["duct_length"][1]) < 0.2 and abs(row["plenum_volume"][1]) < 0.1
    assert row["plenum_volume"][0] < -0.4
    assert fine.nominal["transient_frequency"] == pytest.approx(4.95, abs=0.01)
    assert "| pipeline.length |" in fine.table()
    ax = fine.plot()
    assert ax.get_title() == "Normalised sensitivities"
    plt.close(ax.figure)


def test_sobol_indices_through_salib():
    pytest.importorskip("SALib")
    bounds = {"pipeline.length": (14.0, 17.0), "plenum_volume": (7.0, 8.2)}
    found = sobol_indices(RIG, bounds=bounds, features=["transient_frequency"], samples=16,
                          **POINT)["transient_frequency"]
    # The line's length, not the plenum, sets the line's mode: the local sensitivities are
    # -0.60 and -0.05, so it carries nearly all the variance.
    assert found["ST"]["pipeline.length"] > 0.8
    assert found["ST"]["plenum_volume"] < 0.1


def test_bad_sensitivity_input_is_refused_by_name():
    with pytest.raises(ParameterError, match="^features: unknown"):
        feature_values(RIG, features=["surge_period"], **POINT)
    with pytest.raises(ParameterError, match="^features: transient features need a rig"):
        feature_values(van_helvoirt_2007(pipeline=False), features=["transient_frequency"],
                       **POINT)
    with pytest.raises(ParameterError, match="^parameters: 'volume'"):
        sensitivity(RIG, parameters=["volume"], features=["transient_frequency"], **POINT)
    with pytest.raises(ParameterError, match="^step:"):
        sensitivity(RIG, parameters=PARAMETERS, features=["transient_frequency"], step=0.0,
                    **POINT)
