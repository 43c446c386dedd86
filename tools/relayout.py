"""Re-layout the tyre-modal tree by stage of the one-way flow: a re-runnable codemod.

Run on a clean checkout (from its root)::

    python tools/relayout.py            # move and rewrite, then print the before/after report
    python tools/relayout.py --dry-run  # print the plan only, change nothing

What it does, in this order, and nothing else:

1. **Checks** that every ``solver/*.py`` and ``explorer/*.py`` module is placed by
   :data:`MAPPING` (an unplaced module is an error, exit status 1, nothing changed), and that no
   target already exists beside its source.
2. **Moves** each mapped module whose source exists with ``git mv`` (a plain rename outside git)
   and creates the new packages' ``__init__.py`` (one docstring, no re-exports, so no import
   cycles) and ``explorer/cli/__main__.py`` (``python -m explorer.cli``). Entries whose source
   does not exist are skipped: a module another branch has not merged yet, or a second run.
3. **Rewrites** every text file of the checkout (``git ls-files``; Python, Markdown, TOML, the CI
   script): import statements (read with :mod:`ast`, relative ones re-resolved from the module's
   new place; ``from pkg import module`` keeps its local name with ``as``), every other
   occurrence of an old dotted module path (``"solver.transient.simulate"`` in
   ``monkeypatch.setattr``, ``mock.patch`` targets, subprocess code, docstrings) and of an old
   file path (``solver/steady.py``), the names :data:`NAME_MOVES` moved out of private helpers,
   and README's module tree (regenerated from :data:`MAPPING`). Then ``ruff check --select I
   --fix`` sorts the rewritten imports.

A second run finds no source left and changes nothing (idempotent). The top-level import names
``solver`` and ``explorer`` stay (README, "Layout").
"""

from __future__ import annotations

import argparse
import ast
import re
import shutil
import subprocess
import sys
import tokenize
import tomllib
from collections import Counter
from dataclasses import dataclass
from io import StringIO
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from importgraph import count_cycles, import_edges, module_files


@dataclass(frozen=True)
class Move:
    """One module's move: ``source`` and ``target`` relative to the checkout root."""

    source: str
    target: str
    concept: str


def _m(source: str, target: str, concept: str) -> Move:
    return Move(source, target, concept)


