"""The one JSON writer of the ``tyremodal`` commands: strict JSON, never NaN or Infinity.

``json.dumps`` writes ``NaN`` / ``Infinity`` by default, which no JSON parser has to accept. A
non-finite number in a result is a result the model cannot stand behind, so it is an error
(:class:`NonFiniteResultError`, a ``ValueError``: exit status 2 with a message naming the
field), checked before anything is printed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping

import numpy as np

__all__ = ["NonFiniteResultError", "check_finite", "print_json"]


class NonFiniteResultError(ValueError):
    """A result holds NaN or ±inf; the message names the first such field."""


def _first_non_finite(obj, path: str) -> str | None:
    """Path of the first non-finite number in a JSON-like object, or None."""
    if isinstance(obj, bool) or obj is None or isinstance(obj, str | int):
        return None
    if isinstance(obj, float):
        return None if math.isfinite(obj) else path
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fc" and not np.all(np.isfinite(obj)):
            return f"{path}[{int(np.flatnonzero(~np.isfinite(obj.ravel()))[0])}]"
        return None
    if isinstance(obj, np.generic):
        return _first_non_finite(obj.item(), path)
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            found = _first_non_finite(v, f"{path}.{k}" if path else str(k))
            if found:
                return found
        return None
    if isinstance(obj, list | tuple):
        if obj and all(isinstance(v, float) for v in obj):  # a long numeric list: one test
            arr = np.asarray(obj)
            if np.all(np.isfinite(arr)):
                return None
        for i, v in enumerate(obj):
            found = _first_non_finite(v, f"{path}[{i}]")
            if found:
                return found
    return None


def check_finite(obj, *, what: str = "result") -> None:
    """Raise :class:`NonFiniteResultError` when ``obj`` holds a NaN or ±inf number.

    The message names the field (e.g. ``rms_hub_force_n`` or ``branches[3].damping_ratio[0]``)
    so that the limit that produced it can be found.
    """
    path = _first_non_finite(obj, "")
    if path is not None:
        raise NonFiniteResultError(
            f"the {what} is not finite ({path or 'value'} is NaN or infinite): the model cannot "
            "stand behind it; check the time step, speed and load ranges"
        )


def print_json(obj) -> None:
    """Print ``obj`` as one strict JSON document (``allow_nan=False``) on stdout, after
    :func:`check_finite`."""
    check_finite(obj)
    print(json.dumps(obj, allow_nan=False))
