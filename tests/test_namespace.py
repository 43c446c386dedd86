"""The namespace codemod (``tools/namespace.py``) on small synthetic trees: what it rewrites, what
it leaves alone, and that a second run changes nothing."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import namespace  # noqa: E402

MODULES = {"solver", "solver.fe", "solver.fe.model", "solver.presets", "explorer", "explorer.cli"}


def test_imports_are_rewritten_and_local_names_kept():
    text = (
        "import solver\n"
        "import solver.fe.model\n"
        "import solver.presets as p\n"
        "from solver import presets\n"
        "from solver.fe.model import build_model\n"
        "from .model import x\n"
        "import numpy as np, explorer\n"
        "y = solver.fe.model.build_model(solver.__version__)\n"
    )
    out = namespace.rewrite_python(text, modules=MODULES)
    assert out == (
        "from tyremodal import solver\n"
        "import tyremodal.solver.fe.model\n"
        "import tyremodal.solver.presets as p\n"
        "from tyremodal.solver import presets\n"
        "from tyremodal.solver.fe.model import build_model\n"
        "from .model import x\n"  # relative imports stay
        "import numpy as np\nfrom tyremodal import explorer\n"
        "y = tyremodal.solver.fe.model.build_model(solver.__version__)\n"
    )
    assert namespace.rewrite_python(out, modules=MODULES) == out  # idempotent


def test_dotted_paths_only_when_they_name_a_module():
    text = (
        'monkeypatch.setattr("solver.fe.model.build_model", f)\n'
        "python -m explorer.cli; the solver. Then solver.stuff, mysolver.fe\n"
        'tyremodal = "explorer.cli:main"\n'
    )
    out = namespace.rewrite_text(text, modules=MODULES)
    assert out == (
        'monkeypatch.setattr("tyremodal.solver.fe.model.build_model", f)\n'
        "python -m tyremodal.explorer.cli; the solver. Then solver.stuff, mysolver.fe\n"
        'tyremodal = "tyremodal.explorer.cli:main"\n'
    )
    assert namespace.rewrite_text(out, modules=MODULES) == out


def test_pyproject_maps_the_folders_and_lists_every_package(tmp_path):
    for pkg in ("solver", "solver/fe", "explorer", "explorer/cli"):
        (tmp_path / pkg).mkdir(parents=True, exist_ok=True)
        (tmp_path / pkg / "__init__.py").write_text("", encoding="utf-8")
    (tmp_path / "solver" / "fe" / "notes").mkdir()  # not a package: not listed
    text = (
        "[tool.setuptools.packages.find]\n# comment\n"
        'include = ["solver", "solver.*", "explorer", "explorer.*"]\n\n'
        "[tool.setuptools.package-data]\n"
        'solver = ["py.typed"]\n\n'
        "[tool.ruff.lint.isort]\n"
        'known-first-party = ["solver", "explorer", "timing"]\n'
    )
    out = namespace.rewrite_pyproject(text, packages=namespace.packages_of(tmp_path))
    import tomllib

    data = tomllib.loads(out)
    st = data["tool"]["setuptools"]
    assert st["package-dir"] == {"tyremodal.solver": "solver", "tyremodal.explorer": "explorer"}
    assert st["packages"] == [
        "tyremodal.explorer",
        "tyremodal.explorer.cli",
        "tyremodal.solver",
        "tyremodal.solver.fe",
    ]
    assert st["package-data"] == {"tyremodal.solver": ["py.typed"]}
    assert data["tool"]["ruff"]["lint"]["isort"]["known-first-party"] == ["tyremodal", "timing"]
    again = namespace.rewrite_pyproject(out, packages=namespace.packages_of(tmp_path))
    assert again == out


def test_a_checkout_is_rewritten_once(tmp_path):
    (tmp_path / "solver").mkdir()
    (tmp_path / "solver" / "__init__.py").write_text('"""The solver."""\n', encoding="utf-8")
    (tmp_path / "solver" / "presets.py").write_text("from . import x\n", encoding="utf-8")
    (tmp_path / "explorer").mkdir()
    (tmp_path / "explorer" / "__init__.py").write_text("", encoding="utf-8")
    (tmp_path / "explorer" / "cli.py").write_text(
        "from solver.presets import load\n", encoding="utf-8"
    )
    (tmp_path / "README.md").write_text("Run `python -m explorer.cli`.\n", encoding="utf-8")
    changed = namespace.apply(tmp_path)
    assert sorted(changed) == ["README.md", "explorer/cli.py"]
    assert (tmp_path / "explorer" / "cli.py").read_text() == (
        "from tyremodal.solver.presets import load\n"
    )
    assert namespace.apply(tmp_path) == []  # a second run changes nothing
