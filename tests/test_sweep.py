"""Sweeps through executors: the thread pool by default, a process pool
and a Dask LocalCluster give the same table as the cases run one by one; failed cases are
reported in place; bad input refused by name."""

import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from compressor_control import ParameterError
from compressor_control.calibration import FEATURES, grid, sweep
from compressor_control.calibration.sweep import _run_case
from compressor_control.rigs import van_helvoirt_2007

RIG = van_helvoirt_2007()
SPEED = 15723.0
CASES = grid({"pipeline.length": [14.0, 15.4], "throttle_opening": [0.24, 0.27]})
KWARGS = dict(speed=SPEED, throttle_opening=0.25, t_final=20.0, t_start=8.0)


def serial():
    return [_run_case(RIG, case, SPEED, 0.25, 20.0, 8.0) for case in CASES]


def test_threads_give_the_serial_table_in_case_order():
    result = sweep(RIG, CASES, **KWARGS)
    # The kernel is deterministic: threads change nothing, bit for bit.
    assert result.rows == serial()
    assert [row["pipeline.length"] for row in result.rows] == [14.0, 14.0, 15.4, 15.4]
    assert result.failed == []
    frequency = result.column("surge_frequency")
    assert np.all((frequency > 0.4) & (frequency < 0.8))
    frame = pytest.importorskip("pandas") and result.to_pandas()
    assert list(frame.columns) == ["pipeline.length", "throttle_opening", *FEATURES, "error"]
    assert frame.attrs["units"] == result.units == {  # the parameters' from the schema
        "pipeline.length": "m", "throttle_opening": "1", "surge_frequency": "Hz",
        "p_c_mean": "Pa", "p_c_peak_to_peak": "Pa", "p_c_first_harmonic": "Pa"}


def test_a_process_pool_gives_the_same_table():
    with ProcessPoolExecutor(2) as pool:
        assert sweep(RIG, CASES, executor=pool, **KWARGS).rows == serial()


def test_a_dask_cluster_gives_the_same_table():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        result = sweep(RIG, CASES, executor=client.get_executor(), **KWARGS)
    assert result.rows == serial()


def test_failed_cases_are_reported_in_place(capsys):
    cases = [{"duct_length": 10.6}, {"duct_length": -1.0}, {"throttle_opening": 0.45}]
    result = sweep(RIG, cases, progress=True, **KWARGS)
    assert [k for k, _, _ in result.failed] == [1, 2]
    assert result.rows[1]["error"].startswith("ParameterError: duct_length:")
    assert "not in surge" in result.rows[2]["error"]  # a stable opening: no surge to measure
    assert result.rows[1]["surge_frequency"] is None
    assert math.isnan(result.column("surge_frequency")[1])
    assert result.rows[0]["error"] is None
    assert "3/3 cases" in capsys.readouterr().err


def test_bad_sweep_input_is_refused_by_name():
    with pytest.raises(ParameterError, match="^parameters: 'duct_lenght'"):
        sweep(RIG, [{"duct_lenght": 1.0}], **KWARGS)
    for bad in ([], {"duct_length": 1.0}, ["duct_length"]):
        with pytest.raises(ParameterError, match="^cases:"):
            sweep(RIG, bad, **KWARGS)
    with pytest.raises(ParameterError, match="^t_start:"):
        sweep(RIG, CASES, speed=SPEED, throttle_opening=0.25, t_final=5.0, t_start=8.0)
    with pytest.raises(ParameterError, match="^axes:"):
        grid({"duct_length": []})
    with pytest.raises(ParameterError, match="^name:"):
        sweep(RIG, CASES[:1], **KWARGS).column("nope")
