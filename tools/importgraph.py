"""The import graph of the ``solver`` and ``explorer`` packages, read with :mod:`ast`.

Used by ``tests/test_architecture.py`` and by ``tools/relayout.py`` (to report cycles before and
after the re-layout). Every ``import`` statement counts, wherever it stands (module level, inside a
function, under ``if TYPE_CHECKING:``): a function-level import closes a cycle just as well at run
time, and a type-only import still says which module knows about which.

An edge ``a -> b`` means module ``a`` names module ``b`` in an import. ``from pkg import name``
is an edge to ``pkg.name`` when that is a module, otherwise to ``pkg``. The implicit import of a
module's parent packages is not an edge (``tyremodal.solver.fe.mesh`` does not "import" ``solver``).

Modules are named by their folders (``tyremodal.solver.fe.mesh``), whatever name the distribution
imports them under: where ``pyproject.toml`` maps the folders into a namespace with setuptools'
``package-dir`` (``tyremodal.solver`` -> ``solver/``), imports of ``tyremodal.solver.fe.mesh``
are edges to ``tyremodal.solver.fe.mesh`` (:func:`import_prefix`).
"""

from __future__ import annotations

import ast
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

PACKAGES = ("solver", "explorer")


@dataclass(frozen=True)
class ImportEdge:
    """One import of a first-party module: ``source`` imports ``names`` from ``target``."""

    source: str
    target: str
    names: tuple[str, ...]
    line: int


def module_files(root: Path, packages: Iterable[str] = PACKAGES) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file under ``root/<package>``."""
    out: dict[str, Path] = {}
    for pkg in packages:
        base = root / pkg
        for path in sorted(base.rglob("*.py")):
            rel = path.relative_to(root).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def import_prefix(root: Path, packages: Iterable[str] = PACKAGES) -> str:
    """The namespace the package folders import under (``"tyremodal."``), or ``""``.

    Read from ``[tool.setuptools] package-dir`` of ``root/pyproject.toml``: an entry
    ``"<ns>.solver" = "solver"`` puts the folder ``solver`` under ``<ns>.``.
    """
    pyproject = root / "pyproject.toml"
    if not pyproject.is_file():
        return ""
    data = tomllib.loads(pyproject.read_text(encoding="utf-8"))
    mapping = data.get("tool", {}).get("setuptools", {}).get("package-dir", {})
    for name, folder in mapping.items():
        if folder in tuple(packages) and name.endswith("." + folder):
            return name[: -len(folder)]
    return ""


def import_name(package: str, root: Path) -> str:
    """The name ``package`` (a folder, e.g. ``"solver"``) is imported under."""
    return import_prefix(root) + package


def _package_of(module: str, path: Path) -> str:
    """The package that relative imports in ``module`` are resolved against."""
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


def resolve_relative(module: str, path: Path, level: int, target: str | None) -> str:
    """Absolute dotted name of ``from <level dots><target> import ...`` written in ``module``."""
    base = _package_of(module, path).split(".")
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join([*base, *([target] if target else [])])


def import_edges(root: Path, packages: Iterable[str] = PACKAGES) -> list[ImportEdge]:
    """Every import of a first-party module by a first-party module, with its line."""
    packages = tuple(packages)
    files = module_files(root, packages)
    prefix = import_prefix(root, packages)

    def folder_name(name: str) -> str:  # "tyremodal.solver.x" -> "solver.x"
        if prefix and (name + ".").startswith(prefix):
            return name[len(prefix) :]
        return name

    edges: list[ImportEdge] = []
    for module, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    name = folder_name(alias.name)
                    if name.split(".")[0] in packages:
                        edges.append(ImportEdge(module, name, (), node.lineno))
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = resolve_relative(module, path, node.level, node.module)
                else:
                    base = folder_name(node.module or "")
                if base == "":  # from tyremodal import solver
                    for alias in node.names:
                        if alias.name in packages:
                            edges.append(ImportEdge(module, alias.name, (), node.lineno))
                    continue
                if base.split(".")[0] not in packages:
                    continue
                plain = []
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    if sub in files:
                        edges.append(ImportEdge(module, sub, (), node.lineno))
                    else:
                        plain.append(alias.name)
                if plain:
                    edges.append(ImportEdge(module, base, tuple(plain), node.lineno))
    return [e for e in edges if e.target != e.source]


def find_cycle(edges: Iterable[ImportEdge]) -> list[str] | None:
    """One import cycle as ``[a, b, ..., a]``, or None if the graph is acyclic."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        graph.setdefault(e.source, set()).add(e.target)
    white, grey, black = 0, 1, 2
    colour = dict.fromkeys(graph, white)
    for start in sorted(graph):
        if colour[start] != white:
            continue
        stack: list[tuple[str, list[str]]] = [(start, sorted(graph.get(start, ())))]
        colour[start] = grey
        path = [start]
        while stack:
            node, todo = stack[-1]
            if not todo:
                colour[node] = black
                stack.pop()
                path.pop()
                continue
            nxt = todo.pop(0)
            state = colour.get(nxt, white)
            if state == grey:
                return [*path[path.index(nxt) :], nxt]
            if state == white:
                colour[nxt] = grey
                path.append(nxt)
                stack.append((nxt, sorted(graph.get(nxt, ()))))
    return None


def count_cycles(edges: Iterable[ImportEdge]) -> int:
    """Number of strongly connected components with more than one module (Tarjan)."""
    graph: dict[str, list[str]] = {}
    for e in edges:
        graph.setdefault(e.source, []).append(e.target)
        graph.setdefault(e.target, [])
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on: set[str] = set()
    stack: list[str] = []
    found = 0
    counter = 0

    def visit(v: str) -> None:
        nonlocal counter, found
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            size = 0
            while True:
                w = stack.pop()
                on.discard(w)
                size += 1
                if w == v:
                    break
            found += size > 1

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def private_imports(edges: Iterable[ImportEdge]) -> list[ImportEdge]:
    """Imports of a ``_private`` name (or module) from another module."""
    bad = []
    for e in edges:
        last = e.target.rsplit(".", 1)[-1]
        private_module = last.startswith("_") and not last.startswith("__")
        if private_module or any(n.startswith("_") and not n.startswith("__") for n in e.names):
            bad.append(e)
    return bad
