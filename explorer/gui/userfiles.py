"""Models and road profiles a browser client may use, without ever naming a server path.

The explorer's websocket is untrusted input. A client chooses a model or a road CSV by a
*catalogue name*, never by a path:

* the shipped presets (``tyre-ring``), and the shipped mesh presets of ``assets/presets``
  (``passenger-205-55r16``: an imported section, :func:`shipped_mesh_presets`);
* files the client uploaded through viser's upload button (``upload: NAME``), parsed in memory
  with a size limit (:data:`MAX_UPLOAD_BYTES`), no file written;
* files of a directory named by whoever starts the server (``tyremodal explore --user-dir DIR``),
  listed by name (``dir: NAME``) and opened strictly inside DIR (:class:`UserDir`: no
  separators, no ``..``, no hidden names, no symbolic links, regular files only).

A mesh preset (``kind = "mesh"``) of the user directory names its mesh deck (``mesh.mesh_file``):
that name is resolved strictly inside the directory (:meth:`UserDir.mesh_path`: a relative
path, no ``..``, no hidden part, no link anywhere on the way, a regular file of at most
:data:`MAX_MESH_BYTES`), never against the package's assets or anywhere else on the server; an
uploaded preset (held in memory) cannot name a mesh at all.
"""

from __future__ import annotations

import dataclasses
import os
import stat
import threading
import tomllib
from pathlib import Path, PurePosixPath

from tyremodal.solver.presets import (
    PresetError,
    assets_dir,
    list_presets,
    load_preset,
    preset_from_text,
)
from tyremodal.solver.transient.road_profiles import RoadProfile, profile_from_csv_text

__all__ = [
    "DIR_PREFIX",
    "MAX_MESH_BYTES",
    "MAX_UPLOAD_BYTES",
    "SERVER_PREFIX",
    "UPLOAD_PREFIX",
    "Catalogue",
    "UserDir",
    "UserFileError",
    "decode_upload",
    "shipped_mesh_presets",
]

MAX_UPLOAD_BYTES = 1_000_000
"""Largest uploaded or user-directory file (bytes): a preset is ~2 kB, a 10 km road CSV at 1 cm
spacing ~20 MB is beyond what the GUI's transient runs anyway; 1 MB holds 50,000 (x, h) rows."""

MAX_MESH_BYTES = 50_000_000
"""Largest mesh deck of a user-directory mesh preset (bytes): the shipped 205/55 R16 section is
13 kB; a 3D deck of 50 MB has some 10⁶ nodes, far beyond what the server's memory estimate
admits (:func:`tyremodal.solver.memory.check_fits`), so nothing larger is ever read."""

UPLOAD_PREFIX = "upload: "
DIR_PREFIX = "dir: "
SERVER_PREFIX = "file: "
MAX_CATALOGUE = 32
"""Uploads kept per kind (the oldest is forgotten first)."""


class UserFileError(ValueError):
    """A user file or catalogue name that cannot be used (the message says why)."""


def _check_name(name: str) -> str:
    """A bare file name: no directory part, no ``..``, not hidden, printable, ≤ 128 chars."""
    if (
        not isinstance(name, str)
        or not name
        or len(name) > 128
        or name != os.path.basename(name)
        or "/" in name
        or "\\" in name
        or name.startswith(".")
        or not name.isprintable()
    ):
        raise UserFileError(f"file name {name!r} refused: a bare file name is required")
    return name


def decode_upload(name: str, content: bytes, *, suffix: str, limit: int = MAX_UPLOAD_BYTES) -> str:
    """The UTF-8 text of an uploaded file, after checking its name, suffix and size.

    Raises
    ------
    UserFileError
        Size above ``limit`` bytes, another suffix, or not UTF-8 text.
    """
    _check_name(name)
    if not name.lower().endswith(suffix):
        raise UserFileError(f"{name}: a {suffix} file is required")
    if len(content) > limit:
        raise UserFileError(f"{name}: {len(content):,} bytes refused: the limit is {limit:,} bytes")
    try:
        return bytes(content).decode("utf-8")
    except UnicodeDecodeError:
        raise UserFileError(f"{name}: not UTF-8 text") from None