MAPPING: tuple[Move, ...] = (
    # ---- solver: the shared infrastructure stays at the top
    _m("solver/presets.py", "solver/presets.py", "validated TOML presets"),
    _m("solver/cache.py", "solver/cache.py", "disk cache keyed by every input"),
    _m("solver/memory.py", "solver/memory.py", "memory estimate before allocation"),
    _m("solver/pipeline.py", "solver/pipeline.py", "preset -> modal basis, cached"),
    _m("solver/threads.py", "solver/threads.py", "BLAS at one thread; element chunks over cores"),
    _m("solver/results_io.py", "solver/results_io.py", "results as dicts, npz and CSV"),
    # ---- fe: the finite-element model of a preset
    _m("solver/mesh.py", "solver/fe/mesh.py", "ring (Q9) and torus (Hex27) meshes"),
    _m("solver/shape1d.py", "solver/fe/shape1d.py", "1D Lagrange shapes, Gauss points"),
    _m("solver/assembly.py", "solver/fe/assembly.py", "vectorised assembly, CSR pattern"),
    _m("solver/elasticity.py", "solver/fe/elasticity.py", "St Venant–Kirchhoff, total Lagrangian"),
    _m("solver/pressure.py", "solver/fe/pressure.py", "follower pressure + load stiffness"),
    _m("solver/foundation.py", "solver/fe/foundation.py", "ring foundation springs"),
    _m("solver/model.py", "solver/fe/model.py", "preset -> FEModel (matrices, node sets)"),
    # ---- static: the loaded state on the road
    _m("solver/contact.py", "solver/static/road_contact.py", "Winkler road, compression only"),
    _m(
        "solver/equilibrium.py",
        "solver/static/equilibrium.py",
        "Newton: inflation, load/deflection",
    ),
    _m("solver/validity.py", "solver/static/validity.py", "where the static model holds"),
    # ---- eigen: modes about the static state
    _m("solver/modes.py", "solver/eigen/modes.py", "ModalBasis, labels, MAC, projections"),
    _m(
        "solver/eigensolvers.py",
        "solver/eigen/eigensolvers.py",
        "shift-invert Lanczos, by symmetry",
    ),
    _m("solver/cyclic.py", "solver/eigen/cyclic.py", "modes by harmonic (axisymmetric)"),
    _m("solver/mirror.py", "solver/eigen/mirror.py", "even/odd halves (symmetric state)"),
    _m("solver/spectrum.py", "solver/eigen/spectrum.py", "lowest eigenvalues over split groups"),
    _m("solver/reduced.py", "solver/eigen/reduced.py", "reduced (projected) matrices"),
    # ---- rolling: the rotating reduced model and its responses
    _m("solver/convection.py", "solver/rolling/convection.py", "Eulerian operators B, W̃"),
    _m("solver/damping.py", "solver/rolling/damping.py", "modal ζ / Rayleigh"),
    _m("solver/rotating.py", "solver/rolling/rotating.py", "rotating reduced model, complex modes"),
    _m("solver/stability.py", "solver/rolling/stability.py", "stability of the rolling modes"),
    _m("solver/campbell.py", "solver/rolling/campbell.py", "speed sweeps tracked by MAC"),
    _m("solver/frf.py", "solver/rolling/frf.py", "FRF, hub force, dispersion map"),
    _m(
        "solver/steady.py",
        "solver/rolling/steady_load.py",
        "steady convective load of a loaded tyre",
    ),
    _m("solver/spinning.py", "solver/rolling/spinning.py", "the spinning (free) tyre"),
    _m("solver/speed.py", "solver/rolling/speed.py", "km/h <-> Ω, tread and rolling radius"),
    # ---- transient: time domain on a road
    _m(
        "solver/road.py", "solver/transient/road_profiles.py", "road profiles r(ξ): ISO 8608, cleat"
    ),
    _m("solver/excitation.py", "solver/transient/excitation.py", "point forces, time signals"),
    _m("solver/transient.py", "solver/transient/stepping.py", "exact discrete-time modal stepping"),
    _m("solver/transient_kernel.py", "solver/transient/kernel.py", "compiled step loop (numba)"),
    _m("solver/fullorder.py", "solver/transient/full_order.py", "full-order Newmark reference"),
    _m("solver/modal_contact.py", "solver/transient/modal_contact.py", "thesis §5.7 contact"),
    _m("solver/correction.py", "solver/transient/correction_vectors.py", "static corrections"),
    # ---- explorer: the command line, one module per command group
    _m("explorer/cli.py", "explorer/cli/__init__.py", "the parser, `modes`, `presets`, main"),
    _m("explorer/cli_common.py", "explorer/cli/common.py", "preset + overrides, shared options"),
    _m("explorer/argtypes.py", "explorer/cli/argtypes.py", "argparse value types"),
    _m("explorer/cli_checks.py", "explorer/cli/checks.py", "every range, before computing"),
    _m("explorer/cli_loaded.py", "explorer/cli/loaded.py", "`static`, `load-sweep`"),
    _m("explorer/cli_rotating.py", "explorer/cli/rotating.py", "`campbell`, `frf`, `dispersion`"),
    _m("explorer/cli_transient.py", "explorer/cli/transient.py", "`simulate`"),
    _m("explorer/cli_explore.py", "explorer/cli/explore.py", "`explore`"),
    _m("explorer/cli_export.py", "explorer/cli/export.py", "`export`"),
    _m("explorer/cli_json.py", "explorer/cli/json_output.py", "strict JSON on stdout"),
    _m("explorer/cli_reduced.py", "explorer/cli/reduced.py", "`--reduced` answers"),
    # ---- explorer: the web GUI
    _m("explorer/app.py", "explorer/gui/app.py", "the viser app: threads, panels, animation"),
    _m("explorer/state.py", "explorer/gui/state.py", "parameters, requests, the worker"),
    _m("explorer/engine.py", "explorer/gui/engine.py", "solver calls with in-memory caches"),
    _m("explorer/scene.py", "explorer/gui/scene.py", "surface mesh and viser scene"),
    _m("explorer/panel.py", "explorer/gui/panels/base.py", "Panel and what it may use of the app"),
    _m("explorer/transient_panel.py", "explorer/gui/panels/transient.py", "the Transient tab"),
    _m("explorer/userfiles.py", "explorer/gui/userfiles.py", "presets and roads by name, uploads"),
    _m("explorer/scenes.py", "explorer/gui/scenes.py", "ready-made lecture demos"),
    # ---- explorer: plots and recordings
    _m("explorer/plots.py", "explorer/plots/gui_images.py", "GUI plots as RGB images"),
    _m("explorer/figures.py", "explorer/plots/cli_figures.py", "figures for `--plot` files"),
    _m("explorer/recording.py", "explorer/recording/__init__.py", "rerun recordings (.rrd, live)"),
)
"""Every module's place. A ``solver/*.py`` or ``explorer/*.py`` file not listed stops the run."""

