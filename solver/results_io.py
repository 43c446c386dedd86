"""Saving, loading and tabulating results: one npz format and one CSV writer for every result.

A result class (``CampbellResult``, ``FRFResult``, ``DispersionResult``, ``TransientResult``,
``ComplexModes``, ``Equilibrium``) derives from :class:`SavedResult` and gets

- ``save(path)`` / ``cls.load(path)``: an ``.npz`` file holding every field of the dataclass
  (the list comes from :func:`dataclasses.fields`, never written by hand). Arrays are stored as
  they are (each top-level array field under its own name, so ``np.load(path)["magnitude"]``
  works in any tool); everything else (numbers, strings, None, tuples, dicts, nested
  dataclasses such as a ``StabilityReport``, sparse matrices, plain objects such as a
  ``ModalHistory``) is described in a JSON manifest (``__manifest__``) whose nested arrays point
  to further entries of the file. Floats in the manifest are written by ``repr``, which reads
  back to the same double, so the round trip is exact. The file is read with
  ``allow_pickle=False`` and only classes of the solver package are rebuilt (named relative to
it); a file of
  another result type is refused (:class:`ResultFileError`, naming both types).
- ``to_csv(path)``: the table of :meth:`SavedResult.csv_columns` (one column per quantity, the
  unit in the header name, e.g. ``frequency_hz``, ``hub_force_y_n``).
- ``with_context(**items)``: a copy with JSON-ready provenance (model name, radii, options of
  the command that produced it) that ``to_dict`` prints around the result's own fields.

``context`` is a dataclass field of each result (a dict, empty by default), so it is saved and
loaded with the rest.
"""

from __future__ import annotations

import abc
import csv
import dataclasses
import importlib
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import scipy.sparse as sp

__all__ = [
    "FORMAT_VERSION",
    "ResultFileError",
    "SavedResult",
    "ordered_dict",
    "read_result",
    "write_csv",
    "write_result",
]

FORMAT_VERSION = 1
"""Version of the npz layout written by :func:`write_result`."""

_MANIFEST = "__manifest__"
_PACKAGE = __name__.rpartition(".")[0]
"""The solver package's import name ("solver", or its name inside a namespace): class names in
a file are relative to it, so files survive a rename of the package and name only its classes."""


class ResultFileError(ValueError):
    """A file that is not a saved result of the requested type (the message names the file and
    what it holds)."""


def _type_name(cls: type) -> str:
    """``module:qualname`` of a solver class, the module relative to the solver package."""
    module = cls.__module__
    if not module.startswith(_PACKAGE + "."):
        raise TypeError(f"{module}.{cls.__qualname__} is not a class of the solver")
    return f"{module[len(_PACKAGE) + 1 :]}:{cls.__qualname__}"


def _resolve(name: str, path: str) -> type:
    """The solver class ``module:qualname`` (module relative to the solver package)."""
    module, _, qual = name.partition(":")
    parts = module.split(".")
    if not qual or not all(p.isidentifier() for p in parts + qual.split(".")):
        raise ResultFileError(f"{path}: refers to {name!r}, which is not a class of the solver")
    try:
        obj = importlib.import_module(f"{_PACKAGE}.{module}")
    except ImportError:
        raise ResultFileError(
            f"{path}: refers to {name!r}, which this version does not have"
        ) from None
    for part in qual.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            raise ResultFileError(f"{path}: refers to {name!r}, which this version does not have")
    if not isinstance(obj, type):
        raise ResultFileError(f"{path}: refers to {name!r}, which is not a class")
    return obj


def _names_class(name: str, cls: type, path: str) -> bool:
    """Whether a file's type ``name`` is ``cls``: its own ``module:qualname``, or the name of a
    module it was moved out of that still re-exports it (a file saved before the move)."""
    if name == _type_name(cls):
        return True
    try:
        return _resolve(name, path) is cls
    except ResultFileError:
        return False


