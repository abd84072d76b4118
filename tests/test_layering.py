"""The layers of the project, asserted: ``reduced_model`` (theory) <- ``mujoco_models`` (MuJoCo)
<- ``validation`` (both), no import cycle among the project's modules and no private name
imported across modules. Inside ``validation``, the report sits on top: the computations
(everything but the report, the figures and the CLI) never import the report or the figures, the
report reaches the computations by explicit imports (no importlib strings) and touches MuJoCo
only to write pictures.

Two independent checks:

* at run time, in a fresh interpreter, importing every module of a lower layer never puts a
  higher layer (or, for ``reduced_model``, ``mujoco``) in ``sys.modules``;
* statically, from the source files with :mod:`ast`: the intra-project import graph (relative
  imports resolved; module-level, function-level and ``TYPE_CHECKING`` imports all recorded) has
  no edge from a lower layer to a higher one at any level, no cycle among module-level imports,
  no cycle counting every import, the
  solvers' chain running one way (front door -> methods -> dynamics -> spatial algebra), and no
  module (nor test) importing another module's private ``_name``. Both allow-lists are empty.
"""

from __future__ import annotations

import ast
import functools
import json
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("reduced_model", "mujoco_models", "validation")
#: What each layer must never import (at any level, at run time or in its source).
FORBIDDEN = {
    "reduced_model": ("mujoco", "mujoco_models", "validation"),
    "mujoco_models": ("validation",),
}

#: Import cycles allowed (each the modules of one strongly connected component, every import
#: counted): none. An entry that no longer forms a cycle fails the test.
ALLOWED_CYCLES: set[frozenset] = set()
#: Private names allowed to be imported across modules (``"importer -> name"``): none. A stale
#: entry fails the test.
ALLOWED_PRIVATE_IMPORTS: set[str] = set()


def module_files() -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the project's packages."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


@dataclass(frozen=True)
class Edge:
    source: str
    target: str  # a project module, or the dotted name imported from outside the project
    line: int
    top_level: bool  # executed when the module is imported (not in a function, not TYPE_CHECKING)

    def __str__(self) -> str:
        where = "" if self.top_level else " (in a function or TYPE_CHECKING)"
        return f"{self.source}:{self.line} -> {self.target}{where}"


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.Module):
    """``(node, top_level)`` for every import statement of a module."""

    def walk(nodes, top):
        for node in nodes:
            if isinstance(node, ast.Import | ast.ImportFrom):
                yield node, top
            elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                yield from walk(ast.iter_child_nodes(node), False)
            elif isinstance(node, ast.If) and _is_type_checking(node.test):
                yield from walk(node.body, False)
                yield from walk(node.orelse, top)
            else:  # class bodies, if/try/with at module level run at import time
                yield from walk(ast.iter_child_nodes(node), top)

    yield from walk(tree.body, True)


def _resolve(name: str, modules: dict[str, Path]) -> str:
    """The longest prefix of ``name`` that is a project module (or ``name`` itself if external)."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        if ".".join(parts[:n]) in modules:
            return ".".join(parts[:n])
    return name


def _imported_names(mod: str, path: Path, node) -> list[str]:
    """The dotted names an import statement of module ``mod`` imports, relative ones resolved:
    ``from pkg import a`` imports ``pkg.a`` (a module or a name of ``pkg``)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if node.level:
        base = mod.split(".")
        if path.name != "__init__.py":
            base = base[:-1]
        base = base[: len(base) - (node.level - 1)]
        if not base:
            raise AssertionError(f"{path}:{node.lineno}: relative import beyond the top")
        prefix = ".".join(base + ([node.module] if node.module else []))
    else:
        prefix = node.module
    return [f"{prefix}.{a.name}" for a in node.names]


@functools.cache
def parsed(path: Path) -> ast.Module:
    """The syntax tree of the file ``path`` (parsed once per test process: the tests only read
    it)."""
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


