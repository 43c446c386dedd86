"""Put the packages under one import name: ``solver`` -> ``tyremodal.solver``, ``explorer`` ->
``tyremodal.explorer``. A re-runnable codemod; the folders stay where the design card puts them.

Run on a clean checkout (from its root)::

    python tools/namespace.py            # rewrite, then print what changed
    python tools/namespace.py --dry-run  # print the files that would change, change nothing

``solver`` and ``explorer`` are generic top-level names that can collide with other packages in a
user's environment. The distribution keeps the folders ``solver/`` and ``explorer/`` at the top of
the repository and maps them with setuptools' ``package-dir`` to ``tyremodal.solver`` and
``tyremodal.explorer``; ``tyremodal`` itself is an implicit namespace package (no folder of its
own). What the codemod rewrites, in every text file of the checkout (``git ls-files``: Python,
Markdown, TOML, the CI script):

1. **Import statements** (read with :mod:`ast`): ``from solver.x import y`` ->
   ``from tyremodal.solver.x import y``, ``import solver.x [as y]`` -> ``import
   tyremodal.solver.x [as y]``, a bare ``import solver`` -> ``from tyremodal import solver`` (the
   local name stays). Relative imports inside the packages stay as they are.
2. **Dotted module paths** anywhere else (``"solver.transient.stepping.simulate"`` in
   ``monkeypatch.setattr``, ``python -m explorer.cli``, the console script, docstrings and
   Markdown): a path counts only when its head names a real module or package of the tree, so
   prose such as "the solver." is left alone. Uses of a module imported whole
   (``solver.fe.model.build`` after ``import solver.fe.model``) are rewritten by the same rule,
   consistently with their import.
3. **pyproject.toml**: the package list (every folder of ``solver/`` and ``explorer/`` with an
   ``__init__.py``, mapped by ``package-dir``), the package data key and ruff's first-party name.

A second run finds nothing to rewrite (idempotent): every path it would rewrite already starts
with ``tyremodal.``.
"""

from __future__ import annotations

import argparse
import ast
import re
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from relayout import wrap_long_prose

NAMESPACE = "tyremodal"
PACKAGES = ("solver", "explorer")
TEXT_SUFFIXES = {".py", ".md", ".toml", ".txt", ".cfg", ".ini", ""}
"""Suffixes of the files rewritten (``""``: the CI script ``.ci/run``)."""
LINE_LENGTH = 100
"""ruff's line length (pyproject.toml)."""
SKIP = {
    "tools/namespace.py",
    "tests/test_namespace.py",
    "tools/relayout.py",  # the re-layout before the namespace: its tables name the old modules
    "tests/test_relayout.py",
}
"""Files that speak of the old names on purpose."""


def modules_of(root: Path) -> set[str]:
    """Dotted names of every module and package under ``root/solver`` and ``root/explorer``."""
    out: set[str] = set()
    for pkg in PACKAGES:
        for path in (root / pkg).rglob("*.py"):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out.add(".".join(parts))
    return out


def packages_of(root: Path) -> list[str]:
    """Folders of the two packages that are packages (have an ``__init__.py``), dotted, sorted."""
    out = []
    for pkg in PACKAGES:
        for init in sorted((root / pkg).rglob("__init__.py")):
            parts = init.parent.relative_to(root).parts
            if "assets" not in parts:
                out.append(".".join(parts))
    return sorted(out)


# ------------------------------------------------------------------------ rewriting text


def _dotted_pattern(modules: set[str]) -> re.Pattern[str]:
    """A dotted path whose head is ``solver`` or ``explorer``, not already under a namespace."""
    heads = "|".join(PACKAGES)
    return re.compile(rf"(?<![\w.])(?:{heads})(?:\.[A-Za-z_]\w*)+")


def rewrite_text(text: str, *, modules: set[str]) -> str:
    """Prefix every dotted path that names a module (or something in one) with the namespace.

    ``solver.rolling.campbell.track_pair`` is rewritten because ``solver.rolling.campbell`` is a
    module; ``solver.foo`` is not, unless ``solver.foo`` is one. A bare ``solver`` (no dot) is
    never touched here: it is a word of prose as often as a name.
    """

    def sub(m: re.Match[str]) -> str:
        path = m.group(0)
        parts = path.split(".")
        for k in range(len(parts), 1, -1):
            if ".".join(parts[:k]) in modules:
                return f"{NAMESPACE}.{path}"
        return path

    return _dotted_pattern(modules).sub(sub, text)