PACKAGE_DOCS: dict[str, str] = {
    "solver/fe": "The finite-element model of a preset: mesh, shapes, assembly, materials, loads.",
    "solver/static": "The static state: inflation and the loaded tyre on the road (Newton).",
    "solver/eigen": "Modes about the static state: eigen-solvers by symmetry, the modal basis.",
    "solver/rolling": "The rolling tyre in the axle-fixed frame: rotating model and responses.",
    "solver/transient": "The rolling tyre on a road in the time domain: roads, forces, stepping.",
    "explorer/gui": "The explorer's viser web GUI: app, state, engine, scene and panels.",
    "explorer/gui/panels": "The result panels of the explorer's web GUI.",
    "explorer/plots": "matplotlib plots: images for the GUI, figures for the command line.",
}
"""Docstrings of the packages the re-layout creates (``explorer/cli`` gets ``cli.py`` itself)."""

MAIN_MODULES: dict[str, str] = {
    "explorer/cli/__main__.py": (
        '"""``python -m explorer.cli``: the ``tyremodal`` command."""\n\n'
        "import sys\n\nfrom . import main\n\nsys.exit(main())\n"
    ),
}

NAME_MOVES: dict[tuple[str, str], tuple[str, str]] = {
    ("explorer.cli", "_load_model"): ("explorer.cli_common", "load_model"),
    ("explorer.cli", "_positive_int"): ("explorer.cli_common", "positive_int"),
    ("explorer.cli", "_nonneg_float"): ("explorer.cli_common", "nonneg_float"),
    ("explorer.cli", "_pressure"): ("explorer.cli_common", "pressure_arg"),
    ("explorer.cli_rotating", "_frequency_grid"): ("explorer.cli_rotating", "frequency_grid"),
    ("explorer.app", "Panel"): ("explorer.panel", "Panel"),
    ("solver.modes", "_angle_weights"): ("solver.modes", "angle_weights"),
    ("solver.modes", "_cylindrical"): ("solver.modes", "cylindrical_components"),
    ("solver.rotating", "_basis_projector"): ("solver.rotating", "basis_projector"),
    ("solver.rotating", "_labels_from_coefficients"): (
        "solver.rotating",
        "labels_from_coefficients",
    ),
    ("solver.transient", "_solve_contact"): ("solver.transient", "solve_contact"),
}
"""Names that moved when the import cycles and private imports were removed (old layout's
module names): an import of the old name from a branch merged later is pointed at the new one,
keeping its local name (``from .common import load_model as _load_model``)."""

ATTRIBUTE_RENAMES: dict[str, str] = {"._muted(": ".muted(", "._is_muted(": ".is_muted("}
"""Methods of the explorer app that panels call, made public (``explorer/`` only)."""

