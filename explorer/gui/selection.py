"""Which mode the explorer animates after a new result: the rule that keeps the selection."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .engine import follow_mode

if TYPE_CHECKING:  # pragma: no cover
    from .engine import FastResult

__all__ = ["track_mode"]


def track_mode(
    prev: FastResult | None, fast: FastResult, *, selected: int, wanted: tuple | None = None
) -> int:
    """The mode of ``fast`` to animate, keeping the selection across results.

    Parameters
    ----------
    prev : FastResult or None
        The result on screen (None: the first result, which animates the lowest n = 2 mode).
    fast : FastResult
        The new result.
    selected : int
        The mode of ``prev`` selected.
    wanted : tuple, optional
        (n, direction) a scene asks for (direction None: any): the lowest such mode.

    Returns
    -------
    int
        On the same basis the mode of largest MAC
        (:func:`~tyremodal.explorer.gui.engine.follow_mode`); on another basis the same n and travel
        direction, nearest in frequency.
    """
    m = fast.modes
    if wanted is not None:  # a scene's mode: order n, travel direction, nearest frequency
        n_w, d_w = wanted
        same = [j for j in range(m.n.size) if m.n[j] == n_w and d_w in (None, m.direction[j])]
        same = same or [j for j in range(m.n.size) if m.n[j] == n_w]
        if same:
            return int(min(same, key=lambda j: m.frequencies_hz[j]))
    if prev is None:
        n2 = [j for j in range(m.n.size) if m.n[j] == 2]
        return n2[0] if n2 else 0
    old = min(selected, prev.modes.n.size - 1)
    if prev.bundle is fast.bundle:  # same basis: follow the shape, not the label
        return follow_mode(prev.modes, m, old)
    n_old, d_old = int(prev.modes.n[old]), prev.modes.direction[old]
    f_old = float(prev.modes.frequencies_hz[old])
    same = [j for j in range(m.n.size) if m.n[j] == n_old and m.direction[j] == d_old]
    if not same:
        same = [j for j in range(m.n.size) if m.n[j] == n_old]
    if same:
        return int(min(same, key=lambda j: abs(m.frequencies_hz[j] - f_old)))
    return min(old, m.n.size - 1)