class UserDir:
    """Files of one directory, opened strictly inside it.

    Parameters
    ----------
    root : path
        The directory (named on the server's command line, not by a client).
    limit : int
        Largest file read (bytes).
    """

    def __init__(self, root: str | os.PathLike, *, limit: int = MAX_UPLOAD_BYTES) -> None:
        path = Path(root)
        if not path.is_dir():
            raise UserFileError(f"--user-dir {root}: not a directory")
        self.root = path.resolve()
        self.limit = int(limit)

    def names(self, suffix: str) -> list[str]:
        """Regular, non-hidden, non-link files of the directory ending in ``suffix``."""
        out = []
        with os.scandir(self.root) as it:
            for e in it:
                if (
                    not e.name.startswith(".")
                    and e.name.lower().endswith(suffix)
                    and not e.is_symlink()
                    and e.is_file(follow_symlinks=False)
                ):
                    out.append(e.name)
        return sorted(out)

    def read_text(self, name: str, *, suffix: str) -> str:
        """The text of file ``name`` of the directory (UTF-8, at most ``limit`` bytes).

        The name must be one of :meth:`names`; the file is opened without following a link
        (``O_NOFOLLOW``) and must be a regular file whose real path is inside the directory.
        """
        _check_name(name)
        if name not in self.names(suffix):
            raise UserFileError(f"{name!r} is not a {suffix} file of the user directory")
        path = self.root / name
        if path.resolve().parent != self.root:
            raise UserFileError(f"{name!r} is not inside the user directory")
        flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0)
        try:
            fd = os.open(path, flags)
        except OSError as exc:
            raise UserFileError(f"{name}: cannot be opened ({exc.strerror})") from None
        with os.fdopen(fd, "rb") as fh:
            st = os.fstat(fh.fileno())
            if not stat.S_ISREG(st.st_mode):
                raise UserFileError(f"{name}: not a regular file")
            if st.st_size > self.limit:
                raise UserFileError(
                    f"{name}: {st.st_size:,} bytes refused: the limit is {self.limit:,} bytes"
                )
            data = fh.read(self.limit + 1)
        return decode_upload(name, data, suffix=suffix, limit=self.limit)

    def mesh_path(self, text: str, *, preset: str) -> Path:
        """The mesh deck a user-directory preset names (``mesh.mesh_file``), strictly inside.

        Parameters
        ----------
        text : str
            The preset's ``mesh.mesh_file``: a relative path with ``/`` separators.
        preset : str
            The preset's catalogue name (for the messages).

        Raises
        ------
        UserFileError
            An absolute path, a ``..``, hidden or empty part, a backslash, a link anywhere on
            the way, a path outside the directory, not a regular file, or more than
            :data:`MAX_MESH_BYTES`; the message names the preset and the field.
        """
        where = f"{preset}: field mesh.mesh_file = {text!r}"
        rel = PurePosixPath(text)
        if (
            not text
            or "\\" in text
            or not text.isprintable()
            or rel.is_absolute()
            or Path(text).is_absolute()
        ):
            raise UserFileError(
                f"{where} refused: a mesh preset of the user directory names its mesh by a "
                "relative path inside that directory"
            )
        if any(part in ("", ".", "..") or part.startswith(".") for part in text.split("/")):
            raise UserFileError(
                f"{where} refused: the path must stay inside the user directory (no '..', no "
                "hidden or empty parts)"
            )
        path = self.root
        for part in rel.parts:
            path = path / part
            if path.is_symlink():
                raise UserFileError(f"{where} refused: {part!r} is a symbolic link")
        try:
            st = os.lstat(path)
        except OSError:
            raise UserFileError(f"{where}: no such file in the user directory") from None
        if not stat.S_ISREG(st.st_mode):
            raise UserFileError(f"{where}: not a regular file")
        if not path.resolve().is_relative_to(self.root):
            raise UserFileError(f"{where} refused: it is not inside the user directory")
        if st.st_size > MAX_MESH_BYTES:
            raise UserFileError(
                f"{where}: {st.st_size:,} bytes refused: the limit is {MAX_MESH_BYTES:,} bytes"
            )
        return path


def shipped_mesh_presets() -> list[str]:
    """Names of the mesh presets (``kind = "mesh"``) shipped in ``assets/presets``: offered by
    name like the shipped models, though not among :func:`tyremodal.solver.presets.list_presets`
    (the commands take them by path)."""
    return sorted(p.stem for p in (assets_dir() / "presets").glob("*.toml"))


def _mesh_file_of(text: str) -> str | None:
    """``mesh.mesh_file`` of a preset text whose ``model.kind`` is "mesh" or "plane-mesh"; None
    otherwise (also for a text that is not TOML: the preset parser then says what is wrong
    with it)."""
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError:
        return None
    model, mesh = data.get("model"), data.get("mesh")
    if not isinstance(model, dict) or model.get("kind") not in ("mesh", "plane-mesh"):
        return None
    value = mesh.get("mesh_file") if isinstance(mesh, dict) else None
    return value if isinstance(value, str) else None