TEXT_SUFFIXES = {".py", ".md", ".toml", ".txt", ".cfg", ".ini", ".yml", ".yaml", ".sh", ""}
SELF = {"tools/relayout.py", "tests/test_relayout.py"}
"""Files never rewritten: the codemod and its test name the old modules on purpose."""
TREE_START = "solver/     the physics"


class RelayoutError(RuntimeError):
    """The tree cannot be re-laid out as mapped (nothing has been changed)."""


def _dotted(path: str) -> str:
    parts = list(Path(path).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


@dataclass(frozen=True)
class Plan:
    """The moves to make (those whose source exists) and what they mean for names and paths."""

    moves: tuple[Move, ...]
    modules: dict[str, str]
    """Old dotted module name -> new one, for the moves to make."""
    files: dict[str, str]
    """Old file path -> new one (relative to the root), for the moves to make."""


def plan(root: Path, mapping: tuple[Move, ...] = MAPPING) -> Plan:
    """Check the tree against ``mapping`` and return the moves that apply.

    Raises :class:`RelayoutError` naming every top-level ``solver/*.py`` / ``explorer/*.py``
    module the mapping does not place, and any move whose target exists already.
    """
    sources = {m.source for m in mapping}
    unplaced = []
    for pkg in ("solver", "explorer"):
        for path in sorted((root / pkg).glob("*.py")):
            rel = path.relative_to(root).as_posix()
            if path.name != "__init__.py" and rel not in sources:
                unplaced.append(rel)
    if unplaced:
        raise RelayoutError(
            "modules the mapping does not place (add them to MAPPING in tools/relayout.py): "
            + ", ".join(unplaced)
        )
    moves = tuple(m for m in mapping if (root / m.source).is_file() and m.source != m.target)
    clash = [m.target for m in moves if (root / m.target).exists()]
    if clash:
        raise RelayoutError("targets exist already (merge them by hand first): " + ", ".join(clash))
    modules = {_dotted(m.source): _dotted(m.target) for m in moves}
    return Plan(moves, modules, {m.source: m.target for m in moves})


FULL: dict[str, str] = {_dotted(m.source): _dotted(m.target) for m in MAPPING}
"""Old dotted name -> new one for every entry of :data:`MAPPING` (present or not)."""


# ------------------------------------------------------------------------ rewriting one file


def _new_name(old: str, modules: dict[str, str]) -> str:
    """The new dotted name of module ``old``, or of ``old`` below a moved module."""
    parts = old.split(".")
    for k in range(len(parts), 0, -1):
        head = ".".join(parts[:k])
        if head in modules:
            return ".".join([modules[head], *parts[k:]])
    return old


def _relative(from_package: str, target: str) -> str:
    """``from <this> import`` head naming ``target`` relative to package ``from_package``."""
    a, b = from_package.split("."), target.split(".")
    common = 0
    while common < min(len(a), len(b)) and a[common] == b[common]:
        common += 1
    return "." * (len(a) - common + 1) + ".".join(b[common:])


def _moved_name(source: str, name: str) -> tuple[str, str] | None:
    """Where ``from <source> import <name>`` points now (:data:`NAME_MOVES`), or None."""
    if (source, name) in NAME_MOVES:
        return NAME_MOVES[(source, name)]
    for old, new in FULL.items():
        if new == source and (old, name) in NAME_MOVES:
            return NAME_MOVES[(old, name)]
    return None


def rewrite_python(
    text: str,
    *,
    old_module: str | None,
    old_is_package: bool,
    new_module: str | None,
    new_is_package: bool,
    the_plan: Plan,
) -> str:
    """Rewrite one Python source: its import statements, then every other old dotted path.

    ``old_module`` / ``new_module`` are the file's own dotted names before and after the move
    (None for a file outside the packages, e.g. a test); ``*_is_package`` whether the file is (or
    becomes) a package's ``__init__.py``: relative imports resolve against the module itself
    then, else against its parent package.
    """
    modules = the_plan.modules
    tree = ast.parse(text)
    offsets = [0]
    for line in text.splitlines(keepends=True):
        offsets.append(offsets[-1] + len(line))
    old_pkg = new_pkg = None
    if old_module is not None and new_module is not None:
        old_pkg = old_module if old_is_package else old_module.rpartition(".")[0]
        new_pkg = new_module if new_is_package else new_module.rpartition(".")[0]

    def head(absolute: str, relative: bool) -> str:
        return _relative(new_pkg, absolute) if relative else absolute

    def moved(name: str) -> str:
        return modules[name] if name in modules else FULL.get(name, name)

    edits: list[tuple[int, int, str]] = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom):
            continue
        relative = node.level > 0
        if relative:
            if old_pkg is None:
                continue
            base = old_pkg.split(".")
            if node.level > 1:
                base = base[: len(base) - (node.level - 1)]
            source = ".".join([*base, *([node.module] if node.module else [])])
        else:
            source = node.module or ""
        if source.split(".")[0] not in ("solver", "explorer"):
            continue
        statements: list[str] = []
        rest: list[ast.alias] = []
        for alias in node.names:
            local = alias.asname or alias.name
            target = _moved_name(source, alias.name)
            if target is not None:
                mod, name = target
                alias_text = f" as {local}" if local != name else ""
                statements.append(f"from {head(moved(mod), relative)} import {name}{alias_text}")
            elif f"{source}.{alias.name}" in modules:
                parent, _, leaf = modules[f"{source}.{alias.name}"].rpartition(".")
                alias_text = f" as {local}" if local != leaf else ""
                statements.append(f"from {head(parent, relative)} import {leaf}{alias_text}")
            else:
                rest.append(alias)
        new_source = _new_name(source, modules)
        start = offsets[node.lineno - 1] + node.col_offset
        end = offsets[node.end_lineno - 1] + node.end_col_offset
        if not statements:
            new_head = head(new_source, relative)
            old_head = "." * node.level + (node.module or "")
            if new_head != old_head:
                segment = re.sub(
                    r"^from\s+" + re.escape(old_head) + r"(?=\s+import\b)",
                    f"from {new_head}",
                    text[start:end],
                    count=1,
                )
                edits.append((start, end, segment))
            continue
        if rest:
            names = ", ".join(a.name + (f" as {a.asname}" if a.asname else "") for a in rest)
            statements.insert(0, f"from {head(new_source, relative)} import {names}")
        edits.append((start, end, ("\n" + " " * node.col_offset).join(statements)))
    out = []
    pos = 0
    for start, end, new in sorted(edits):
        out.append(rewrite_text(text[pos:start], the_plan=the_plan))
        out.append(new)
        pos = end
    out.append(rewrite_text(text[pos:], the_plan=the_plan))
    result = "".join(out)
    if old_module is not None and old_module.startswith("explorer"):
        for old, new in ATTRIBUTE_RENAMES.items():
            result = result.replace(old, new)
    return result


