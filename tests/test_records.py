"""Records on disk: CSV with units converted to SI, the project's NPZ,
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


def test_a_record_read_back_writes_again_unchanged(tmp_path, response):
    """write_record(read_record(csv)) raised AttributeError (a response without states)."""
    first = write_record(response, tmp_path / "a" / "run")
    again = write_record(read_record(first[0]), tmp_path / "b" / "run")
    for path in again:
        back = read_record(path)
        assert list(back.output_labels) == list(response.output_labels)
        np.testing.assert_array_equal(back.time, response.time)
        np.testing.assert_array_equal(back.outputs, response.outputs)
    assert again[0].read_bytes() == first[0].read_bytes()


def test_npz_units_are_converted_like_the_csvs(tmp_path):
    """An NPZ whose output_units said bar was read as Pa (a calibration then converged to a
    duct 30 % long); an unknown unit was accepted."""
    path = tmp_path / "bar.npz"
    np.savez(path, time=[0.0, 1.0], outputs=[[1.5, 1.6], [3600.0, 7200.0]],
             output_labels=["p_c", "m_c"], output_units=["bar", "kg/h"])
    record = read_record(path)
    np.testing.assert_allclose(record.outputs, [[1.5e5, 1.6e5], [1.0, 2.0]], rtol=1e-15)
    assert record.params["units"] == {"p_c": "Pa", "m_c": "kg/s"}
    np.savez(path, time=[0.0, 1.0], outputs=[[1.0, 2.0]], output_labels=["p_c"],
             output_units=["furlong"])
    with pytest.raises(ParameterError, match=r"p_c: unknown unit \[furlong\]"):
        read_record(path)
    np.savez(path, time=[0.0, 1.0], outputs=[[1.0, 2.0]], output_labels=["p_c"],
             output_units=["kg/s"])
    with pytest.raises(ParameterError, match=r"p_c: is in \[kg/s\]"):
        read_record(path)


SPREADSHEET = {  # the same record as spreadsheets export it
    "utf-8-bom": ("\ufefftime [s],p_c [bar],Q [m³/h]\n0,1.5,20\n0.5,1.25,21\n", "utf-8"),
    "utf-16": ("time [s],p_c [bar],Q [m³/h]\n0,1.5,20\n0.5,1.25,21\n", "utf-16"),
    "latin-1": ("time [s],p_c [bar],Q [m³/h]\n0,1.5,20\n0.5,1.25,21\n", "latin-1"),
    "semicolon": ("time [s];p_c [bar];Q [m³/h]\n0;1,5;20\n0,5;1,25;21\n", "utf-8"),
    "tab": ("time [s]\tp_c [bar]\tQ [m³/h]\n0\t1,5\t20\n0,5\t1,25\t21\n", "utf-8"),
    "semicolon-dot": ("time [s];p_c [bar];Q [m³/h]\n0;1.5;20\n0.5;1.25;21\n", "utf-8"),
}


@pytest.mark.parametrize("dialect", SPREADSHEET)
def test_spreadsheet_dialects_read_as_the_same_record(tmp_path, dialect):
    """A BOM gave "no time column"; semicolons "unknown unit [s];p_c [Pa]..."; latin-1 and
    UTF-16 tracebacks."""
    text, encoding = SPREADSHEET[dialect]
    path = tmp_path / "excel.csv"
    path.write_bytes(text.encode(encoding))
    record = read_record(path)
    np.testing.assert_array_equal(record.time, [0.0, 0.5])
    np.testing.assert_array_equal(record.outputs[0], [1.5e5, 1.25e5])
    np.testing.assert_allclose(record.outputs[1], [20 / 3600, 21 / 3600], rtol=1e-15)
    assert record.params["units"] == {"p_c": "Pa", "Q": "m³/s"}


@pytest.mark.parametrize("content, name", [
    (b"", "not a readable NPZ"),
    (b"PK\x03\x04truncated", "not a readable NPZ"),
])
def test_broken_npz_files_are_refused_by_name(tmp_path, content, name):
    path = tmp_path / "broken.npz"
    path.write_bytes(content)
    with pytest.raises(ParameterError, match=f"broken.npz: is {name}"):
        read_record(path)


def test_a_pickled_npz_is_not_loaded(tmp_path):
    path = tmp_path / "pickled.npz"
    np.savez(path, time=[0.0, 1.0], outputs=[[1.0, 2.0]],
             output_labels=np.array([{"p_c": 1}], dtype=object))
    with pytest.raises(ParameterError, match="pickled.npz: holds pickled objects"):
        read_record(path)


def test_an_npz_whose_labels_do_not_match_its_rows_is_refused(tmp_path):
    path = tmp_path / "ragged.npz"
    np.savez(path, time=[0.0, 1.0], outputs=[[1.0, 2.0]], output_labels=["p_c", "m_c"])
    with pytest.raises(ParameterError, match="has 2 output labels, 2 units and 1 output rows"):
        read_record(path)