class Catalogue:
    """The models and road profiles a client can choose, by name (thread-safe).

    Parameters
    ----------
    user_dir : UserDir, optional
        The server's user directory (``--user-dir``); None: none.
    """

    def __init__(self, *, user_dir: UserDir | None = None) -> None:
        self.user_dir = user_dir
        self._lock = threading.Lock()
        self._presets: dict[str, object] = {}
        self._roads: dict[str, RoadProfile] = {}

    # ------------------------------------------------------------------ models
    def model_names(self) -> list[str]:
        """Shipped presets and mesh presets, then uploads, then the user directory's ``.toml``
        files."""
        with self._lock:
            uploads = list(self._presets)
        local = [DIR_PREFIX + n for n in self.user_dir.names(".toml")] if self.user_dir else []
        return [*list_presets(), *shipped_mesh_presets(), *uploads, *local]

    def preset(self, name: str):
        """The preset of catalogue name ``name`` (raises PresetError / UserFileError)."""
        if not isinstance(name, str):
            raise UserFileError(f"model {name!r} refused: choose one of the listed models")
        if name.startswith((UPLOAD_PREFIX, SERVER_PREFIX)):
            with self._lock:
                if name in self._presets:
                    return self._presets[name]
            raise UserFileError(f"model {name!r} is not an uploaded preset (upload it again)")
        if name.startswith(DIR_PREFIX):
            if self.user_dir is None:
                raise UserFileError("no user directory: start the server with --user-dir DIR")
            fname = name[len(DIR_PREFIX) :]
            text = self.user_dir.read_text(fname, suffix=".toml")
            mesh_file = _mesh_file_of(text)
            if mesh_file is None:
                return preset_from_text(text, source=name)
            return self._dir_mesh_preset(name, fname, text, mesh_file)
        if name in shipped_mesh_presets():
            return load_preset(assets_dir() / "presets" / f"{name}.toml")
        if name not in list_presets():
            raise PresetError(
                f"model {name!r} refused: choose one of {', '.join(self.model_names())}"
            )
        return load_preset(name)

    def _dir_mesh_preset(self, name: str, fname: str, text: str, mesh_file: str):
        """A mesh preset of the user directory: its mesh checked strictly inside the directory
        (:meth:`UserDir.mesh_path`), then the checked text parsed as the file it is (the mesh
        is resolved against the directory); messages name ``dir: NAME``, not server paths."""
        self.user_dir.mesh_path(mesh_file, preset=name)
        path = self.user_dir.root / fname
        try:
            preset = preset_from_text(text, source=str(path))
        except PresetError as exc:
            msg = str(exc).replace(str(path), name).replace(str(self.user_dir.root) + os.sep, "")
            raise PresetError(msg) from None
        return dataclasses.replace(preset, source=name)

    def add_server_preset(self, path: str | os.PathLike) -> str:
        """A preset file named by whoever starts the server (the command line's MODEL); it is
        read once, here, and listed as ``file: NAME``."""
        preset = load_preset(path)
        name = SERVER_PREFIX + Path(path).name
        with self._lock:
            self._presets[name] = preset
        return name

    def add_preset_upload(self, filename: str, content: bytes) -> str:
        """Parse an uploaded ``.toml`` in memory; its catalogue name."""
        text = decode_upload(filename, content, suffix=".toml")
        name = UPLOAD_PREFIX + filename
        preset = preset_from_text(text, source=name)
        with self._lock:
            self._presets.pop(name, None)
            self._presets[name] = preset
            while len(self._presets) > MAX_CATALOGUE:
                self._presets.pop(next(iter(self._presets)))
        return name

    # ------------------------------------------------------------------ roads
    def road_names(self) -> list[str]:
        """Uploaded road CSVs, then the user directory's ``.csv`` files."""
        with self._lock:
            uploads = list(self._roads)
        local = [DIR_PREFIX + n for n in self.user_dir.names(".csv")] if self.user_dir else []
        return [*uploads, *local]

    def road(self, name: str) -> RoadProfile:
        """The road profile of catalogue name ``name``."""
        if isinstance(name, str) and name.startswith(UPLOAD_PREFIX):
            with self._lock:
                if name in self._roads:
                    return self._roads[name]
        elif isinstance(name, str) and name.startswith(DIR_PREFIX) and self.user_dir is not None:
            fname = name[len(DIR_PREFIX) :]
            text = self.user_dir.read_text(fname, suffix=".csv")
            return profile_from_csv_text(text, name=fname, where=name)
        raise UserFileError(
            f"road file {name!r} refused: upload a .csv first"
            + (" or choose a file of the user directory" if self.user_dir else "")
        )

    def add_road_upload(self, filename: str, content: bytes) -> str:
        """Parse an uploaded road ``.csv`` in memory; its catalogue name."""
        text = decode_upload(filename, content, suffix=".csv")
        name = UPLOAD_PREFIX + filename
        profile = profile_from_csv_text(text, name=filename, where=name)
        with self._lock:
            self._roads.pop(name, None)
            self._roads[name] = profile
            while len(self._roads) > MAX_CATALOGUE:
                self._roads.pop(next(iter(self._roads)))
        return name