def _pattern(modules: dict[str, str]) -> re.Pattern[str] | None:
    names = sorted(modules, key=len, reverse=True)
    if not names:
        return None
    alternation = "|".join(re.escape(n) for n in names)
    return re.compile(rf"(?<![\w.])(?:{alternation})(?![\w])")


def _path_pattern(files: dict[str, str]) -> re.Pattern[str]:
    alternation = "|".join(re.escape(f) for f in sorted(files, key=len, reverse=True))
    return re.compile(rf"(?<![\w/.])(?:{alternation})(?![\w])")


def rewrite_text(text: str, *, the_plan: Plan) -> str:
    """Replace old dotted module paths (``solver.road``) and file paths (``solver/road.py``).

    A path counts only whole: not after a word character or a dot (a slash, for file paths),
    not before a word character (``solver.road`` but not ``solver.roads`` or ``x.solver.road``).
    One pass each: a replacement is never rewritten again.
    """
    dotted = _pattern(the_plan.modules)
    if dotted is None:
        return text
    text = dotted.sub(lambda m: the_plan.modules[m.group(0)], text)
    return _path_pattern(the_plan.files).sub(lambda m: the_plan.files[m.group(0)], text)


# ------------------------------------------------------------------------ long prose lines

_BULLET = re.compile(r"^(\s*)((?:[*-]|\d+\.)\s+)?")
_ENDS = ('"""', "'''", ":", "..", ">>>")


