"""The package's layers, read from its source: imports go downwards only, in no circle."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parent.parent / "compressor_control"

#: Layer of each module or subpackage (docs/architecture.rst): a module imports only modules of
#: lower layers, of its own subpackage, or (top-level modules) top-level modules of its layer;
#: the two subpackages of layer 4 do not import each other; the app's (5) parts may.
LAYERS = {
    "errors": 0, "_checks": 0, "_atomic": 0, "_figures": 0, "_jit": 0, "_blas": 0,
    "signals": 0,
    "components": 1,
    "simulation": 2,
    "model": 3,
    "surge_control": 4, "analysis": 4,
    "rigs": 5, "study": 5, "config": 5, "cli": 5, "moc": 5, "delays": 5, "calibration": 5,
    "__init__": 5,
}

#: The app layer: its modules and subpackages may import each other (no circles, still).
APP = 5

#: Calls that change global state, refused at the top level of any module.
GLOBAL_SETTERS = {("matplotlib", "use"), ("np", "seterr"), ("numpy", "seterr"),
                  ("warnings", "filterwarnings"), ("warnings", "simplefilter"),
                  ("logging", "basicConfig"), ("np", "set_printoptions")}


def modules():
    """Dotted names (without the package) and paths of every module of the package."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        found[".".join(parts)] = path
    return found


def imports(name, path):
    """The package modules ``name`` imports, anywhere in its source (functions included)."""
    package = name.split(".")[:-1]  # a module's package; a package's own for its __init__
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                if not (node.module or "").startswith("compressor_control"):
                    continue
                base = node.module.split(".")[1:]
            else:
                base = package[:len(package) - (node.level - 1)] + (
                    node.module.split(".") if node.module else [])
            # ``from p import n``: n is a module of p or a name in p (resolve tells).
            found.update(".".join([*base, alias.name]) for alias in node.names)
        elif isinstance(node, ast.Import):
            found.update(".".join(a.name.split(".")[1:]) for a in node.names
                         if a.name.startswith("compressor_control."))
    return found


def resolve(target, known):
    """The module a dotted import target names (a package is its ``__init__``)."""
    if target in known:
        return target
    if f"{target}.__init__" in known:
        return f"{target}.__init__"
    if "." not in target:  # a name of the package itself
        return "__init__"
    return resolve(target.rsplit(".", 1)[0], known)  # ``from .x import name``


def graph():
    known = modules()
    return {name: {resolve(t, known) for t in imports(name, path)} - {None, name}
            for name, path in known.items()}


def layer(name):
    return LAYERS[name.split(".")[0]]


def test_every_module_is_in_a_layer():
    assert {name.split(".")[0] for name in modules()} <= set(LAYERS)


def test_imports_go_down_the_layers():
    wrong = []
    for name, targets in graph().items():
        for target in targets:
            same_package = name.split(".")[0] == target.split(".")[0]
            both_top_level = "." not in name and "." not in target
            app = layer(name) == layer(target) == APP  # the app's parts use each other
            if layer(target) > layer(name) or (layer(target) == layer(name)
                                                and not (same_package or both_top_level
                                                         or app)):
                wrong.append(f"{name} -> {target}")
    assert wrong == []


def test_no_import_circles_function_level_imports_included():
    edges = graph()
    circles = []

    def visit(node, path, on_path, done):
        on_path.add(node)
        for nxt in edges.get(node, ()):
            if nxt in on_path:
                circles.append(" -> ".join([*path[path.index(nxt):], nxt]))
            elif nxt not in done:
                visit(nxt, [*path, nxt], on_path, done)
        on_path.discard(node)
        done.add(node)

    done = set()
    for start in edges:
        if start not in done:
            visit(start, [start], set(), done)
    assert circles == []


@pytest.mark.parametrize("name", sorted(modules()))
def test_modules_stay_small(name):
    lines = modules()[name].read_text(encoding="utf-8").count("\n")
    assert lines <= 600, f"{name} has {lines} lines"


@pytest.mark.parametrize("name", sorted(modules()))
def test_nothing_sets_global_state_at_import(name):
    tree = ast.parse(modules()[name].read_text(encoding="utf-8"))
    for node in tree.body:  # top-level statements only: functions may, when called
        for call in (n for n in ast.walk(node) if isinstance(n, ast.Call)):
            if isinstance(node, ast.FunctionDef | ast.ClassDef | ast.AsyncFunctionDef):
                break
            f = call.func
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                assert (f.value.id, f.attr) not in GLOBAL_SETTERS, \
                    f"{name} calls {f.value.id}.{f.attr} at import"


def test_named_tuples_are_built_by_keyword():
    """Meaning travels by name: a NamedTuple of the package is built with
    keywords (one positional argument at most, a kind, and none unpacked with ``*``), in
    Python and in compiled code."""
    trees = {name: ast.parse(path.read_text(encoding="utf-8"))
             for name, path in modules().items()}
    classes = {node.name for tree in trees.values() for node in ast.walk(tree)
               if isinstance(node, ast.ClassDef)
               and any(getattr(base, "id", None) == "NamedTuple" for base in node.bases)}
    positional = [f"{name}:{call.lineno} {call.func.id}" for name, tree in trees.items()
                  for call in ast.walk(tree) if isinstance(call, ast.Call)
                  and isinstance(call.func, ast.Name) and call.func.id in classes
                  and (len(call.args) > 1
                       or any(isinstance(arg, ast.Starred) for arg in call.args))]
    assert classes and positional == []