class _Writer:
    """Encodes a value into JSON-ready data, moving arrays into ``self.arrays``."""

    def __init__(self):
        self.arrays: dict[str, np.ndarray] = {}

    def array(self, key: str, value: np.ndarray) -> dict:
        if value.dtype == object:
            raise TypeError(f"{key}: arrays of Python objects cannot be saved")
        self.arrays[key] = value
        return {"__array__": key}

    def encode(self, value, key: str):
        if value is None or isinstance(value, bool | str):
            return value
        if isinstance(value, np.generic):  # before int / float: np.float64 is a float
            return {"__scalar__": self.array(key, np.asarray(value))["__array__"]}
        if isinstance(value, int):
            return {"__int__": str(value)}  # JSON numbers may lose digits of a large int
        if isinstance(value, float):
            return {"__float__": repr(value)}  # nan, inf and every double, exactly
        if isinstance(value, np.ndarray):
            return self.array(key, value)
        if isinstance(value, complex):
            return {"__complex__": [repr(value.real), repr(value.imag)]}
        if sp.issparse(value):
            m = sp.csr_matrix(value)
            return {
                "__sparse__": [list(m.shape), value.format],
                "data": self.array(f"{key}.data", m.data),
                "indices": self.array(f"{key}.indices", m.indices),
                "indptr": self.array(f"{key}.indptr", m.indptr),
            }
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            return {
                "__dataclass__": _type_name(type(value)),
                "fields": {
                    f.name: self.encode(getattr(value, f.name), f"{key}.{f.name}")
                    for f in dataclasses.fields(value)
                },
            }
        if isinstance(value, tuple | list):
            items = [self.encode(v, f"{key}[{i}]") for i, v in enumerate(value)]
            return {"__tuple__": items} if isinstance(value, tuple) else items
        if isinstance(value, Mapping):
            return {
                "__dict__": [
                    [self.encode(k, f"{key}.key{i}"), self.encode(v, f"{key}.{k}")]
                    for i, (k, v) in enumerate(value.items())
                ]
            }
        if type(value).__module__.startswith(_PACKAGE + "."):
            # a plain object of the solver (e.g. ModalHistory): its instance dictionary
            return {"__object__": _type_name(type(value)), "state": self.encode(vars(value), key)}
        raise TypeError(f"{key}: cannot save a {type(value).__name__}")


class _Reader:
    """Decodes the manifest, reading arrays from an open npz file."""

    def __init__(self, npz, path: str):
        self.npz, self.path = npz, path

    def decode(self, data):
        if data is None or isinstance(data, bool | str):
            return data
        if isinstance(data, list):
            return [self.decode(v) for v in data]
        if "__array__" in data:
            return self.npz[data["__array__"]]
        if "__int__" in data:
            return int(data["__int__"])
        if "__float__" in data:
            return float(data["__float__"])
        if "__scalar__" in data:
            return self.npz[data["__scalar__"]][()]
        if "__complex__" in data:
            re, im = data["__complex__"]
            return complex(float(re), float(im))
        if "__sparse__" in data:
            shape, fmt = data["__sparse__"]
            m = sp.csr_matrix(
                (
                    self.decode(data["data"]),
                    self.decode(data["indices"]),
                    self.decode(data["indptr"]),
                ),
                shape=tuple(shape),
            )
            return m.asformat(fmt)
        if "__tuple__" in data:
            return tuple(self.decode(v) for v in data["__tuple__"])
        if "__dict__" in data:
            return {self.decode(k): self.decode(v) for k, v in data["__dict__"]}
        if "__dataclass__" in data:
            return self.dataclass(_resolve(data["__dataclass__"], self.path), data["fields"])
        if "__object__" in data:
            obj = object.__new__(_resolve(data["__object__"], self.path))
            vars(obj).update(self.decode(data["state"]))
            return obj
        raise ResultFileError(f"{self.path}: unknown entry {sorted(data)!r} in the manifest")

    def dataclass(self, cls: type, fields: dict):
        if not dataclasses.is_dataclass(cls):
            raise ResultFileError(f"{self.path}: {_type_name(cls)} is not a dataclass")
        values = {name: self.decode(v) for name, v in fields.items()}
        known = {f.name: f for f in dataclasses.fields(cls)}
        missing = [n for n, f in known.items() if n not in values and f.init and _required(f)]
        extra = sorted(set(values) - set(known))
        if missing or extra:
            raise ResultFileError(
                f"{self.path}: the saved {cls.__qualname__} does not match this version "
                f"(missing fields {missing}, unknown fields {extra})"
            )
        obj = cls(**{n: v for n, v in values.items() if known[n].init})
        for n, v in values.items():
            if not known[n].init:
                object.__setattr__(obj, n, v)
        return obj


def _required(f: dataclasses.Field) -> bool:
    return f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING


def write_result(result, path: str | os.PathLike) -> None:
    """Write the dataclass ``result`` to ``path`` (npz, uncompressed; see the module notes)."""
    if not dataclasses.is_dataclass(result) or isinstance(result, type):
        raise TypeError(f"only dataclass results can be saved, not {type(result).__name__}")
    w = _Writer()
    fields = {}
    for f in dataclasses.fields(result):
        value = getattr(result, f.name)
        if isinstance(value, np.ndarray):  # top-level arrays under their own names
            fields[f.name] = w.array(f.name, value)
        else:
            fields[f.name] = w.encode(value, f"_.{f.name}")
    manifest = {
        "format": FORMAT_VERSION,
        "type": _type_name(type(result)),
        "fields": fields,
    }
    text = json.dumps(manifest, allow_nan=False, ensure_ascii=False)
    with open(path, "wb") as fh:  # np.savez would append ".npz" to a name without it
        np.savez(fh, **w.arrays, **{_MANIFEST: np.array(text)})


