"""The package's import structure: the layers of docs/architecture.md import only
downwards, and the scenario layer has no import cycle and no import hidden in a function."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "flexjoint"

#: top to bottom, as drawn in docs/architecture.md; a layer may import those below it
LAYERS = [
    "cli",
    "app",
    "bench",
    "export",
    "sweep",
    "identify",
    "report",
    "scenarios",
    "sim",
    "plot",
    "design",
    "models",
    "_core",
]
#: shared helpers every layer may use
COMMON = {"errors", "_io", "_util", "__init__"}


def _module(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path):
    """``(module imported, line, at module level?)`` for each flexjoint import."""
    tree = ast.parse(path.read_text())
    me = _module(path)
    is_pkg = path.name == "__init__.py"
    top = set(id(n) for n in tree.body)
    guarded = set()
    for n in tree.body:  # `if TYPE_CHECKING:` blocks count as module level
        if isinstance(n, ast.If):
            guarded.update(id(x) for x in ast.walk(n))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = me.split(".")
                base = base[: len(base) - node.level + (1 if is_pkg else 0)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            names = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        for nm in names:
            if nm == "flexjoint" or nm.startswith("flexjoint."):
                out.append((nm, node.lineno, id(node) in top or id(node) in guarded))
    return out


def _modules():
    return {_module(p): p for p in PKG.rglob("*.py")}


def _layer(mod: str) -> str:
    """A module's layer: its sub-package, except each layer's ``cli`` module, which is
    part of the command line (it registers that layer's sub-commands on flexjoint.cli)."""
    parts = mod.split(".")
    if len(parts) > 2 and parts[2] == "cli":
        return "cli"
    return parts[1] if len(parts) > 1 else "__init__"


def _resolve(name: str, known) -> str | None:
    """The module a dotted import name refers to (``a.b.C`` -> ``a.b``)."""
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def test_layers_import_only_downwards():
    mods = _modules()
    bad = []
    for mod, path in mods.items():
        src = _layer(mod)
        if src not in LAYERS:
            continue
        for name, line, _ in _imports(path):
            dst = _layer(name)
            if dst in COMMON or dst not in LAYERS or dst == src:
                continue
            if LAYERS.index(dst) < LAYERS.index(src):
                bad.append(f"{path.relative_to(PKG)}:{line} ({src}) imports {name} ({dst})")
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def _scenario_graph():
    mods = _modules()
    graph: dict[str, set[str]] = {}
    for mod, path in mods.items():
        if not mod.startswith("flexjoint.scenarios") or _layer(mod) == "cli":
            continue
        deps = set()
        for name, _, _ in _imports(path):
            target = _resolve(name, mods)
            if (
                target
                and target.startswith("flexjoint.scenarios")
                and target != mod
                and target != "flexjoint.scenarios"
            ):
                deps.add(target)
        graph[mod] = deps
    return graph


def _cycle(graph):
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m) :] + [m]
            if m not in state:
                c = visit(m)
                if c:
                    return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            c = visit(n)
            if c:
                return c
    return None


def test_scenarios_have_no_import_cycle():
    assert _cycle(_scenario_graph()) is None, " -> ".join(_cycle(_scenario_graph()))


def test_cycle_detector_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_scenarios_import_at_module_level_only():
    mods = _modules()
    hidden = []
    for mod, path in mods.items():
        if not mod.startswith("flexjoint.scenarios") or _layer(mod) == "cli":
            continue  # the command line imports lazily (start-up time)
        for name, line, top in _imports(path):
            if not top and name.startswith("flexjoint.scenarios"):
                hidden.append(f"{path.relative_to(PKG)}:{line} imports {name} in a function")
    assert not hidden, "\n".join(hidden)


@pytest.mark.parametrize("layer", LAYERS[:-1])
def test_every_layer_is_a_package(layer):
    assert (PKG / layer).is_dir() or (PKG / f"{layer}.py").is_file()


def test_tests_mirror_the_package_layout():
    """tests/<path> for every sub-package src/flexjoint/<path>, tests/core for the native
    core (flexjoint._core, cpp/), and no test folder without a package."""
    tests = PKG.parents[1] / "tests"
    packages = {p.parent.relative_to(PKG).as_posix() for p in PKG.rglob("__init__.py")} - {"."}
    folders = {p.parent.relative_to(tests).as_posix() for p in tests.rglob("test_*.py")} - {"."}
    folders |= {f.rpartition("/")[0] for f in folders if "/" in f}
    assert packages <= folders, f"packages without tests: {sorted(packages - folders)}"
    assert folders - packages <= {"core"}, f"test folders of no package: {folders - packages}"


def test_test_module_names_are_unique():
    """pytest imports test modules by their base name (rootdir-relative, no packages):
    two test_cli.py in different folders stop the collection."""
    tests = PKG.parents[1] / "tests"
    seen: dict[str, list[str]] = {}
    for p in tests.rglob("*.py"):
        if p.name != "conftest.py":
            seen.setdefault(p.name, []).append(str(p.relative_to(tests)))
    dupes = {k: v for k, v in seen.items() if len(v) > 1}
    assert not dupes, dupes
