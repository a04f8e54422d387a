"""The layers of testbench/ (docs/design.md, "Layers of testbench/"), read from the imports.

Every module of ``testbench`` belongs to a layer; a module may import from its own layer or
lower ones, never upward, and no modules import each other in a circle. The imports are read
with :mod:`ast`, all of them: at module level, inside functions (lazy imports) and under
``TYPE_CHECKING``. The checker is tried on a small tree with known faults first, so a
checker that finds nothing cannot pass for a clean house.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# bottom first; a package's layer holds every module under it
LAYERS: dict[str, int] = {
    "testbench.config": 1,
    "testbench.scenario": 2,
    "testbench.driver": 3,
    "testbench.sim": 4,
    "testbench.measures": 5,
    "testbench.commonroad": 5,
    "testbench.run": 6,
    "testbench.campaigns": 7,
    "testbench.bench": 7,
    "testbench.fmi": 7,
    "testbench.cli": 8,
    "testbench.planners": 8,  # the old path's re-export, for one release: nothing imports it
}
MAX_PACKAGE_LINES = 2500


def module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer_of(module: str) -> int | None:
    """The layer of ``module``: that of the longest key of :data:`LAYERS` it falls under (0
    for the package's own, empty ``__init__``)."""
    if module == "testbench":
        return 0
    best = None
    for prefix, layer in LAYERS.items():
        if (module == prefix or module.startswith(prefix + ".")) and (
                best is None or len(prefix) > len(best[0])):
            best = (prefix, layer)
    return None if best is None else best[1]


def imported(tree: ast.AST, module: str, is_package: bool, known: set[str]) -> set[str]:
    """The modules of ``known`` that ``module``'s code imports (``from p import name`` counts
    as importing ``p.name`` where that is a module, else ``p``)."""
    found: set[str] = set()
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return {name for name in found if name in known}


def import_graph(root: Path, top: str = "testbench") -> dict[str, set[str]]:
    files = {module_name(root, p): p for p in sorted((root / top).rglob("*.py"))}
    return {
        name: imported(ast.parse(path.read_text(), str(path)), name,
                       path.name == "__init__.py", set(files)) - {name}
        for name, path in files.items()
    }


def violations(root: Path, top: str = "testbench") -> list[str]:
    """Every module without a layer, every upward import and every circle, as sentences."""
    graph = import_graph(root, top)
    found = [f"{m} has no layer" for m in graph if layer_of(m) is None]
    for module, targets in graph.items():
        own = layer_of(module)
        for target in sorted(targets):
            theirs = layer_of(target)
            if own is not None and theirs is not None and theirs > own:
                found.append(f"{module} (layer {own}) imports {target} (layer {theirs})")
    found += [f"circle: {' -> '.join(c)}" for c in circles(graph)]
    return found


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One circle for each strongly connected set of modules larger than one (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_the_checker_finds_an_upward_import_a_lazy_one_and_a_circle(tmp_path):
    _write(tmp_path, {
        "testbench/__init__.py": "",
        "testbench/config/__init__.py": "",
        "testbench/config/controller.py": "def f():\n    from testbench.sim import cosim\n",
        "testbench/scenario/__init__.py": "from testbench.scenario.record import Scenario\n",
        "testbench/scenario/record.py": "from . import road\n",
        "testbench/scenario/road.py": "from testbench.scenario import record\n",
        "testbench/sim/__init__.py": "",
        "testbench/sim/cosim.py": "from testbench.scenario.road import Road\n",
        "testbench/elsewhere.py": "",
    })
    assert violations(tmp_path) == [
        "testbench.elsewhere has no layer",
        "testbench.config.controller (layer 1) imports testbench.sim (layer 4)",
        "testbench.config.controller (layer 1) imports testbench.sim.cosim (layer 4)",
        # road imports the package's face, which imports record, which imports road
        "circle: testbench.scenario -> testbench.scenario.record -> testbench.scenario.road",
    ]


def test_testbench_imports_only_downward_and_has_no_circle():
    assert violations(ROOT) == []


def test_scenario_reaches_its_readers_by_suffix_and_imports_no_reader():
    from testbench.scenario.sources import READERS

    graph = import_graph(ROOT)
    scenario = [m for m in graph if layer_of(m) == LAYERS["testbench.scenario"]]
    assert not any(t.startswith("testbench.commonroad") for m in scenario for t in graph[m])
    for suffix, target in READERS.items():
        module = target.partition(":")[0]
        assert module in graph, (suffix, target)  # each names a module of the tree


@pytest.mark.parametrize("package", sorted(p for p in LAYERS if p.count(".") == 1))
def test_no_sub_package_is_too_long_to_read_in_a_sitting(package):
    folder = ROOT / package.replace(".", "/")
    files = sorted(folder.rglob("*.py")) if folder.is_dir() else [folder.with_suffix(".py")]
    lines = sum(len(p.read_text().splitlines()) for p in files)
    assert 0 < lines <= MAX_PACKAGE_LINES, (package, lines)