@functools.cache
def import_graph() -> tuple[Edge, ...]:
    """Every import of the packages as an edge, counting imports inside functions (built once
    per test process: the tests only read it)."""
    modules = module_files()
    edges = []
    for mod, path in modules.items():
        tree = parsed(path)
        for node, top in _imports(tree):
            names = _imported_names(mod, path, node)
            if isinstance(node, ast.ImportFrom):
                # `from pkg import name`: an edge to pkg.name if it is a module, else to pkg
                names = [n if n in modules else n.rsplit(".", 1)[0] for n in names]
            for t in names:
                t = _resolve(t, modules)
                if t != mod:
                    edges.append(Edge(mod, t, node.lineno, top))
    return tuple(edges)


def _layer(name: str) -> str:
    return name.split(".")[0]


def test_graph_sees_the_known_imports():
    """The static graph is not vacuous: it resolves relative and absolute imports."""
    edges = {(e.source, e.target) for e in import_graph()}
    assert (
        "reduced_model.solvers.ivp",
        "reduced_model.solvers.compiled",
    ) in edges  # `from .x import`
    assert ("reduced_model.dynamics.rolling", "reduced_model.batch") in edges  # `from .. import`
    assert any(_layer(s) == "validation" and _layer(t) == "mujoco_models" for s, t in edges)


#: The top of ``validation``: what may import the report (and the figures).
REPORT_USERS = ("validation.report", "validation.cli", "validation.cli")
FIGURE_USERS = REPORT_USERS + ("validation.report.figures",)


def _within(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def test_no_computation_knows_the_report():
    """The computations return typed results; only the report, the figures and the CLI import
    the report, and only those import the figures."""
    bad = [
        str(e)
        for e in import_graph()
        if _layer(e.source) == "validation"
        and (
            (_within(e.target, ("validation.report",)) and not _within(e.source, REPORT_USERS))
            or (_within(e.target, ("validation.report.figures",)) and not _within(e.source, FIGURE_USERS))
        )
    ]
    assert not bad, "computations importing the report or its figures:\n" + "\n".join(bad)


#: modules of reduced_model that hold no theory (string handling), which the report may use
NOT_THEORY = ("reduced_model.names",)


def test_the_report_recomputes_nothing():
    """The report's modules import no theory and, of MuJoCo, only the picture writer."""
    bad = [
        str(e)
        for e in import_graph()
        if _within(e.source, ("validation.report",))
        and not _within(e.target, NOT_THEORY)
        and (
            _layer(e.target) in ("reduced_model", "mujoco")
            or (_layer(e.target) == "mujoco_models" and e.target != "mujoco_models.render")
        )
    ]
    assert not bad, "the report reaching past the results:\n" + "\n".join(bad)


def test_the_report_imports_its_sections_explicitly():
    """``build`` imports every section builder (edges the graph sees), never by importlib."""
    edges = {(e.source, e.target) for e in import_graph()}
    sections = [
        m for m in module_files() if _within(m, ("validation.report.sections",))
        and m not in ("validation.report.sections", "validation.report.sections.walking_text")
    ]  # fmt: skip
    assert len(sections) >= 10
    for m in sections:
        assert ("validation.report.build", m) in edges, m
    for m, path in module_files().items():
        if _within(m, ("validation.report",)):
            assert "import_module" not in path.read_text(encoding="utf-8"), m


def test_no_lower_layer_imports_a_higher_one_in_its_source():
    bad = [
        str(e)
        for e in import_graph()
        if _layer(e.source) in FORBIDDEN and _layer(e.target) in FORBIDDEN[_layer(e.source)]
    ]
    assert not bad, "imports against the layering:\n" + "\n".join(bad)


def _graph(edges: list[Edge]) -> dict[str, dict[str, Edge]]:
    graph: dict[str, dict[str, Edge]] = {}
    for e in edges:
        graph.setdefault(e.source, {}).setdefault(e.target, e)
    return graph


def _components(edges: list[Edge]) -> list[set[str]]:
    """The strongly connected components with more than one module (Tarjan's algorithm)."""
    graph = _graph(edges)
    index, low, on_stack, stack, sccs = {}, {}, set(), [], []

    def strongconnect(v):  # Tarjan's algorithm
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, {}):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                sccs.append(comp)

    for v in sorted(graph):
        if v not in index:
            strongconnect(v)
    return sccs


