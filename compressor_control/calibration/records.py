"""Records of measured or simulated time series on disk: CSV with units in the header, and the
project's NPZ.

A CSV record has a header row naming each column, optionally with its unit in brackets
(``time [ms],p_c [bar],m_c [kg/h]``); values are converted to SI on reading (no unit: SI).
Spreadsheet exports are read as they come: UTF-8 with or without a byte-order mark, UTF-16,
Latin-1; comma-separated, or semicolon- or tab-separated with a decimal comma. The NPZ holds
the arrays of a ``control.TimeResponseData`` with their labels and units (SI as written here;
others converted like the CSV's), as ``compressor-control simulate`` writes it.
:func:`write_record` writes both, as one set.
"""

import codecs
import zipfile
from pathlib import Path

import control as ct
import numpy as np

from .. import _atomic
from ..errors import ParameterError
from ..signals import UNITS, unit

__all__ = ["CONVERSIONS", "read_record", "write_record"]

#: Units a record may use: factor to the SI unit, and that SI unit.
CONVERSIONS = {
    "s": (1.0, "s"), "ms": (1e-3, "s"), "min": (60.0, "s"), "h": (3600.0, "s"),
    "Pa": (1.0, "Pa"), "hPa": (1e2, "Pa"), "kPa": (1e3, "Pa"), "MPa": (1e6, "Pa"),
    "mbar": (1e2, "Pa"), "bar": (1e5, "Pa"), "psi": (6894.757293168361, "Pa"),
    "atm": (101325.0, "Pa"),
    "kg/s": (1.0, "kg/s"), "g/s": (1e-3, "kg/s"), "kg/h": (1 / 3600.0, "kg/s"),
    "t/h": (1000 / 3600.0, "kg/s"),
    "m³/s": (1.0, "m³/s"), "m3/s": (1.0, "m³/s"), "m³/h": (1 / 3600.0, "m³/s"),
    "m3/h": (1 / 3600.0, "m³/s"),
    "rev/min": (1.0, "rev/min"), "rpm": (1.0, "rev/min"), "rev/s": (60.0, "rev/min"),
    "rad/s": (1.0, "rad/s"), "Hz": (1.0, "Hz"),
    "1": (1.0, "1"), "-": (1.0, "1"), "%": (0.01, "1"),
    "K": (1.0, "K"),
    "N·m": (1.0, "N·m"), "N m": (1.0, "N·m"), "Nm": (1.0, "N·m"), "kN·m": (1e3, "N·m"),
    "kNm": (1e3, "N·m"),
}


def read_record(path) -> ct.TimeResponseData:
    """A record from a CSV file (units in the header) or the project's NPZ, in SI units.

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.csv`` or ``.npz`` file.

    Returns
    -------
    control.TimeResponseData
        Its columns but time as outputs, by name; ``params["units"]`` the SI unit of each and
        ``params["source"]`` the path.

    Raises
    ------
    ParameterError
        Naming the file and the column or row: no time column, times not strictly
        increasing, a missing or non-finite sample, an unknown unit, a unit of the wrong kind
        for a signal the package knows (``p_c [kg/s]``), or an unknown file type.
    FileNotFoundError
        If ``path`` does not exist.
    """
    path = Path(path)
    _atomic.complete_pending(path.parent)  # a killed writer's committed set, finished first
    if path.suffix == ".npz":
        time, outputs, labels, givens = _npz_columns(path)
        factors, units = _converted(path, labels, givens)
        return _record(path, time, outputs * np.array(factors)[:, None], labels, units)
    if path.suffix != ".csv":
        raise ParameterError(str(path), "a record is a .csv or .npz file")
    lines = _text(path).splitlines()
    if not lines or not lines[0].strip():
        raise ParameterError(str(path), "is empty: a header row (time,p_c,...) is expected")
    delimiter = _delimiter(lines[0])
    names, givens = [], []
    for k, field in enumerate(lines[0].split(delimiter)):
        name, given = _name_and_unit(field)
        if not name:
            raise ParameterError(f"{path}: column {k + 1}", "has no name")
        names.append(name)
        givens.append(given)
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise ParameterError(f"{path}: {twice[0]}", "is a column twice")
    if "time" not in names:
        raise ParameterError(str(path), f"has no time column (header: {lines[0]!r})")
    factors, units = _converted(path, names, givens)
    decimal_comma = delimiter != "," and any("," in line for line in lines[1:3])
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(delimiter)
        if len(cells) != len(names):
            raise ParameterError(f"{path}: row {number}", f"has {len(cells)} values for "
                                 f"{len(names)} columns")
        try:
            rows.append([float(c.replace(",", ".") if decimal_comma else c) for c in cells])
        except ValueError:
            raise ParameterError(f"{path}: row {number}", f"holds a value that is not a "
                                 f"number: {line!r}") from None
    if len(rows) < 2:
        raise ParameterError(str(path), "needs at least two samples")
    table = np.array(rows).T * np.array(factors)[:, None]
    k = names.index("time")
    others = [i for i in range(len(names)) if i != k]
    return _record(path, table[k], table[others], [names[i] for i in others],
                   [units[i] for i in others])