def _manifest(npz, path: str) -> dict:
    if _MANIFEST not in npz.files:
        raise ResultFileError(f"{path} is not a saved result (it has no {_MANIFEST} entry)")
    try:
        manifest = json.loads(str(npz[_MANIFEST][()]))
    except (json.JSONDecodeError, ValueError) as exc:
        raise ResultFileError(f"{path}: its manifest is not valid JSON ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT_VERSION:
        got = manifest.get("format") if isinstance(manifest, dict) else None
        raise ResultFileError(
            f"{path}: result file format {got!r}, this version reads format {FORMAT_VERSION}"
        )
    return manifest


def read_result(cls: type, path: str | os.PathLike):
    """The ``cls`` saved in ``path`` by :func:`write_result`.

    Raises
    ------
    ResultFileError
        ``path`` is not an npz file written by :func:`write_result`, or holds another type.
    FileNotFoundError
        ``path`` does not exist.
    """
    text = str(path)
    try:
        npz = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise ResultFileError(f"{text} is not an npz file ({exc})") from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise ResultFileError(f"{text} holds one array, not a saved result (an .npz file)")
    with npz:
        manifest = _manifest(npz, text)
        held = manifest.get("type", "?")
        if not _names_class(held, cls, text):
            raise ResultFileError(
                f"{text} holds a {held.rpartition(':')[2]} ({held}), not a {cls.__qualname__}: "
                f"load it with that class"
            )
        return _Reader(npz, text).dataclass(cls, manifest["fields"])


def write_csv(path: str | os.PathLike, columns: Sequence[tuple[str, np.ndarray]]) -> None:
    """Write equally long 1-D ``columns`` (header name, values) as a CSV table.

    Real numbers are written with 10 significant digits (``%.10g``), integers and strings as
    they are; a column of complex values is refused (split it into real and imaginary parts).
    """
    names = [name for name, _ in columns]
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate CSV column names: {names}")
    values = [np.asarray(v) for _, v in columns]
    lengths = {v.shape for v in values}
    if len(lengths) != 1 or len(next(iter(lengths))) != 1:
        raise ValueError(f"CSV columns must be 1-D and equally long, got shapes {sorted(lengths)}")
    cells = []
    for name, v in zip(names, values, strict=True):
        if v.dtype.kind == "c":
            raise ValueError(f"CSV column {name!r} is complex: write real and imaginary parts")
        if v.dtype.kind == "f":
            cells.append([f"{x:.10g}" for x in v.tolist()])
        else:
            cells.append([str(x) for x in v.tolist()])
    with Path(path).open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        w.writerows(zip(*cells, strict=True))


def ordered_dict(
    own: Mapping, context: Mapping, *, leading: Sequence[str] = (), trailing: Sequence[str] = ()
) -> dict:
    """A result's JSON object: the ``leading`` keys of ``context``, the result's ``own`` fields,
    then the ``trailing`` keys and the rest of ``context`` in its order.

    A key both in ``own`` and earlier in ``leading`` keeps its leading place and takes the
    result's own value."""
    out = {k: context[k] for k in leading if k in context}
    out.update(own)
    for k in trailing:
        if k in context and k not in out:
            out[k] = context[k]
    for k, v in context.items():
        if k not in out:
            out[k] = v
    return out


class SavedResult(abc.ABC):
    """Mix-in of the result dataclasses: ``save`` / ``load`` (npz), ``to_csv`` and
    ``with_context``; a class provides :meth:`csv_columns` (and a ``context`` dict field)."""

    def save(self, path: str | os.PathLike) -> None:
        """Write every field to ``path`` (an ``.npz`` file; :func:`write_result`)."""
        write_result(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike):
        """The result saved in ``path`` by :meth:`save`; refuses a file of another type
        (:class:`ResultFileError`)."""
        return read_result(cls, path)

    @abc.abstractmethod
    def csv_columns(self) -> list[tuple[str, np.ndarray]]:
        """(header, values) of the CSV table, the unit in each header name."""

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write :meth:`csv_columns` to ``path`` as CSV (:func:`write_csv`)."""
        write_csv(path, self.csv_columns())

    def with_context(self, **items):
        """A copy whose ``context`` also holds ``items`` (JSON-ready values)."""
        return dataclasses.replace(self, context={**self.context, **items})
