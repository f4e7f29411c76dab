"""Records on disk (issue #10, first part): CSV with units converted to SI, the project's NPZ,
both written as one set; every bad file refused by name, never a silently wrong record."""

import numpy as np
import pytest

from compressor_control import ParameterError, piecewise_linear
from compressor_control.calibration import read_record, write_record
from compressor_control.rigs import van_helvoirt_2007


@pytest.fixture(scope="module")
def response():
    rig = van_helvoirt_2007(pipeline=True)
    return rig.simulate(5.0, 15723.0, piecewise_linear([0.0, 2.0], [0.6, 0.25]))


def test_a_written_record_reads_back(tmp_path, response):
    files = write_record(response, tmp_path / "run")
    assert [f.name for f in files] == ["run.csv", "run.npz"]
    for path in files:
        back = read_record(path)
        assert list(back.output_labels) == list(response.output_labels)
        # %.17g in the CSV and binary in the NPZ: exact.
        np.testing.assert_array_equal(back.time, response.time)
        np.testing.assert_array_equal(back.outputs, response.outputs)
        assert back.params["units"]["p_c"] == "Pa" and back.params["units"]["m_c"] == "kg/s"
    header = (tmp_path / "run.csv").read_text().splitlines()[0]
    assert header.startswith("time [s],m_c [kg/s],p_c [Pa]")


def test_units_in_the_header_are_converted_to_si(tmp_path):
    path = tmp_path / "rig.csv"
    path.write_text("time [ms],p_c [bar],m_c [kg/h],speed [rpm],valve [%],other\n"
                    "0,1.5,3600,15723,50,7\n"
                    "3.90625,1.51,7200,15723,60,8\n")
    record = read_record(path)
    np.testing.assert_allclose(record.time, [0.0, 3.90625e-3], rtol=1e-15)
    out = dict(zip(record.output_labels, record.outputs, strict=True))
    np.testing.assert_allclose(out["p_c"], [1.5e5, 1.51e5], rtol=1e-15)
    np.testing.assert_allclose(out["m_c"], [1.0, 2.0], rtol=1e-15)
    np.testing.assert_allclose(out["valve"], [0.5, 0.6], rtol=1e-15)
    np.testing.assert_array_equal(out["other"], [7.0, 8.0])  # no unit: as given
    assert record.params["units"] == {"p_c": "Pa", "m_c": "kg/s", "speed": "rev/min",
                                      "valve": "1", "other": "1"}


@pytest.mark.parametrize("text, name", [
    ("p_c\n1\n2\n", "has no time column"),
    ("time,p_c\n0,1\n0,2\n", "time: must increase strictly"),
    ("time,p_c\n0,1\n1,nan\n", "p_c: has a missing or non-finite sample at t = 1 s"),
    ("time,p_c\n0,1\n1,\n", "row 3"),
    ("time,p_c [furlong]\n0,1\n1,2\n", "p_c: unknown unit [furlong]"),
    ("time,p_c [kg/s]\n0,1\n1,2\n", "p_c: is in [kg/s], a unit of kg/s; p_c is in Pa"),
    ("time [bar],p_c\n0,1\n1,2\n", "time: is in [bar]"),
    ("time,p_c,p_c\n0,1,1\n1,2,2\n", "p_c: is a column twice"),
    ("time,p_c\n0,1\n", "needs at least two samples"),
    ("", "is empty"),
])
def test_bad_records_are_refused_by_name(tmp_path, text, name):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ParameterError, match=name.replace("[", r"\[").replace("]", r"\]")):
        read_record(path)
    with pytest.raises(ParameterError, match="a record is a .csv or .npz file"):
        read_record(tmp_path / "bad.txt")
