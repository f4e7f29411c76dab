"""How a component is written in a rig file, told by the component itself.

A component class a rig file can hold carries ``rig_form``, a :class:`RigForm`: its kind (the
value of the key that selects it), a line saying what it is, and its keys, each a
:class:`RigKey` naming a constructor argument. The rig-file schema, its loader and saver
and the rig-file docs page read these forms from one registry per choice
(:data:`~compressor_control.components.friction.RIG_FRICTION_LAWS` for a line's friction), so
a new law is its own class, its form and its test.
"""

import dataclasses
from typing import NamedTuple

__all__ = ["RigForm", "RigKey", "default_of", "from_rig_keys", "rig_keys"]


class RigKey(NamedTuple):
    """One key of a component in a rig file.

    Parameters
    ----------
    name : str
        The key; also the constructor's keyword and the attribute it is written back from.
    check : str
        The rig-file check of its value (``"positive"``, ``"nonnegative"``, ...).
    unit : str
        Its unit ("1" for a number without one).
    doc : str
        What it is, for the rig-file docs page.
    required : bool, default False
        Whether the component needs it (else a value not given takes the constructor's
        default, read from the class: one place for it).
    choices : tuple, default ()
        The names a ``"choice"`` key may take.
    """

    name: str
    check: str
    unit: str
    doc: str
    required: bool = False
    choices: tuple = ()


class RigForm(NamedTuple):
    """How a component class is written in a rig file.

    Parameters
    ----------
    kind : str
        The value of the key that selects it (``friction = "zielke"``).
    doc : str
        What it is, in a few words, for the docs page and messages.
    keys : tuple of RigKey
        Its keys.
    """

    kind: str
    doc: str
    keys: tuple


def rig_keys(component) -> dict:
    """The rig-file keys of ``component`` as written back: every key of its form whose value
    is not None (the key that selects its kind is the caller's).

    Parameters
    ----------
    component : object
        An instance of a class with a ``rig_form``.
    """
    return {key.name: getattr(component, key.name) for key in type(component).rig_form.keys
            if getattr(component, key.name) is not None}


def from_rig_keys(kind, values, **given):
    """An instance of the class ``kind`` from the rig-file ``values`` of its keys (a mapping;
    a key not given or None takes the constructor's default), and arguments ``given`` from
    elsewhere in the file (an IEC valve's ``gas``).

    Parameters
    ----------
    kind : type
        A class with a ``rig_form``.
    values : mapping
        Key to value.
    **given
        Further constructor arguments.
    """
    return kind(**{key.name: values[key.name] for key in kind.rig_form.keys
                   if values.get(key.name) is not None}, **given)


def default_of(kind, name):
    """The default of the dataclass ``kind``'s field ``name`` (None where it has none).

    Parameters
    ----------
    kind : type
        A dataclass.
    name : str
        One of its fields.
    """
    found = next(f for f in dataclasses.fields(kind) if f.name == name)
    return None if found.default is dataclasses.MISSING else found.default
