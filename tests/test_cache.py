"""The disk cache cannot serve stale physics: source-wide key, stored keys, orphans, fallbacks."""

from __future__ import annotations

import logging
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal import solver
from tyremodal.solver import cache
from tyremodal.solver.cache import (
    STALE_TEMPORARY_SECONDS,
    cache_dir,
    cache_key,
    cached_arrays,
    load_entry,
    source_hash,
    store_entry,
)
from tyremodal.solver.pipeline import modal_basis

PACKAGE = Path(solver.__file__).resolve().parent


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("TYREMODAL_CACHE", str(folder))
    monkeypatch.setattr(cache, "_warned", set())
    return folder


def test_key_covers_every_solver_module(tmp_path):
    copy = tmp_path / "solver"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    base = source_hash(copy, version="0.1.0")
    assert base == source_hash(PACKAGE, version="0.1.0")  # the copy hashes like the package
    # every module of the code (solver/assets holds data and a generator script beside it)
    modules = sorted(m for m in copy.rglob("*.py") if m.relative_to(copy).parts[0] != "assets")
    # the modules the old hand-kept list left out are among them
    assert {"cyclic.py", "eigensolvers.py", "mirror.py", "spectrum.py", "threads.py"} <= {
        m.name for m in modules
    }
    for m in modules:
        original = m.read_bytes()
        m.write_bytes(original + b"\n# edited\n")
        assert source_hash(copy, version="0.1.0") != base, m.name
        m.write_bytes(original)
    (copy / "new_module.py").write_text("X = 1\n")
    assert source_hash(copy, version="0.1.0") != base
    (copy / "new_module.py").unlink()
    assert source_hash(copy, version="0.1.1") != base
    assert source_hash(copy, version="0.1.0") == base


def test_real_key_uses_the_package_hash(monkeypatch):
    k0 = cache_key(a=1)
    monkeypatch.setattr(cache, "source_hash", lambda: "edited source")
    assert cache_key(a=1) != k0


def test_entry_copied_under_another_key_is_not_served(private_cache):
    a = modal_basis("seed-ring", n_modes=8)
    b = modal_basis("seed-ring", n_modes=12)
    assert not a.info["cache_hit"] and not b.info["cache_hit"]
    entries = {p.stat().st_mtime_ns: p for p in private_cache.glob("*.npz")}
    first, second = (entries[k] for k in sorted(entries))
    shutil.copyfile(first, second)  # the 8-mode entry now sits under the 12-mode key
    c = modal_basis("seed-ring", n_modes=12)
    assert not c.info["cache_hit"]
    assert c.nmodes == 12
    assert_allclose(c.omega, b.omega, rtol=1e-10)
    assert modal_basis("seed-ring", n_modes=12).info["cache_hit"]  # rewritten under its own key


def test_stale_temporary_is_removed_and_a_fresh_one_kept(private_cache):
    folder = cache_dir()
    orphan = folder / ".0123abcd.k1l2m3.tmp"  # what a writer killed by SIGKILL leaves
    orphan.write_bytes(b"partial")
    old = time.time() - STALE_TEMPORARY_SECONDS - 10
    os.utime(orphan, (old, old))
    live = folder / ".4567efgh.n4o5p6.tmp"  # a writer still busy
    live.write_bytes(b"partial")
    store_entry("somekey", {"x": np.arange(3.0)})
    assert not orphan.exists()
    assert live.exists()
    os.utime(live, (old, old))
    assert load_entry("somekey") is not None  # reading cleans too
    assert not live.exists()


def _compute():
    return {"x": np.arange(4.0)}


def _one_warning(caplog):
    recs = [r for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(recs) == 1, [r.getMessage() for r in recs]
    return recs[0].getMessage()


def test_entry_replaced_by_a_directory_falls_back(private_cache, caplog):
    (cache_dir() / "k.npz").mkdir()
    with caplog.at_level(logging.WARNING, logger="tyremodal.solver.cache"):
        arrays, hit = cached_arrays("k", _compute)
        _, hit2 = cached_arrays("k", _compute)
    assert not hit and not hit2
    assert_allclose(arrays["x"], np.arange(4.0), rtol=0)
    assert "is not a file" in _one_warning(caplog)


def test_cache_pointing_at_a_file_falls_back(tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(cache, "_warned", set())
    f = tmp_path / "a-file"
    f.write_text("not a folder")
    monkeypatch.setenv("TYREMODAL_CACHE", str(f))
    with caplog.at_level(logging.WARNING, logger="tyremodal.solver.cache"):
        _, hit = cached_arrays("k", _compute)
        _, hit = cached_arrays("k", _compute)
    assert not hit
    assert f"{f} is a file, not a folder" in _one_warning(caplog)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_unwritable_cache_falls_back(tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(cache, "_warned", set())
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    monkeypatch.setenv("TYREMODAL_CACHE", str(ro))
    try:
        with caplog.at_level(logging.WARNING, logger="tyremodal.solver.cache"):
            _, hit = cached_arrays("k", _compute)
            _, hit = cached_arrays("k", _compute)
    finally:
        ro.chmod(0o700)
    assert not hit
    assert "not writable" in _one_warning(caplog)


def test_unwritable_cache_falls_back_even_for_root(tmp_path, monkeypatch, caplog):
    """Without relying on permissions: the temporary file cannot be created."""
    monkeypatch.setattr(cache, "_warned", set())
    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path / "c"))

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(cache.tempfile, "mkstemp", refuse)
    with caplog.at_level(logging.WARNING, logger="tyremodal.solver.cache"):
        arrays, hit = cached_arrays("k", _compute)
        cached_arrays("k", _compute)
    assert not hit and arrays["x"].size == 4
    assert "cannot be written" in _one_warning(caplog)


def test_xdg_cache_home_is_followed(tmp_path, monkeypatch):
    monkeypatch.delenv("TYREMODAL_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "tyremodal"
    assert cache_dir().is_dir()
    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path / "own"))
    assert cache_dir() == tmp_path / "own"  # the explicit setting wins