def _cycles(edges: list[Edge]) -> list[list[Edge]]:
    """One cycle (as its edges) per strongly connected component with more than one module."""
    graph = _graph(edges)
    cycles = []
    for comp in _components(edges):
        start = min(comp)
        # breadth-first from start back to start, inside the component
        prev: dict[str, Edge] = {}
        frontier = [start]
        found = None
        while frontier and found is None:
            nxt = []
            for v in frontier:
                for w, e in sorted(graph.get(v, {}).items()):
                    if w not in comp:
                        continue
                    if w == start:
                        found = e
                        break
                    if w not in prev:
                        prev[w] = e
                        nxt.append(w)
                if found is not None:
                    break
            frontier = nxt
        path = [found]
        while path[0].source != start:
            path.insert(0, prev[path[0].source])
        cycles.append(path)
    return cycles


def test_no_import_cycle_among_module_level_imports():
    cycles = _cycles([e for e in import_graph() if e.top_level and _layer(e.target) in PACKAGES])
    msg = "\n\n".join(
        " -> ".join([c[0].source] + [e.target for e in c]) + "\n  " + "\n  ".join(map(str, c))
        for c in cycles
    )
    assert not cycles, "import cycles (module-level imports):\n" + msg


def test_cycle_finder_reports_a_cycle():
    """The cycle check can fail: a made-up three-module cycle is found with its path."""
    edges = [Edge("a", "b", 1, True), Edge("b", "c", 2, True), Edge("c", "a", 3, True)]
    edges.append(Edge("c", "d", 4, True))
    (cycle,) = _cycles(edges)
    assert [e.source for e in cycle] == ["a", "b", "c"] and cycle[-1].target == "a"


def _cycle_report(cycle: list[Edge]) -> str:
    path = " -> ".join([cycle[0].source] + [e.target for e in cycle])
    return path + "\n  " + "\n  ".join(map(str, cycle))


def forbidden_cycles(edges: list[Edge], allowed=frozenset()) -> list[str]:
    """Every cycle of ``edges`` (all of them: module-level, in functions, under
    ``TYPE_CHECKING``) that is not one of ``allowed`` (sets of modules), reported with its path;
    a cycle through a ``reduced_model`` module is never allowed."""
    out = []
    for comp, cycle in zip(_components(edges), _cycles(edges), strict=True):
        if frozenset(comp) in allowed and not any(_layer(m) == "reduced_model" for m in comp):
            continue
        out.append(f"{sorted(comp)}:\n" + _cycle_report(cycle))
    return out


def test_no_import_cycle_counting_function_level_imports():
    """Counting every import, the project's modules import each other one way only."""
    edges = [e for e in import_graph() if _layer(e.target) in PACKAGES]
    bad = forbidden_cycles(edges, ALLOWED_CYCLES)
    assert not bad, "import cycles (imports in functions counted):\n" + "\n\n".join(bad)
    present = {frozenset(c) for c in _components(edges)}
    stale = [sorted(c) for c in ALLOWED_CYCLES if c not in present]
    assert not stale, f"no longer cycles: take them out of ALLOWED_CYCLES: {stale}"