def _prose_rows(text: str) -> tuple[set[int], set[int]]:
    """1-based rows of docstrings (multi-line strings, one-line string statements) and comments."""
    strings: set[int] = set()
    comments: set[int] = set()
    tokens = list(tokenize.generate_tokens(StringIO(text).readline))
    for i, tok in enumerate(tokens):
        triple = tok.type == tokenize.STRING and tok.string.lstrip("rRbBuU")[:3] in {'"""', "'''"}
        if triple and _is_statement(tokens, i):
            # a docstring: a string that is a statement of its own, not a literal inside an
            # expression (the parts of an implicitly joined message must keep their quotes)
            strings.update(range(tok.start[0], tok.end[0] + 1))
        elif tok.type == tokenize.COMMENT and not tok.line[: tok.start[1]].strip():
            comments.add(tok.start[0])
    return strings, comments


_STATEMENT_START = {tokenize.NEWLINE, tokenize.NL, tokenize.INDENT, tokenize.DEDENT}
_SKIP = {tokenize.NL, tokenize.COMMENT}


def _is_statement(tokens: list[tokenize.TokenInfo], i: int) -> bool:
    """Whether the string token ``tokens[i]`` is an expression statement by itself."""
    before = next(
        (t for t in reversed(tokens[:i]) if t.type not in {tokenize.NL, tokenize.COMMENT}), None
    )
    after = next((t for t in tokens[i + 1 :] if t.type not in _SKIP), None)
    starts = before is None or before.type in _STATEMENT_START
    ends = after is None or after.type in {tokenize.NEWLINE, tokenize.ENDMARKER}
    return starts and ends


def _comment_prefix(line: str) -> str:
    body = line.lstrip()
    return line[: len(line) - len(body)] + "# " if body.startswith("# ") else line[: -len(body)]


def wrap_long_prose(text: str, *, limit: int) -> str:
    """Carry the words beyond column ``limit`` of docstring and comment lines to the next line.

    A longer module path can push a line of prose past the line length. The overflow goes in
    front of the next line when that continues the paragraph (same indentation, not blank, no
    new bullet), else on a new line indented like the text. Code lines are left alone.
    """
    strings, comments = _prose_rows(text)
    kind = {r: "string" for r in strings} | {r: "comment" for r in comments}
    lines = text.split("\n")
    row = 0
    while row < len(lines):
        line, this = lines[row], kind.get(row + 1)
        if len(line) <= limit or this is None:
            row += 1
            continue
        if this == "comment":
            prefix = _comment_prefix(line)
        else:
            m = _BULLET.match(line)
            prefix = " " * (len(m.group(1)) + len(m.group(2) or ""))
        cut = line.rfind(" ", 0, limit + 1)
        if cut <= len(prefix):
            row += 1
            continue
        head, overflow = line[:cut].rstrip(), line[cut + 1 :]
        nxt = lines[row + 1] if row + 1 < len(lines) else ""
        continues = (
            kind.get(row + 2) == this
            and nxt.strip() != ""
            and nxt.startswith(prefix)
            and not nxt[len(prefix) :].startswith(" ")
            and not _BULLET.match(nxt).group(2)
            and not nxt[len(prefix) :].lstrip("# ").startswith(_ENDS)
        )
        lines[row] = head
        if continues:
            lines[row + 1] = prefix + overflow + " " + nxt[len(prefix) :]
        else:
            lines.insert(row + 1, prefix + overflow)
            kind = {(r + 1 if r > row + 1 else r): k for r, k in kind.items()}
            kind[row + 2] = this
        row += 1
    return "\n".join(lines)


def line_length(root: Path) -> int:
    """``tool.ruff.line-length`` of the checkout's ``pyproject.toml`` (ruff's default: 88)."""
    path = root / "pyproject.toml"
    if not path.is_file():
        return 88
    ruff = tomllib.loads(path.read_text(encoding="utf-8")).get("tool", {}).get("ruff", {})
    return int(ruff.get("line-length", 88))


