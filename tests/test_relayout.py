"""The re-layout codemod (``tools/relayout.py``) on a tiny tree in tmp_path, with the real mapping.

The tree has a handful of the real module names (``solver/road.py``, ``solver/transient.py``,
``explorer/cli.py`` ...), each import form the codemod must rewrite, and a test file with
``monkeypatch`` strings; the moved tree must import and run, and a second run change nothing.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import relayout  # noqa: E402

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="the codemod uses git mv")

TREE = {
    "pyproject.toml": "[tool.ruff]\nline-length = 100\n",
    "README.md": ("See `solver/road.py`.\n\n```\nsolver/     the physics\n  road  profiles\n```\n"),
    "solver/__init__.py": "from .transient import simulate\n\n__all__ = ['simulate']\n",
    "solver/presets.py": "FLAT = 'flat'\n",
    "solver/road.py": "def parse_road(spec):\n    return spec\n",
    "solver/transient.py": (
        "from . import presets\n"
        "from .road import parse_road\n\n\n"
        "def simulate():\n"
        '    """The road comes from :func:`solver.road.parse_road`."""\n'
        "    return parse_road(presets.FLAT)\n"
    ),
    "solver/interop/__init__.py": "from ..road import parse_road\n",  # a subpackage stays put
    "explorer/__init__.py": "",
    "explorer/cli.py": (
        "import sys\n\n"
        "from solver.transient import simulate\n\n"
        "from .cli_common import load_model\n\n\n"
        "def main(argv=None):\n"
        "    print(simulate(), load_model()('x'))\n"
        "    return 0\n"
    ),
    "explorer/cli_common.py": (
        "import solver.road as road\n\n\ndef load_model():\n    return road.parse_road\n"
    ),
    "explorer/cli_loaded.py": (
        "def loader():\n    from .cli import _load_model\n\n    return _load_model\n"
    ),
    "tests/test_x.py": (
        "import solver.transient\n\n\n"
        "def test_patch(monkeypatch):\n"
        '    monkeypatch.setattr("solver.road.parse_road", str)\n'
        '    monkeypatch.setattr(solver.transient, "simulate", str)\n'
    ),
}


def _tree(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    subprocess.run(["git", "init", "-q"], cwd=root, check=True)
    subprocess.run(["git", "add", "-A"], cwd=root, check=True)
    who = ["-c", "user.name=t", "-c", "user.email=t@example.invalid"]
    subprocess.run(["git", *who, "commit", "-q", "-m", "tree"], cwd=root, check=True)


def _snapshot(root: Path) -> dict[str, str]:
    """Every source file's text (caches and .git left out)."""
    return {
        p.relative_to(root).as_posix(): p.read_text(encoding="utf-8")
        for p in root.rglob("*")
        if p.is_file()
        and p.suffix in {".py", ".md", ".toml"}
        and not any(part.startswith(".") or part == "__pycache__" for part in p.parts[-4:])
    }


