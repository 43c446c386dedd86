"""On-disk cache of computed arrays (modal bases), keyed by a hash of every input.

Entries are ``.npz`` files in ``$TYREMODAL_CACHE``, else ``$XDG_CACHE_HOME/tyremodal``, else
``~/.cache/tyremodal``. The key hashes the caller's inputs *and* the source of the whole ``solver``
package (every ``.py`` file, by sorted relative path, plus the package version), so a code change
anywhere in the physics never serves stale results.

Each entry stores its own key and a SHA-256 of its arrays; an entry whose key differs from the
requested one (a file copied or renamed) or that fails to load or to verify is reported, deleted
and recomputed. Writes are atomic (temporary file + ``os.replace``); temporaries orphaned by a
killed writer are removed once they are older than :data:`STALE_TEMPORARY_SECONDS`. A cache that
cannot be used at all (the folder is a file or unwritable, an entry is a directory) never stops a
computation: the result is computed, not stored, and one warning says why.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
import time
import zipfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "STALE_TEMPORARY_SECONDS",
    "CacheUnavailableError",
    "cache_dir",
    "cache_key",
    "cached_arrays",
    "load_entry",
    "remove_stale_temporaries",
    "source_hash",
    "store_entry",
]

log = logging.getLogger(__name__)

_CHECKSUM = "__sha256__"
_KEY = "__key__"

#: age (s) after which a ``.KEY.xxxx.tmp`` file is taken as orphaned by a killed writer
STALE_TEMPORARY_SECONDS = 300.0

_PACKAGE = Path(__file__).resolve().parent


class CacheUnavailableError(OSError):
    """The cache folder or an entry's place cannot be used (a file, a directory, no permission)."""


def cache_dir() -> Path:
    """The cache folder, created on demand.

    Raises
    ------
    CacheUnavailableError
        When the folder cannot be created or written (``TYREMODAL_CACHE`` names a file, or a place
        without write permission).
    """
    env = os.environ.get("TYREMODAL_CACHE")
    xdg = os.environ.get("XDG_CACHE_HOME")
    if env:
        path = Path(env)
    elif xdg:
        path = Path(xdg) / "tyremodal"
    else:
        path = Path.home() / ".cache" / "tyremodal"
    if path.exists() and not path.is_dir():
        raise CacheUnavailableError(f"cache folder {path} is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CacheUnavailableError(f"cache folder {path} cannot be created: {exc}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise CacheUnavailableError(f"cache folder {path} is not writable")
    return path


def source_hash(folder: Path = _PACKAGE, *, version: str | None = None) -> str:
    """SHA-256 over every ``.py`` file below ``folder`` (sorted relative paths and contents) and the
    package version; the real package's hash is computed once per process."""
    if version is None:
        from . import __version__ as version
    if folder == _PACKAGE:
        return _package_hash(version)
    return _hash_tree(folder, version)


@lru_cache(maxsize=4)
def _package_hash(version: str) -> str:
    return _hash_tree(_PACKAGE, version)


def _hash_tree(folder: Path, version: str) -> str:
    h = hashlib.sha256()
    h.update(f"version={version}\0".encode())
    files = [f for f in folder.rglob("*.py") if f.relative_to(folder).parts[0] != "assets"]
    for f in sorted(files, key=lambda p: p.relative_to(folder).as_posix()):
        # the code only: solver/assets (the presets, shipped as package data) holds a generator
        # script beside its data, which is no part of the computation
        data = f.read_bytes()
        h.update(f"{f.relative_to(folder).as_posix()}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()


def cache_key(**inputs: Any) -> str:
    """SHA-256 of the JSON of ``inputs`` (sorted keys) and of the solver package's source."""
    text = json.dumps(inputs, sort_keys=True, default=repr)
    return hashlib.sha256((text + source_hash()).encode()).hexdigest()[:32]


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(k.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def remove_stale_temporaries(folder: Path, *, older_than: float = STALE_TEMPORARY_SECONDS) -> int:
    """Delete ``.*.tmp`` files in ``folder`` last modified more than ``older_than`` s ago.

    A writer killed by SIGKILL cannot remove its temporary; a live writer touches its file
    continuously, so a file that old is an orphan. Returns how many were removed.
    """
    now = time.time()
    removed = 0
    for f in folder.glob(".*.tmp"):
        try:
            if f.is_file() and now - f.stat().st_mtime > older_than:
                f.unlink()
                removed += 1
        except FileNotFoundError:  # another process removed it first
            continue
    if removed:
        log.info("cache: removed %d orphaned temporary file(s) in %s", removed, folder)
    return removed


def store_entry(key: str, arrays: dict[str, np.ndarray]) -> Path:
    """Write an entry atomically (with its key and checksum); returns its path.

    Raises
    ------
    CacheUnavailableError
        When the folder or the entry's place cannot be written.
    """
    folder = cache_dir()
    remove_stale_temporaries(folder)
    target = folder / f"{key}.npz"
    if target.exists() and not target.is_file():
        raise CacheUnavailableError(f"cache entry {target} is not a file")
    payload = dict(arrays)
    payload[_CHECKSUM] = np.array(_digest(arrays))
    payload[_KEY] = np.array(key)
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{key}.", suffix=".tmp")
    except OSError as exc:
        raise CacheUnavailableError(f"cache folder {folder} cannot be written: {exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **payload)
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise CacheUnavailableError(f"cache entry {target} cannot be written: {exc}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def load_entry(key: str) -> dict[str, np.ndarray] | None:
    """The entry's arrays, or None if absent, corrupt or stored under another key (such an entry
    is deleted).

    Raises
    ------
    CacheUnavailableError
        When the folder cannot be used or the entry's place is not a file.
    """
    folder = cache_dir()
    remove_stale_temporaries(folder)
    path = folder / f"{key}.npz"
    if not path.exists():
        return None
    if not path.is_file():
        raise CacheUnavailableError(f"cache entry {path} is not a file")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        stored = str(arrays.pop(_CHECKSUM))
        stored_key = str(arrays.pop(_KEY, ""))
        if stored_key != key:
            raise ValueError(f"it was stored under key {stored_key or '(none)'!r}")
        if stored != _digest(arrays):
            raise ValueError("checksum mismatch")
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        log.warning("cache entry %s is not valid (%s): recomputing", path.name, exc)
        path.unlink(missing_ok=True)
        return None
    return arrays


_warned: set[str] = set()


def _warn_once(exc: CacheUnavailableError) -> None:
    text = str(exc)
    if text not in _warned:
        _warned.add(text)
        log.warning("%s: computing without the cache", text)


def cached_arrays(
    key: str, compute: Callable[[], dict[str, np.ndarray]], *, use_cache: bool = True
) -> tuple[dict[str, np.ndarray], bool]:
    """Arrays from the cache, or computed and stored. Returns (arrays, hit).

    A cache that cannot be used (:class:`CacheUnavailableError`) gives one warning per process and
    cause; the arrays are then computed and not stored.
    """
    if use_cache:
        try:
            hit = load_entry(key)
        except CacheUnavailableError as exc:
            _warn_once(exc)
            return compute(), False
        if hit is not None:
            return hit, True
    arrays = compute()
    if use_cache:
        try:
            store_entry(key, arrays)
        except CacheUnavailableError as exc:
            _warn_once(exc)
    return arrays, False