def test_function_level_cycle_fails_unless_allowed():
    """The check can fail: a cycle closed by an import inside a function is reported; an allowed
    one outside ``reduced_model`` is not, and one that grew beyond its allowed modules is."""
    edges = [Edge("validation.a", "validation.b", 1, True)]
    edges.append(Edge("validation.b", "validation.a", 9, False))  # in a function
    assert not _cycles([e for e in edges if e.top_level])
    (report,) = forbidden_cycles(edges)
    assert "validation.b:9 -> validation.a (in a function or TYPE_CHECKING)" in report
    allowed = {frozenset({"validation.a", "validation.b"})}
    assert forbidden_cycles(edges, allowed) == []
    grown = [*edges, Edge("validation.b", "validation.c", 3, True)]
    grown.append(Edge("validation.c", "validation.a", 4, False))
    assert len(forbidden_cycles(grown, allowed)) == 1
    rm = [Edge("reduced_model.a", "reduced_model.b", 1, True)]
    rm.append(Edge("reduced_model.b", "reduced_model.a", 2, False))
    assert len(forbidden_cycles(rm, {frozenset({"reduced_model.a", "reduced_model.b"})})) == 1


#: The modules below the dynamics in the solvers' chain: spatial algebra, batch helpers, bodies,
#: feet, floor, inertia.
BELOW_DYNAMICS = (
    "reduced_model.spatial",
    "reduced_model.batch",
    "reduced_model.body",
    "reduced_model.foot",
    "reduced_model.slope",
    "reduced_model.inertia",
)


def _rung(module: str) -> int | None:
    """The solvers' chain, top to bottom: 0 the front door (``reduced_model.solvers``, its
    ``ivp``), 1 the methods (every other module of ``reduced_model.solvers``), 2 the dynamics
    (``reduced_model.dynamics``), 3 :data:`BELOW_DYNAMICS`; ``None`` off the chain."""
    if module in ("reduced_model.solvers", "reduced_model.solvers.ivp"):
        return 0
    if module.startswith("reduced_model.solvers."):
        return 1
    if module == "reduced_model.dynamics" or module.startswith("reduced_model.dynamics."):
        return 2
    if module in BELOW_DYNAMICS:
        return 3
    return None


def chain_violations(edges: list[Edge]) -> list[str]:
    """The imports that go up the solvers' chain (from a rung to a higher one)."""
    up = []
    for e in edges:
        a, b = _rung(e.source), _rung(e.target)
        if a is not None and b is not None and b < a:
            up.append(str(e))
    return up


def test_the_solvers_chain_runs_one_way():
    """front door -> methods -> dynamics -> spatial / batch, at every level of import."""
    bad = chain_violations(import_graph())
    assert not bad, "imports up the solvers' chain:\n" + "\n".join(bad)


def test_chain_check_can_fail():
    assert [_rung(m) for m in ("reduced_model.solvers", "reduced_model.solvers.ivp")] == [0, 0]
    assert _rung("reduced_model.solvers.compiled") == _rung("reduced_model.solvers._kernels") == 1
    assert _rung("reduced_model.dynamics.rolling") == 2 and _rung("reduced_model.batch") == 3
    assert _rung("reduced_model.hybrid") is None
    edges = [
        Edge("reduced_model.dynamics.rolling", "reduced_model.solvers.tableaus", 7, False),
        Edge("reduced_model.solvers.compiled", "reduced_model.solvers", 8, False),
        Edge("reduced_model.solvers.ivp", "reduced_model.dynamics.state", 9, True),
    ]
    assert chain_violations(edges) == [str(edges[0]), str(edges[1])]


def _is_private(part: str) -> bool:
    return part.startswith("_") and not (part.startswith("__") and part.endswith("__"))


def private_imports(mod: str, path: Path, tree: ast.Module) -> list[str]:
    """``"mod -> name"`` for every private name ``_x`` that module ``mod`` imports from outside
    the namespace defining it: ``pkg._x`` (a private module or name of ``pkg``) may be imported
    within ``pkg`` only, e.g. ``reduced_model.solvers._kernels`` by ``reduced_model.solvers.*``."""
    out = []
    for node, _ in _imports(tree):
        for name in _imported_names(mod, path, node):
            parts = name.split(".")
            if parts[0] not in PACKAGES:
                continue
            for i, part in enumerate(parts):
                if _is_private(part):
                    owner = ".".join(parts[:i])
                    if not (mod == owner or mod.startswith(owner + ".")):
                        out.append(f"{mod} -> {'.'.join(parts[: i + 1])}")
                    break
    return out