def _text(path):
    """A CSV file's text: UTF-8 with or without a byte-order mark (Excel's "CSV UTF-8"),
    UTF-16 with one, else Latin-1 (Excel's "CSV" on Western systems; every byte is a
    character there, and only the header's units are not ASCII)."""
    raw = path.read_bytes()
    if raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        return raw.decode("utf-16")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def _delimiter(header):
    """The header's separator: a comma, else a semicolon or a tab (spreadsheets' exports
    where the comma is the decimal separator)."""
    for delimiter in (",", ";", "\t"):
        if delimiter in header:
            return delimiter
    return ","


def _npz_columns(path):
    """(time, outputs, labels, units as written) of the project's NPZ; time is in s."""
    try:
        with open(path, "rb") as file, np.load(file, allow_pickle=False) as data:
            return _npz_arrays(path, data)  # (np.load leaks a file it opens and cannot read)
    except (zipfile.BadZipFile, EOFError, KeyError) as exc:
        raise ParameterError(str(path), f"is not a readable NPZ file (empty, truncated or "
                             f"not a zip archive: {exc})") from None
    except ValueError as exc:
        if "allow_pickle" in str(exc):
            raise ParameterError(str(path), "holds pickled objects; a record holds only "
                                 "numbers and strings (pickles can run code, so they are "
                                 "not loaded)") from None
        raise ParameterError(str(path), f"is not a readable NPZ file: {exc}") from None


def _npz_arrays(path, data):
    if "time" not in data or "outputs" not in data or "output_labels" not in data:
        raise ParameterError(str(path), "is not a record (needs time, outputs and "
                             "output_labels)")
    time = np.asarray(data["time"], dtype=float)
    outputs = np.atleast_2d(np.asarray(data["outputs"], dtype=float))
    labels = [str(v) for v in np.atleast_1d(data["output_labels"])]
    givens = ([str(v) for v in np.atleast_1d(data["output_units"])]
              if "output_units" in data else [None] * len(labels))
    if len(givens) != len(labels) or outputs.shape[0] != len(labels):
        raise ParameterError(str(path), f"has {len(labels)} output labels, {len(givens)} "
                             f"units and {outputs.shape[0]} output rows")
    return time, outputs, labels, givens


def _converted(path, names, givens):
    """(factors to SI, SI units) of a record's columns: one unit path for CSV and NPZ."""
    pairs = [_convert(path, name, given) for name, given in zip(names, givens, strict=True)]
    return [f for f, _ in pairs], [u for _, u in pairs]


