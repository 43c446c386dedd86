"""Dataclass fields that know their mode axes, and storage derived from ``dataclasses.fields``.

A modal object (:class:`tyremodal.solver.eigen.modes.ModalBasis` and its parts) declares each
per-mode array with ``field(metadata=...)`` naming the axes that run over the modes (:data:`MODES`,
:data:`MODE_COLUMNS`, :data:`MODE_PAIRS`). :func:`select_modes` takes a subset of the modes of
such an object, and :func:`dataclass_to_arrays` / :func:`dataclass_from_arrays` store it as flat
named arrays (an ``.npz`` cache entry), recursing into nested dataclasses; no field list is
written out by hand.
"""

from __future__ import annotations

import typing
from dataclasses import fields, is_dataclass, replace

import numpy as np

__all__ = [
    "MODES",
    "MODE_AXES",
    "MODE_COLUMNS",
    "MODE_PAIRS",
    "SEP",
    "dataclass_from_arrays",
    "dataclass_to_arrays",
    "select_modes",
]

MODE_AXES = "mode_axes"
"""Field metadata key: the axes of a field indexed by the mode (for :meth:`ModalBasis.select`)."""


MODES = {MODE_AXES: (0,)}
"""``field(metadata=MODES)``: axis 0 runs over the modes (ω, labels)."""
MODE_COLUMNS = {MODE_AXES: (1,)}
"""``field(metadata=MODE_COLUMNS)``: axis 1 runs over the modes (shapes, hub rows)."""
MODE_PAIRS = {MODE_AXES: (0, 1)}
"""``field(metadata=MODE_PAIRS)``: both axes run over the modes (projected operators)."""


def _select_field(value, axes: tuple, idx: np.ndarray):
    if value is None or not axes:
        return value
    if isinstance(value, tuple):  # labels, one per mode
        return tuple(value[i] for i in idx)
    for axis in axes:
        value = np.take(value, idx, axis=axis)
    return value


def select_modes(obj, idx: np.ndarray):
    """Copy of a dataclass with the modes ``idx``.

    Parameters
    ----------
    obj : dataclass instance
        Fields declared with :data:`MODE_AXES` metadata are indexed on those axes (a tuple
        field: element-wise); nested dataclasses are recursed into, dicts copied, the other
        fields shared.
    idx : ndarray of int
        Indices of the modes to keep.
    """
    changes = {}
    for f in fields(obj):
        value = getattr(obj, f.name)
        if is_dataclass(value):
            changes[f.name] = select_modes(value, idx)
        elif isinstance(value, dict):
            changes[f.name] = dict(value)
        else:
            changes[f.name] = _select_field(value, f.metadata.get(MODE_AXES, ()), idx)
    return replace(obj, **changes)


SEP = "."
"""Separator of a nested field's stored name (``rotating.convective``)."""


def dataclass_to_arrays(obj, *, prefix: str = "") -> dict[str, np.ndarray]:
    """The fields of a dataclass as named arrays (for ``np.savez``).

    Parameters
    ----------
    obj : dataclass instance
    prefix : str
        Prepended to each name (a nested dataclass's field ``f`` of field ``part`` is stored as
        ``part.f``).

    Returns
    -------
    dict of str to ndarray
        None fields and dicts (provenance) are left out.
    """
    out = {}
    for f in fields(obj):
        value = getattr(obj, f.name)
        name = prefix + f.name
        if value is None or isinstance(value, dict):
            continue
        if is_dataclass(value):
            out.update(dataclass_to_arrays(value, prefix=name + SEP))
        else:
            out[name] = np.asarray(value)
    return out


def _decode(value: np.ndarray, hint):
    """A stored array back to the field's declared type (``hint``, resolved annotation)."""
    kinds = typing.get_args(hint) or (hint,)
    if str in kinds:
        return str(value)
    if bool in kinds:
        return bool(value)
    if float in kinds:
        return float(value)
    if tuple in kinds:
        return tuple(x.item() for x in value)
    return np.asarray(value)


def _nested_type(hint):
    return next((k for k in typing.get_args(hint) or (hint,) if is_dataclass(k)), None)


def dataclass_from_arrays(cls, a, *, prefix: str = "", **extra):
    """A dataclass instance from :func:`dataclass_to_arrays`'s output.

    Each stored array is converted back to its field's declared type (str, bool, float, tuple
    or ndarray); absent fields keep their defaults and an absent nested dataclass (nothing
    stored under its prefix) its default (None).

    Parameters
    ----------
    cls : dataclass type
    a : mapping of str to ndarray
    prefix : str
        As given to :func:`dataclass_to_arrays`.
    **extra
        Further constructor arguments (fields not stored, e.g. ``info``).

    Raises
    ------
    TypeError
        When a required field is missing (an entry of another layout).
    """
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in fields(cls):
        name = prefix + f.name
        nested = _nested_type(hints[f.name])
        if nested is not None:
            head = name + SEP
            if any(k.startswith(head) for k in a):
                kwargs[f.name] = dataclass_from_arrays(nested, a, prefix=head)
        elif name in a:
            kwargs[f.name] = _decode(a[name], hints[f.name])
    return cls(**kwargs, **extra)
