"""The import structure of ``solver`` and ``explorer``: no cycles, no private names imported
across modules, the physics never importing the GUI, and no module the package does not load.

The graph is read with :mod:`ast` from the source (``tools/importgraph.py``); every import counts,
also inside functions and under ``if TYPE_CHECKING:``.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from importgraph import (  # noqa: E402
    ImportEdge,
    count_cycles,
    find_cycle,
    import_edges,
    import_name,
    module_files,
    private_imports,
)


@pytest.fixture(scope="module")
def edges() -> list[ImportEdge]:
    return import_edges(ROOT)


def test_import_graph_has_no_cycle(edges):
    cycle = find_cycle(edges)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)
    assert count_cycles(edges) == 0


def test_no_private_name_is_imported_across_modules(edges):
    bad = [f"{e.source}:{e.line} imports {e.names or e.target}" for e in private_imports(edges)]
    assert not bad, "private imports:\n" + "\n".join(bad)


def test_solver_never_imports_explorer(edges):
    bad = [e for e in edges if e.source.startswith("solver") and e.target.startswith("explorer")]
    assert not bad, bad


WALK = """
import importlib, json, pkgutil, sys
reached = {}
for name in NAMES:
    pkg = importlib.import_module(name)
    reached[name] = pkg.__file__
    for info in pkgutil.walk_packages(pkg.__path__, prefix=name + "."):
        if not info.name.endswith(".__main__"):  # reached, but running it is the CLI
            reached[info.name] = importlib.import_module(info.name).__file__
print(json.dumps(reached))
"""


def _reached(root: Path) -> dict[str, str]:
    """Dotted name -> file of every module a fresh ``import`` + walk of the packages loads."""
    names = [import_name(pkg, root) for pkg in ("solver", "explorer")]
    code = f"NAMES = {names!r}\n" + WALK
    run = subprocess.run(
        [sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stderr
    prefix = import_name("", root)  # the namespace ("tyremodal.") or ""
    reached = json.loads(run.stdout.strip().splitlines()[-1])
    return {name.removeprefix(prefix): file for name, file in reached.items()}


def test_every_module_is_loaded_by_importing_the_package():
    """No orphan files: importing each package and walking it reaches every ``.py`` file.

    ``pkgutil.walk_packages`` imports every subpackage, so a module is reached when it is in a
    package (a folder with ``__init__.py``) below ``solver`` or ``explorer``. It runs in a fresh
    interpreter: the import is checked from nothing, and this process stays small (a child's
    peak-RSS count starts at its parent's, which ``test_memory``'s live measurement reads).
    """
    reached = _reached(ROOT)
    files = module_files(ROOT)
    on_disk = {m for m in files if not m.endswith(".__main__")}
    assert on_disk - set(reached) == set(), "modules no package import reaches"
    assert set(reached) - on_disk == set()
    for name, file in reached.items():
        assert Path(file).resolve() == files[name].resolve()  # this checkout's code


CODEMODS = {"relayout.py", "test_relayout.py", "namespace.py", "test_namespace.py"}


def first_party_imports_by_folder_name(root: Path) -> list[str]:
    """Absolute imports that name a package by its folder where it imports under a namespace,
    or by the namespace where it does not: ``import solver`` beside ``tyremodal.solver`` would
    load a second copy of every module (the folder is importable from the checkout's root)."""
    heads = {pkg: import_name(pkg, root) for pkg in ("solver", "explorer")}
    prefix = import_name("", root).rstrip(".")
    bad = []
    for folder in ("solver", "explorer", "tests", "benchmarks", "examples", "tools"):
        for path in sorted((root / folder).rglob("*.py")):
            if path.name in {
                "relayout.py",
                "test_relayout.py",
                "namespace.py",
                "test_namespace.py",
            }:
                continue  # the codemods and their tests name both on purpose
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    top = name.split(".")[0]
                    wrong = (top in heads and heads[top] != top) or (
                        not prefix and top == "tyremodal"
                    )
                    if wrong:
                        bad.append(f"{path.relative_to(root)}:{node.lineno} imports {name}")
    return bad


def test_packages_are_imported_by_their_distribution_name():
    bad = first_party_imports_by_folder_name(ROOT)
    assert not bad, "imports by the wrong name:\n" + "\n".join(bad)


def test_the_import_name_check_can_fail(tmp_path):
    (tmp_path / "pyproject.toml").write_text(
        '[tool.setuptools]\npackage-dir = { "ns.solver" = "solver" }\n', encoding="utf-8"
    )
    _write(
        tmp_path,
        {
            "solver/__init__.py": "",
            "solver/a.py": "import solver.b\n",
            "solver/b.py": "from ns.solver import a\nfrom ns import solver\n",
            "tests/t.py": "from ns.solver.a import x\n",
        },
    )
    assert import_name("solver", tmp_path) == "ns.solver"
    assert first_party_imports_by_folder_name(tmp_path) == ["solver/a.py:1 imports solver.b"]
    targets = {(e.source, e.target) for e in import_edges(tmp_path)}  # folder names either way
    assert targets == {("solver.a", "solver.b"), ("solver.b", "solver.a"), ("solver.b", "solver")}


# ----------------------------------------------------------------- the checks themselves can fail


def _write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def test_the_graph_finds_a_function_level_cycle_and_a_private_import(tmp_path):
    _write(
        tmp_path,
        {
            "solver/__init__.py": "",
            "solver/a.py": "from .b import f\n",
            "solver/b.py": "def f():\n    from . import a\n    from .c import _g\n",
            "solver/c.py": "def _g(): pass\n",
            "explorer/__init__.py": "",
            "explorer/x.py": "import solver.c as c\n",
        },
    )
    found = import_edges(tmp_path)
    cycle = find_cycle(found)
    assert cycle is not None and set(cycle) == {"solver.a", "solver.b"}
    assert count_cycles(found) == 1
    assert [(e.source, e.names) for e in private_imports(found)] == [("solver.b", ("_g",))]
    assert ("explorer.x", "solver.c") in {(e.source, e.target) for e in found}


def test_the_walk_misses_a_module_in_a_folder_without_init(tmp_path):
    _write(
        tmp_path,
        {
            "solver/__init__.py": "",
            "solver/a.py": "",
            "solver/stage/orphan.py": "",  # no solver/stage/__init__.py
            "explorer/__init__.py": "",
        },
    )
    missed = set(module_files(tmp_path)) - set(_reached(tmp_path))
    assert missed == {"solver.stage.orphan"}