def rewrite_python(text: str, *, modules: set[str]) -> str:
    """Rewrite a Python source: absolute imports of the two packages, then dotted paths.

    ``from solver import x`` and ``import solver`` (no dotted path for :func:`rewrite_text` to
    find) are rewritten from the syntax tree; everything else by :func:`rewrite_text`.
    """
    tree = ast.parse(text)
    offsets = [0]
    for line in text.splitlines(keepends=True):
        offsets.append(offsets[-1] + len(line))
    edits: list[tuple[int, int, str]] = []
    for node in ast.walk(tree):
        start = offsets[node.lineno - 1] + node.col_offset if hasattr(node, "lineno") else 0
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in PACKAGES:
            end = offsets[node.end_lineno - 1] + node.end_col_offset
            segment = re.sub(
                rf"^from\s+{node.module}\b", f"from {NAMESPACE}.{node.module}", text[start:end]
            )
            edits.append((start, end, segment))
        elif isinstance(node, ast.Import) and any(a.name in PACKAGES for a in node.names):
            end = offsets[node.end_lineno - 1] + node.end_col_offset
            statements = []
            for a in node.names:
                if a.name in PACKAGES:
                    alias = f" as {a.asname}" if a.asname and a.asname != a.name else ""
                    statements.append(f"from {NAMESPACE} import {a.name}{alias}")
                else:
                    alias = f" as {a.asname}" if a.asname else ""
                    statements.append(f"import {a.name}{alias}")
            edits.append((start, end, ("\n" + " " * node.col_offset).join(statements)))
    out, pos = [], 0
    for start, end, new in sorted(edits):
        out.append(rewrite_text(text[pos:start], modules=modules))
        out.append(new)
        pos = end
    out.append(rewrite_text(text[pos:], modules=modules))
    return "".join(out)


# ------------------------------------------------------------------------ pyproject


def rewrite_pyproject(text: str, *, packages: list[str]) -> str:
    """The packaging tables for the namespace: explicit packages mapped by ``package-dir``."""
    listed = ",\n".join(f'    "{NAMESPACE}.{p}"' for p in packages)
    table = (
        "[tool.setuptools]\n"
        f"# the folders solver/ and explorer/ ship as {NAMESPACE}.solver and {NAMESPACE}.explorer\n"
        f"# ({NAMESPACE} is an implicit namespace package); every package is listed, and\n"
        "# tests/test_install.py checks that the list is complete\n"
        "package-dir = { " + ", ".join(f'"{NAMESPACE}.{p}" = "{p}"' for p in PACKAGES) + " }\n"
        f"packages = [\n{listed},\n]\n"
    )
    find = re.compile(r"\[tool\.setuptools\.packages\.find\]\n(?:#.*\n)*include = \[.*\]\n")
    old_table = re.compile(
        r"\[tool\.setuptools\]\n(?:#.*\n)*package-dir = .*\npackages = \[\n(?:.*\n)*?\]\n"
    )
    if find.search(text):
        text = find.sub(table, text, count=1)
    elif old_table.search(text):
        text = old_table.sub(table, text, count=1)
    text = re.sub(r"(?m)^solver = (\[.*\])$", rf'"{NAMESPACE}.solver" = \1', text)
    text = re.sub(
        r'known-first-party = \["solver", "explorer"', f'known-first-party = ["{NAMESPACE}"', text
    )
    return text


# ------------------------------------------------------------------------ the run


def _files(root: Path) -> list[Path]:
    try:
        listed = subprocess.run(
            ["git", "ls-files"], cwd=root, check=True, capture_output=True, text=True
        ).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        listed = [p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()]
    out = []
    for rel in listed:
        path = root / rel
        if rel in SKIP or path.is_symlink() or not path.is_file():
            continue
        if path.suffix in TEXT_SUFFIXES and (path.suffix or rel == ".ci/run"):
            out.append(path)
    return out


def apply(root: Path, *, dry_run: bool = False) -> list[str]:
    """Rewrite the checkout at ``root``; return the files changed (relative paths)."""
    modules = modules_of(root)
    changed = []
    for path in _files(root):
        text = path.read_text(encoding="utf-8")
        rel = path.relative_to(root).as_posix()
        if rel == "pyproject.toml":
            new = rewrite_pyproject(rewrite_text(text, modules=modules), packages=packages_of(root))
        elif path.suffix == ".py":
            new = rewrite_python(text, modules=modules)
            if new != text:  # longer module paths may push docstrings and comments too far
                new = wrap_long_prose(new, limit=LINE_LENGTH)
        else:
            new = rewrite_text(text, modules=modules)
        if new != text:
            changed.append(rel)
            if not dry_run:
                path.write_text(new, encoding="utf-8")
    if changed and not dry_run:
        for args in (["check", "--select", "I", "--fix"], ["format"]):
            subprocess.run(
                [sys.executable, "-m", "ruff", *args, "--quiet", "."], cwd=root, check=False
            )
    return changed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--dry-run", action="store_true", help="list the files, change nothing")
    parser.add_argument("--root", type=Path, default=Path.cwd(), help="checkout root")
    args = parser.parse_args(argv)
    changed = apply(args.root.resolve(), dry_run=args.dry_run)
    verb = "would rewrite" if args.dry_run else "rewrote"
    print(f"{verb} {len(changed)} files")
    for rel in changed:
        print(f"  {rel}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
