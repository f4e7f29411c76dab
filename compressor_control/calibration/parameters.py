"""Parameters of a rig by dotted name, as calibration, sensitivity and sweeps set them.

A dotted name is a path of fields of the :class:`~compressor_control.CompressionSystem`
(``duct_length``, ``plenum_volume``, ``pipeline.length``, ``pipeline.omega_l``,
``throttle.gain``, ...), set as ``dataclasses.replace`` would: everything else stays as it is
(a line's total resistance and a numeric ω_l included). Two names are not fields:

``throttle_opening``
    The run's constant throttle opening (an input, not a part of the system).
``compressor.shutoff_scale``
    A factor on every speed line's shut-off head Δp_0 (1: as built): the height of the
    characteristic's unstable branch at zero flow, the paper's "valley point".
"""

import dataclasses
import math

from ..config.schema import SCHEMA
from ..errors import ParameterError
from ..model.system import CompressionSystem

__all__ = ["SPECIAL", "get_parameter", "parameter_unit", "with_parameters"]

#: The names that are not fields of the system.
SPECIAL = ("throttle_opening", "compressor.shutoff_scale")


def _path(system, name):
    """The objects along ``name``'s path and its last field; an unknown name names itself."""
    objects, parts = [system], name.split(".")
    for part in parts:
        holder = objects[-1]
        if not dataclasses.is_dataclass(holder) or part not in {
                f.name for f in dataclasses.fields(holder) if f.init}:
            raise ParameterError("parameters", f"{name!r} is not a parameter of the rig: "
                                 f"{type(holder).__name__} has no field {part!r}")
        objects.append(getattr(holder, part))
    if isinstance(objects[-1], bool) or not isinstance(objects[-1], int | float):
        raise ParameterError("parameters", f"{name!r} is not a number (it is "
                             f"{type(objects[-1]).__name__})")
    return objects, parts


def get_parameter(system: CompressionSystem, name: str, throttle_opening=None) -> float:
    """The value of parameter ``name`` of ``system`` (or the run's ``throttle_opening``).

    Parameters
    ----------
    system : CompressionSystem
        The rig.
    name : str
        A dotted name (see the module).
    throttle_opening : float, optional
        The run's opening, for ``name == "throttle_opening"``.
    """
    if name == "throttle_opening":
        if throttle_opening is None:
            raise ParameterError("throttle_opening", "is needed to read it as a parameter")
        return float(throttle_opening)
    if name == "compressor.shutoff_scale":
        return 1.0
    return float(_path(system, name)[0][-1])


def parameter_unit(system: CompressionSystem, name: str) -> str:
    """The SI unit of parameter ``name`` of ``system``, as the rig-file schema gives it for
    the field (``"1"`` for the run's throttle opening and the shut-off scale).

    Parameters
    ----------
    system : CompressionSystem
        The rig.
    name : str
        A dotted name (see the module).

    Raises
    ------
    ParameterError
        If ``name`` is not a parameter, or the schema gives its field no unit.
    """
    if name in SPECIAL:
        return "1"
    objects, parts = _path(system, name)
    holder = type(objects[-2]).__name__
    for section in SCHEMA:
        if holder in section.builds:
            for key in section.keys:
                if key.field == parts[-1] and key.unit:
                    return key.unit
    raise ParameterError("parameters", f"{name!r}: the rig-file schema gives "
                         f"{holder}.{parts[-1]} no unit")


def with_parameters(system: CompressionSystem, values, throttle_opening=None):
    """``system`` with the parameters ``values`` set, and the run's throttle opening.

    Parameters
    ----------
    system : CompressionSystem
        The rig.
    values : mapping of str to float
        Dotted names (see the module) to values.
    throttle_opening : float, optional
        The opening when ``values`` does not set it.

    Returns
    -------
    (CompressionSystem, float or None)
    """
    for name, value in values.items():
        if not isinstance(value, int | float) or not math.isfinite(value):
            raise ParameterError("parameters", f"{name!r}: must be a finite number, got "
                                 f"{value!r}")
        if name == "throttle_opening":
            throttle_opening = float(value)
        elif name == "compressor.shutoff_scale":
            lines = tuple(dataclasses.replace(line, shutoff_pressure=value
                                              * line.shutoff_pressure)
                          for line in system.compressor.lines)
            system = dataclasses.replace(system, compressor=dataclasses.replace(
                system.compressor, lines=lines))
        else:
            objects, parts = _path(system, name)
            new = float(value)
            for holder, part in zip(reversed(objects[:-1]), reversed(parts), strict=True):
                new = dataclasses.replace(holder, **{part: new})
            system = new
    return system, throttle_opening