def _all_private_imports() -> tuple[list[str], int]:
    found = []
    tests = {
        ".".join(p.relative_to(ROOT).with_suffix("").parts): p
        for p in sorted((ROOT / "tests").rglob("*.py"))
        if "__pycache__" not in p.parts
    }
    scanned = {**module_files(), **tests}
    for mod, path in scanned.items():
        found += private_imports(mod, path, parsed(path))
    return found, len(scanned)


def test_no_private_name_is_imported_across_modules():
    """No module (nor test) imports another module's private name; a planted-error test patches
    a public seam."""
    found, n_scanned = _all_private_imports()
    assert n_scanned > 200, "the check scanned too few modules"  # the finder: the test below
    bad = [f for f in found if "reduced_model" in f or f not in ALLOWED_PRIVATE_IMPORTS]
    assert not bad, "private names imported across modules:\n" + "\n".join(sorted(set(bad)))
    stale = sorted(ALLOWED_PRIVATE_IMPORTS - set(found))
    assert not stale, f"no longer imported: take them out of ALLOWED_PRIVATE_IMPORTS: {stale}"


def test_private_import_finder_can_fail():
    src = Path("reduced_model/solvers/x.py")

    def find(mod, code, path=src):
        return private_imports(mod, path, ast.parse(code))

    assert find("reduced_model.solvers.x", "from ..dynamics.rolling import _w_from_T") == [
        "reduced_model.solvers.x -> reduced_model.dynamics.rolling._w_from_T"
    ]
    assert find("reduced_model.solvers.x", "from ._kernels import load") == []
    assert find("reduced_model.solvers.x", "def f():\n    from .base import _hidden\n") == [
        "reduced_model.solvers.x -> reduced_model.solvers.base._hidden"
    ]
    out = find("validation.y", "from reduced_model.solvers._kernels import load", Path("v/y.py"))
    assert out == ["validation.y -> reduced_model.solvers._kernels"]
    assert find("validation.y", "import reduced_model.batch as B", Path("v/y.py")) == []


_PROBE = """
import importlib, json, sys
forbidden, modules = json.loads(sys.argv[1])
report = {}
for m in modules:
    before = {f for f in forbidden if any(k == f or k.startswith(f + ".") for k in sys.modules)}
    importlib.import_module(m)
    after = {f for f in forbidden if any(k == f or k.startswith(f + ".") for k in sys.modules)}
    if after - before:
        report[m] = sorted(after - before)
print(json.dumps(report))
"""


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_importing_a_layer_never_loads_a_higher_one(package):
    """In a fresh interpreter, import the package and then each of its modules; report which
    module first brought a forbidden package into ``sys.modules``."""
    modules = [m for m in module_files() if _layer(m) == package]
    assert package in modules
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE, json.dumps([list(FORBIDDEN[package]), modules])],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert not report, f"importing {package} loaded a higher layer: {report}"


def _indexed_modules() -> set[str]:
    text = (ROOT / "docs" / "modules.md").read_text(encoding="utf-8")
    return set(re.findall(r"^\| `([A-Za-z_][\w.]*)` \|", text, flags=re.MULTILINE))


def test_the_module_index_lists_every_public_module():
    """docs/modules.md names every public module of the three packages, and none that is gone."""
    public = {m for m in module_files() if not any(p.startswith("_") for p in m.split("."))}
    listed = _indexed_modules()
    assert len(listed) > 50, "the index was not parsed"
    assert not public - listed, f"add to docs/modules.md: {sorted(public - listed)}"
    assert not listed - public, f"gone, take out of docs/modules.md: {sorted(listed - public)}"