def test_codemod_moves_rewrites_and_is_idempotent(tmp_path, capsys):
    _tree(tmp_path, TREE)
    assert relayout.main(["--root", str(tmp_path)]) == 0
    files = _snapshot(tmp_path)
    for gone in ("solver/road.py", "solver/transient.py", "explorer/cli.py"):
        assert gone not in files
    stepping = files["solver/transient/stepping.py"]
    assert "from .road_profiles import parse_road" in stepping  # from .a import x, re-resolved
    assert "from .. import presets" in stepping  # from the package above the new folder
    assert ":func:`solver.transient.road_profiles.parse_road`" in stepping  # docstring path
    assert "from .transient.stepping import simulate" in files["solver/__init__.py"]
    assert files["solver/interop/__init__.py"].startswith("from ..transient.road_profiles import")
    cli = files["explorer/cli/__init__.py"]  # a module that became a package
    assert "from solver.transient.stepping import simulate" in cli
    assert "from .common import load_model" in cli
    assert "import solver.transient.road_profiles as road" in files["explorer/cli/common.py"]
    # a private helper imported across modules is pointed at its public home, same local name
    assert "from .common import load_model as _load_model" in files["explorer/cli/loaded.py"]
    test = files["tests/test_x.py"]
    assert '"solver.transient.road_profiles.parse_road"' in test  # monkeypatch string
    assert "import solver.transient.stepping\n" in test
    assert "setattr(solver.transient.stepping," in test
    assert "`solver/transient/road_profiles.py`" in files["README.md"]
    assert "road_profiles" in files["README.md"].split("```")[1]  # the regenerated tree
    for pkg in ("solver/transient", "explorer/cli"):
        assert f"{pkg}/__init__.py" in files
    assert "explorer/cli/__main__.py" in files
    # the moved tree runs: imports, the package re-export and python -m explorer.cli
    run = subprocess.run(
        [sys.executable, "-m", "explorer.cli"], cwd=tmp_path, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["flat", "x"]
    code = "import explorer.cli.loaded as l, solver; print(l.loader()()('y'), solver.simulate())"
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert run.stdout.split() == ["y", "flat"], run.stderr
    # git sees moves, not deletions and additions
    status = subprocess.run(
        ["git", "status", "--porcelain"], cwd=tmp_path, capture_output=True, text=True, check=True
    ).stdout
    assert "R  solver/road.py -> solver/transient/road_profiles.py" in status.replace("RM", "R ")
    assert "A  solver/transient/__init__.py" in status  # the new packages are staged too
    # a second run finds nothing to move and changes nothing
    capsys.readouterr()
    assert relayout.main(["--root", str(tmp_path)]) == 0
    assert _snapshot(tmp_path) == files
    assert "0 modules moved, 0 files written" in capsys.readouterr().out


def test_codemod_refuses_an_unmapped_module_and_changes_nothing(tmp_path, capsys):
    _tree(
        tmp_path,
        {
            "solver/__init__.py": "",
            "solver/road.py": "X = 1\n",
            "solver/brand_new.py": "from .road import X\n",
            "explorer/__init__.py": "",
        },
    )
    before = _snapshot(tmp_path)
    assert relayout.main(["--root", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "solver/brand_new.py" in err[0] and "MAPPING" in err[0]
    assert _snapshot(tmp_path) == before


def test_codemod_names_a_root_that_is_no_checkout(tmp_path, capsys):
    assert relayout.main(["--root", str(tmp_path)]) == 2
    assert "--root" in capsys.readouterr().err


def test_the_mapping_places_every_module_of_this_checkout():
    """Today's tree: every top-level module is placed, and no two modules share a target."""
    relayout.plan(ROOT)  # raises RelayoutError naming an unplaced module
    targets = [m.target for m in relayout.MAPPING]
    assert len(targets) == len(set(targets))


def test_long_docstring_lines_are_carried_over():
    quotes = '"' * 3
    text = f"def f():\n    {quotes}" + "word " * 19 + f"a.b.c.d\n    next line.\n    {quotes}\n"
    out = relayout.wrap_long_prose(text, limit=60)
    assert all(len(line) <= 60 for line in out.splitlines())
    assert " ".join(out.split()) == " ".join(text.split())  # the same words, in order
    code = "x = '" + "y" * 80 + "'\n"
    assert relayout.wrap_long_prose(code, limit=60) == code  # code is left alone


def test_string_literals_inside_expressions_are_not_wrapped():
    # a long part of an implicitly joined message: a line of its own, but not a docstring
    text = 'raise ValueError(\n    "' + "word " * 15 + '"\n    "use a smaller load"\n)\n'
    assert relayout.wrap_long_prose(text, limit=60) == text
    one_quote = 'def f():\n    "' + "word " * 15 + 'end."\n'  # cannot span lines: left alone
    assert relayout.wrap_long_prose(one_quote, limit=60) == one_quote
    doc = 'def f():\n    """' + "word " * 15 + 'end."""\n'
    out = relayout.wrap_long_prose(doc, limit=60)
    assert all(len(line) <= 60 for line in out.splitlines())  # a docstring still is wrapped
    compile(out, "doc", "exec")