def write_record(response, path, *, csv: bool = True, npz: bool = True) -> list:
    """Write ``response`` as ``<path>.csv`` (outputs, SI units in the header) and
    ``<path>.npz`` (time, outputs, states, inputs, their labels and units, params that are
    numbers), as one set: both appear together or neither does.

    Parameters
    ----------
    response : control.TimeResponseData
        What to write (states and inputs go to the NPZ when it has them).
    path : str or pathlib.Path
        The files' path without suffix (a suffix given is dropped).
    csv, npz : bool, default True
        Which files to write.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    path = Path(path)
    stem = path.with_suffix("") if path.suffix in (".csv", ".npz") else path
    if not (csv or npz):
        raise ParameterError("csv", "write at least one of csv and npz")
    labels = list(response.output_labels)
    outputs = np.atleast_2d(np.asarray(response.outputs))
    written = []
    with _atomic.file_set(stem.parent) as staging:
        if csv:
            header = ",".join(f"{name} [{_si_unit(name)}]" for name in ["time", *labels])
            np.savetxt(staging / f"{stem.name}.csv", np.column_stack([response.time, *outputs]),
                       delimiter=",", comments="", fmt="%.17g", header=header)
            written.append(stem.parent / f"{stem.name}.csv")
        if npz:
            arrays = {"time": response.time, "outputs": outputs, "output_labels": labels,
                      "output_units": [_si_unit(n) for n in labels]}
            # nstates/ninputs first: python-control's .states fails on a response without
            if response.nstates and len(response.state_labels):
                arrays.update(states=np.asarray(response.states),
                              state_labels=list(response.state_labels),
                              state_units=[_si_unit(n) for n in response.state_labels])
            if response.ninputs and len(response.input_labels):
                arrays.update(inputs=np.atleast_2d(np.asarray(response.inputs)),
                              input_labels=list(response.input_labels),
                              input_units=[_si_unit(n) for n in response.input_labels])
            for key, value in (getattr(response, "params", None) or {}).items():
                if isinstance(value, int | float) and not isinstance(value, bool):
                    arrays[key] = value
            np.savez(staging / f"{stem.name}.npz", **arrays)
            written.append(stem.parent / f"{stem.name}.npz")
    return written


def _si_unit(name):
    """The SI unit of a signal the package knows; "1" for others (written as given)."""
    try:
        return unit(name)
    except KeyError:
        return "1"


def _name_and_unit(field):
    field = field.strip()
    if field.endswith("]") and "[" in field:
        name, _, given = field[:-1].partition("[")
        return name.strip(), given.strip()
    return field, None


def _convert(path, name, given):
    """(factor to SI, SI unit) of a column, checked against the signal's own unit."""
    expected = UNITS.get(name) if name != "time" else "s"
    if given is None:
        return 1.0, expected or "1"
    if given not in CONVERSIONS:
        raise ParameterError(f"{path}: {name}", f"unknown unit [{given}]; known: "
                             f"{', '.join(CONVERSIONS)}")
    factor, si = CONVERSIONS[given]
    if expected is not None and si != expected:
        raise ParameterError(f"{path}: {name}", f"is in [{given}], a unit of {si}; {name} "
                             f"is in {expected}")
    return factor, si


def _record(path, time, outputs, labels, units):
    time = np.asarray(time, dtype=float)
    outputs = np.asarray(outputs, dtype=float).reshape(len(labels), -1)
    if time.ndim != 1 or outputs.shape[1] != time.size:
        raise ParameterError(str(path), "time and outputs have different lengths")
    if not np.all(np.isfinite(time)):
        raise ParameterError(f"{path}: time", "holds a missing or non-finite value")
    bad = np.flatnonzero(np.diff(time) <= 0)
    if bad.size:
        raise ParameterError(f"{path}: time", f"must increase strictly; it does not at "
                             f"t = {time[bad[0]]:g} s (sample {bad[0] + 1})")
    for name, row in zip(labels, outputs, strict=True):
        missing = np.flatnonzero(~np.isfinite(row))
        if missing.size:
            raise ParameterError(f"{path}: {name}", f"has a missing or non-finite sample at "
                                 f"t = {time[missing[0]]:g} s")
    return ct.TimeResponseData(time, outputs, output_labels=labels, issiso=False,
                               title=f"record {path.name}",
                               params={"units": dict(zip(labels, units, strict=True)),
                                       "source": str(path)})
