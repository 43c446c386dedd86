"""A regular (non-editable) install works: the wheel ships the presets and the CLI runs from it."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

from importgraph import import_name  # noqa: E402


def _clean_env(tmp_path: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("TYREMODAL_", "PYTHON"))}
    env["TYREMODAL_CACHE"] = str(tmp_path / "cache")
    return env


def _copy_checkout(tmp_path: Path) -> Path:
    """A copy of the checkout (symlinks kept): builds then leave nothing in the real one."""
    src = tmp_path / "src"
    shutil.copytree(
        ROOT,
        src,
        symlinks=True,
        ignore=shutil.ignore_patterns(
            ".git", "build", "*.egg-info", "__pycache__", ".*_cache", "artifacts"
        ),
    )
    return src


def _venv_with(venv: Path, *target: str) -> Path:
    """A fresh venv at ``venv`` on the system site-packages (the deps) with ``pip install
    --no-deps --ignore-installed *target`` into it, so that its own copy shadows any editable
    install of the checkout; returns its python."""
    subprocess.run(
        [sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)],
        check=True,
        timeout=300,
    )
    py = venv / "bin" / "python"
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps",
         "--ignore-installed", "-q", *target],
        check=True,
        capture_output=True,
        text=True,
        timeout=600,
    )  # fmt: skip
    return py


@pytest.mark.slow
def test_wheel_installs_into_a_fresh_venv_and_runs(tmp_path):
    src = _copy_checkout(tmp_path)
    wheels = tmp_path / "wheels"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q", "-w", str(wheels)],
        check=True,
        capture_output=True,
        text=True,
        timeout=600,
    )
    (wheel,) = wheels.glob("tyre_modal-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    solver_dir = import_name("solver", ROOT).replace(".", "/")  # tyremodal/solver in the wheel
    for preset in ("seed-ring", "tyre-ring", "seed-torus"):
        assert f"{solver_dir}/assets/models/{preset}.toml" in names
    # the deps come from the system site-packages; the wheel goes into the venv itself, so
    # that the venv's own copy shadows any editable install of the checkout
    venv = tmp_path / "venv"
    py = _venv_with(venv, str(wheel))
    S, E = import_name("solver", ROOT), import_name("explorer", ROOT)
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    env = _clean_env(tmp_path)
    where = subprocess.run(
        [str(py), "-c", f"import {S}, {E}, {S}.presets as p; "
         f"print({S}.__file__); print({E}.__file__); print(p.assets_dir())"],
        cwd=outside, env=env, capture_output=True, text=True, check=True, timeout=120,
    )  # fmt: skip
    paths = where.stdout.split()
    for path in paths:
        assert Path(path).resolve().is_relative_to(venv.resolve()), paths  # not the checkout
    run = subprocess.run(
        [str(venv / "bin" / "tyremodal"), "modes", "tyre-ring", "--modes", "12", "--json"],
        cwd=outside,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["model"] == "tyre-ring" and len(out["frequencies_hz"]) == 12
    # cross-method: the same basis as the checkout's own code
    from tyremodal.solver.pipeline import modal_basis

    ref = modal_basis("tyre-ring", n_modes=12, use_cache=False)
    assert out["frequencies_hz"] == pytest.approx(list(ref.frequencies_hz), rel=1e-9)


@pytest.mark.slow
def test_editable_install_finds_the_presets_of_its_checkout(tmp_path):
    src = _copy_checkout(tmp_path)
    py = _venv_with(tmp_path / "venv", "-e", str(src))
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    where = subprocess.run(
        [str(py), "-c", "import tyremodal.solver.presets as p; print(p.assets_dir()); "
         "print(' '.join(p.list_presets()))"],
        cwd=outside, env=_clean_env(tmp_path), capture_output=True, text=True, check=True,
        timeout=120,
    )  # fmt: skip
    folder, names = where.stdout.splitlines()
    assert Path(folder).resolve() == (src / "assets").resolve()
    assert {"seed-ring", "tyre-ring", "seed-torus"} <= set(names.split())


def test_cholespy_is_optional(monkeypatch, caplog):
    """Without the ``bench`` extra the cholespy method falls back to splu with one warning."""
    import logging

    from numpy.testing import assert_allclose

    from tyremodal.solver.eigen.modes import compute_modes
    from tyremodal.solver.fe.model import build_model
    from tyremodal.solver.presets import load_preset
    from tyremodal.solver.static.equilibrium import solve_inflation

    fe = build_model(load_preset("tyre-ring").with_options(circumferential_elements=40))
    state = solve_inflation(fe)
    ref = compute_modes(fe, state, n_modes=8, method="splu")
    monkeypatch.setitem(sys.modules, "cholespy", None)  # import cholespy -> ImportError
    with caplog.at_level(logging.WARNING, logger="tyremodal.solver.eigen.eigensolvers"):
        got = compute_modes(fe, state, n_modes=8, method="cholespy")
    assert any("bench" in r.getMessage() for r in caplog.records)
    assert_allclose(got.omega, ref.omega, rtol=1e-9)  # cross-method: the splu result
