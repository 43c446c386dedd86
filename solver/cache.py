"""On-disk cache of computed arrays (modal bases), keyed by a hash of every input.

Entries are ``.npz`` files in ``$TYREMODAL_CACHE`` (default ``~/.cache/tyremodal``). The key hashes
the caller's inputs *and* the source of the solver modules a basis depends on
(``BASIS_MODULES``), so a code change never serves stale physics.
Writes are atomic (temporary file + ``os.replace``); each entry stores a SHA-256 of its arrays, and
an entry that fails to load or to verify is reported, deleted and recomputed.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["cache_dir", "cache_key", "cached_arrays", "load_entry", "store_entry"]

log = logging.getLogger(__name__)

_CHECKSUM = "__sha256__"


def cache_dir() -> Path:
    """The cache folder (created on demand)."""
    env = os.environ.get("TYREMODAL_CACHE")
    path = Path(env) if env else Path.home() / ".cache" / "tyremodal"
    path.mkdir(parents=True, exist_ok=True)
    return path


# the modules whose code decides a cached modal basis (the responses computed from a basis are
# never cached, so their modules stay out of the key and editing them keeps the cache)
BASIS_MODULES = (
    "assembly",
    "cache",
    "contact",
    "convection",
    "elasticity",
    "equilibrium",
    "foundation",
    "mesh",
    "model",
    "modes",
    "pipeline",
    "presets",
    "pressure",
    "shape1d",
)


def _source_hash() -> str:
    h = hashlib.sha256()
    folder = Path(__file__).resolve().parent
    for name in BASIS_MODULES:
        f = folder / f"{name}.py"
        h.update(name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def cache_key(**inputs: Any) -> str:
    """SHA-256 of the JSON of ``inputs`` (sorted keys) and of the basis modules' source."""
    text = json.dumps(inputs, sort_keys=True, default=repr)
    return hashlib.sha256((text + _source_hash()).encode()).hexdigest()[:32]


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(k.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def store_entry(key: str, arrays: dict[str, np.ndarray]) -> Path:
    """Write an entry atomically; returns its path."""
    folder = cache_dir()
    target = folder / f"{key}.npz"
    payload = dict(arrays)
    payload[_CHECKSUM] = np.array(_digest(arrays))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{key}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **payload)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def load_entry(key: str) -> dict[str, np.ndarray] | None:
    """The entry's arrays, or None if absent or corrupt (a corrupt entry is deleted)."""
    path = cache_dir() / f"{key}.npz"
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        stored = str(arrays.pop(_CHECKSUM))
        if stored != _digest(arrays):
            raise ValueError("checksum mismatch")
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        log.warning("cache entry %s is corrupt (%s): recomputing", path.name, exc)
        path.unlink(missing_ok=True)
        return None
    return arrays


def cached_arrays(
    key: str, compute: Callable[[], dict[str, np.ndarray]], *, use_cache: bool = True
) -> tuple[dict[str, np.ndarray], bool]:
    """Arrays from the cache, or computed and stored. Returns (arrays, hit)."""
    if use_cache:
        hit = load_entry(key)
        if hit is not None:
            return hit, True
    arrays = compute()
    if use_cache:
        store_entry(key, arrays)
    return arrays, False
