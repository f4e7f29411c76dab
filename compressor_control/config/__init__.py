"""TOML rig files for ``compressor-control simulate`` and ``check``.

A rig file describes everything the Python API builds: the map, throttle, duct, plenum, line,
bleed and close-coupled valves, valve actuators, a feedback controller (P, PI, lead-lag, an
anti-surge PI on a surge control line, or any state-space K) and the run. The sections and
keys, with their types, units and defaults, are the :data:`~.schema.SCHEMA` (the docs page
"Rig files" is generated from it); :func:`load_config` reads a file, :func:`save_rig` writes
one that loads back to the same objects. ``examples/van_helvoirt_2007.toml`` (open loop) and
``examples/anti_surge.toml`` (closed loop) are complete files.

Every error names the key as written (``controller.kp``) and the value given.
"""

from ..errors import ConfigError
from .load import RunSettings, load_config, read_config
from .save import same_rig, save_rig
from .schema import SCHEMA

__all__ = [
           "SCHEMA",
           "ConfigError",
           "RunSettings",
           "load_config",
           "read_config",
           "same_rig",
           "save_rig",
]
