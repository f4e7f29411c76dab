"""Fitting the model to measured records (issue #10): records on disk first.

:func:`read_record` reads a CSV (units in the header, converted to SI) or the project's NPZ as
a ``control.TimeResponseData``; :func:`write_record` writes a response as both, as one set.
"""

from .records import CONVERSIONS, read_record, write_record

__all__ = ["CONVERSIONS", "read_record", "write_record"]