# ------------------------------------------------------------------------ README's tree


def readme_tree(mapping: tuple[Move, ...] = MAPPING, *, present: set[str]) -> str:
    """The README's module tree (a fenced block body), from the mapping's modules that exist."""
    groups: dict[str, list[Move]] = {}
    for m in mapping:
        if m.target not in present:
            continue
        folder = str(Path(m.target).parent.as_posix())
        groups.setdefault(folder, []).append(m)
    top = {
        "solver": "the physics (numpy, scipy, scikit-fem only; never imports the GUI)",
        "explorer": "the `tyremodal` CLI, the viser app, plots, rerun recordings",
    }
    lines = []
    for pkg in ("solver", "explorer"):
        lines.append(f"{pkg + '/':<12}{top[pkg]}")
        # folders in the order of the flow (the mapping's order), not alphabetical
        for folder in [f for f in groups if f == pkg or f.startswith(pkg + "/")]:
            depth = folder.count("/")
            if folder != pkg:
                doc = PACKAGE_DOCS.get(folder, "")
                if folder == "explorer/cli":
                    doc = "the command line: one module per command group"
                lines.append(f"{'  ' * depth}{folder.split('/')[-1] + '/':<12}{doc}")
            pad = "  " * (depth + 1)
            for m in groups[folder]:
                name = Path(m.target).stem
                lines.append(f"{pad}{name:<20}{m.concept}")
    lines.append("benchmarks/ side-by-side timings printed as ratios")
    lines.append("tests/      analytic, literature, cross-method and golden checks")
    lines.append("tools/      relayout.py (this layout's codemod), importgraph.py")
    return "\n".join(lines) + "\n"


def rewrite_readme(text: str, tree: str) -> str:
    """Replace the fenced block that starts with :data:`TREE_START` by ``tree``."""
    start = text.find("```\n" + TREE_START)
    if start < 0:
        return text
    body = start + 4
    end = text.find("```", body)
    return text[:body] + tree + text[end:]


# ------------------------------------------------------------------------ the run


def _git(root: Path, *args: str) -> str:
    return subprocess.run(
        ["git", *args], cwd=root, check=True, capture_output=True, text=True
    ).stdout


def _is_git(root: Path) -> bool:
    return (root / ".git").exists() and shutil.which("git") is not None


def text_files(root: Path) -> list[Path]:
    """The checkout's text files (``git ls-files``, or every file outside ``.git``)."""
    if _is_git(root):
        rels = [r for r in _git(root, "ls-files", "-z").split("\0") if r]
        rels += [
            r
            for r in _git(root, "ls-files", "-z", "--others", "--exclude-standard").split("\0")
            if r
        ]
    else:
        rels = [p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()]
        rels = [r for r in rels if not r.startswith(".git/")]
    out = []
    for rel in sorted(set(rels)):
        path = root / rel
        if rel in SELF or path.is_symlink() or not path.is_file():
            continue
        if path.suffix not in TEXT_SUFFIXES:
            continue
        out.append(path)
    return out


