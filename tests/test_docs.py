"""The API reference cannot go stale: every public name is in it, and every public
function, class and method documents its parameters (numpydoc's validation, as python-control's
``docstrings_test.py`` does)."""

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

import compressor_control

DOCS = Path(__file__).parents[1] / "docs"
#: numpydoc checks that must pass: a docstring exists (GL08), every parameter is documented
#: (PR01) and no documented parameter is unknown (PR02).
CHECKS = {"GL08", "PR01", "PR02"}


def public_modules():
    """Every module of the package without an underscore in its path."""
    names = ["compressor_control"]
    for info in pkgutil.walk_packages(compressor_control.__path__, "compressor_control."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return names


def public_objects():
    """(module, name, object) of every name in a public module's ``__all__``."""
    found = []
    for module_name in public_modules():
        module = importlib.import_module(module_name)
        for name in getattr(module, "__all__", ()):
            found.append((module_name, name, getattr(module, name)))
    return found


def documented():
    """The objects the docs pages document with autodoc (directives and :members: lists)."""
    objects, names = [], set()
    text = "\n".join(p.read_text() for p in DOCS.rglob("*.rst") if "_build" not in p.parts)
    directive = (r"^\.\. auto(module|class|function|data|attribute):: (\S+)\n"
                 r"((?:   :.*\n(?: {5,}.*\n)*)*)")  # the directive and its options
    for kind, target, members in re.findall(directive, text, flags=re.M):
        listed = re.search(r":members:(.*(?:\n {5,}.*)*)", members)
        if kind == "module":
            module = importlib.import_module(target)
            for member in re.split(r"[\s,]+", listed.group(1).strip()) if listed else []:
                objects.append(getattr(module, member))
                names.add(f"{target}.{member}")
        else:
            module, _, attr = target.rpartition(".")
            obj = getattr(importlib.import_module(module), attr)
            objects.append(obj)
            names.add(target)
    return objects, names


def test_every_public_name_is_in_the_api_reference():
    objects, names = documented()
    ids = {id(o) for o in objects if not isinstance(o, int | float | str | bool)}
    missing = sorted(f"{module}.{name}" for module, name, obj in public_objects()
                     if id(obj) not in ids and f"{module}.{name}" not in names
                     and not inspect.ismodule(obj))
    assert missing == []


def _targets():
    """Qualified names of every public class and function, its public methods (inherited
    ones too) and everything the docs pages document."""
    seen, out = set(), []
    objects = [obj for _, _, obj in public_objects()] + documented()[0]
    for obj in objects:
        obj = inspect.unwrap(obj) if callable(obj) else obj
        if not (inspect.isclass(obj) or inspect.isfunction(obj)) or id(obj) in seen:
            continue
        seen.add(id(obj))
        if not obj.__module__.startswith("compressor_control") or ".structures" in \
                obj.__module__:  # the kernel's records: fields documented by comments
            continue
        qual = f"{obj.__module__}.{obj.__qualname__}"
        out.append(qual)
        if inspect.isclass(obj):
            for key, value in inspect.getmembers(obj):
                if key.startswith("_") or not inspect.isfunction(inspect.unwrap(value)):
                    continue
                owner = next(c for c in obj.__mro__ if key in vars(c))
                if owner.__module__.startswith("compressor_control"):
                    out.append(f"{owner.__module__}.{owner.__qualname__}.{key}")
    return sorted(set(out))


@pytest.mark.parametrize("name", _targets())
def test_every_public_function_class_and_parameter_is_documented(name):
    from numpydoc.validate import validate

    errors = [f"{code}: {message}" for code, message in validate(name)["errors"]
              if code in CHECKS]
    assert errors == []
