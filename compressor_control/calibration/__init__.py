"""Fitting the model to measured records (issue #10).

:func:`read_record` reads a CSV (units in the header, converted to SI) or the project's NPZ as
a ``control.TimeResponseData``; :func:`write_record` writes a response as both, as one set.
:func:`calibrate` fits a rig's parameters (by dotted name, :mod:`.parameters`) to a record;
:func:`sweep` runs many cases through any ``concurrent.futures.Executor`` (Dask included).
"""

from .calibrate import Calibration, calibrate
from .parameters import get_parameter, with_parameters
from .records import CONVERSIONS, read_record, write_record
from .sweep import FEATURES, SweepResult, grid, sweep

__all__ = ["CONVERSIONS", "FEATURES", "Calibration", "SweepResult", "calibrate",
           "get_parameter", "grid", "read_record", "sweep", "with_parameters", "write_record"]