def apply(root: Path, the_plan: Plan) -> list[Path]:
    """Move the modules, create the new packages and rewrite every text file; changed files."""
    old_modules = module_files(root)
    old_of_file = {path.resolve(): name for name, path in old_modules.items()}
    originals = {p: p.read_text(encoding="utf-8") for p in text_files(root) if _readable(p)}
    # 1. moves
    new_location: dict[Path, Path] = {}
    for m in the_plan.moves:
        src, dst = root / m.source, root / m.target
        dst.parent.mkdir(parents=True, exist_ok=True)
        if _is_git(root):
            _git(root, "mv", m.source, m.target)
        else:
            src.rename(dst)
        new_location[src.resolve()] = dst
    created = []
    for folder, doc in PACKAGE_DOCS.items():
        init = root / folder / "__init__.py"
        if (root / folder).is_dir() and not init.exists():
            init.write_text(f'"""{doc}"""\n', encoding="utf-8")
            created.append(init)
    for rel, body in MAIN_MODULES.items():
        path = root / rel
        if (path.parent / "__init__.py").exists() and not path.exists():
            path.write_text(body, encoding="utf-8")
            created.append(path)
    if created and _is_git(root):
        _git(root, "add", *(p.relative_to(root).as_posix() for p in created))
    # 2. rewrites
    changed = []
    limit = line_length(root)
    present = {m.target for m in MAPPING if (root / m.target).exists()}
    for old_path, text in originals.items():
        path = new_location.get(old_path.resolve(), old_path)
        if path.suffix == ".py":
            old_module = old_of_file.get(old_path.resolve())
            new_text = rewrite_python(
                text,
                old_module=old_module,
                old_is_package=old_path.name == "__init__.py",
                new_module=_new_name(old_module, the_plan.modules) if old_module else None,
                new_is_package=path.name == "__init__.py",
                the_plan=the_plan,
            )
            if new_text != text:
                new_text = wrap_long_prose(new_text, limit=limit)
        else:
            new_text = rewrite_text(text, the_plan=the_plan)
        if path == root / "README.md":
            new_text = rewrite_readme(new_text, readme_tree(present=present))
        if new_text != text:
            path.write_text(new_text, encoding="utf-8")
            changed.append(path)
    changed += created
    py = [str(p) for p in changed if p.suffix == ".py"]
    if py and the_plan.moves:
        # the moved imports sort differently; ruff (a test dependency) puts them in order
        subprocess.run(
            [sys.executable, "-m", "ruff", "check", "--select", "I", "--fix", "-q", *py],
            cwd=root,
            check=False,
        )
    return changed


def _readable(path: Path) -> bool:
    try:
        path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return False
    return True


# ------------------------------------------------------------------------ the report


@dataclass(frozen=True)
class Shape:
    """The numbers the re-layout is judged by."""

    modules_per_folder: dict[str, int]
    longest_function: tuple[str, int]
    """(``module:function``, lines)."""
    cycles: int


def shape(root: Path) -> Shape:
    """Modules per folder, the longest function and the import cycles of ``solver``/``explorer``."""
    files = module_files(root)
    per = Counter(
        p.parent.relative_to(root).as_posix() for p in files.values() if p.name != "__init__.py"
    )
    longest = ("", 0)
    for name, path in files.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > longest[1]:
                    longest = (f"{name}:{node.name}", n)
    return Shape(dict(sorted(per.items())), longest, count_cycles(import_edges(root)))


def _print_shape(label: str, s: Shape) -> None:
    folders = ", ".join(f"{k} {v}" for k, v in s.modules_per_folder.items())
    print(f"{label}: modules per folder: {folders}")
    print(f"{label}: longest function {s.longest_function[0]} ({s.longest_function[1]} lines)")
    print(f"{label}: import cycles {s.cycles}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=".", help="checkout to re-lay out (default: .)")
    parser.add_argument("--dry-run", action="store_true", help="print the plan, change nothing")
    args = parser.parse_args(argv)
    root = Path(args.root).resolve()
    if not (root / "solver" / "__init__.py").is_file():
        print(f"relayout: error: --root {root} is not a tyre-modal checkout", file=sys.stderr)
        return 2
    try:
        the_plan = plan(root)
    except RelayoutError as exc:
        print(f"relayout: error: {exc}", file=sys.stderr)
        return 1
    before = shape(root)
    for m in the_plan.moves:
        print(f"move {m.source} -> {m.target}")
    placed = [m for m in MAPPING if not (root / m.source).exists() and (root / m.target).exists()]
    absent = [m.source for m in MAPPING if not (root / m.source).exists() and m not in placed]
    if placed:
        print(f"{len(placed)} modules in place already")
    if absent:
        print("skipped (no such module here): " + ", ".join(absent))
    if args.dry_run:
        return 0
    changed = apply(root, the_plan)
    print(f"{len(the_plan.moves)} modules moved, {len(changed)} files written")
    _print_shape("before", before)
    _print_shape("after", shape(root))
    return 0


if __name__ == "__main__":
    sys.exit(main())
