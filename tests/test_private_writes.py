"""No code writes into another object's private state (issue #11): an assignment to
``obj._name``, ``obj._name[...]`` or ``a.b._name`` is allowed only on ``self`` or ``cls``."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _private_writes(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, text) of each assignment target that sets a private attribute of an object other
    than ``self``/``cls`` (directly or through a subscript)."""
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, ast.AugAssign | ast.AnnAssign):
            targets = [node.target]
        else:
            continue
        for t in targets:
            while isinstance(t, ast.Subscript):
                t = t.value
            if not (isinstance(t, ast.Attribute) and t.attr.startswith("_")):
                continue
            if t.attr.startswith("__"):
                continue
            owner = t.value
            if isinstance(owner, ast.Name) and owner.id in ("self", "cls"):
                continue
            bad.append((node.lineno, ast.unparse(t)))
    return bad


def test_the_check_sees_such_a_write():
    src = "rot._cache[key] = ops\nself.animation._arrow_key = None\nself._x = 1\nself._c[k] = 2\n"
    assert [text for _, text in _private_writes(ast.parse(src))] == [
        "rot._cache",
        "self.animation._arrow_key",
    ]


def test_no_module_writes_into_another_objects_private_state():
    found = []
    for folder in ("solver", "explorer"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            found += [f"{path.relative_to(ROOT)}:{n}: {t}" for n, t in _private_writes(tree)]
    assert not found, "\n".join(found)


def test_a_models_memo_builds_once_per_key():
    """RotatingModel.memo: what the transient keeps on a model instead of writing its _cache."""
    import numpy as np

    from tyremodal.solver.rolling.damping import Damping
    from tyremodal.solver.rolling.rotating import RotatingModel

    rot = RotatingModel(
        basis=None,
        speed=0.0,
        damping=Damping(),
        stiffness=np.eye(2),
        damping_matrix=np.zeros((2, 2)),
    )
    calls = []

    def build():
        calls.append(1)
        return object()

    first = rot.memo(("kind", b"a"), build)
    assert rot.memo(("kind", b"a"), build) is first and len(calls) == 1
    assert rot.memo(("kind", b"b"), build) is not first and len(calls) == 2
