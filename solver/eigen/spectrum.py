"""The lowest eigenvalues of a problem split into independent groups (harmonics, mirror halves).

A split eigenproblem's lowest n modes can come from any group, in proportions not known
beforehand. :func:`lowest_over_groups` solves each group for a first guess and enlarges every
group that might still hide a mode below the cut-off, until none can.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

import numpy as np

__all__ = ["lowest_over_groups"]


def lowest_over_groups(
    solve: Callable[[Hashable, int], tuple[np.ndarray, np.ndarray]],
    sizes: dict,
    first: dict,
    n_modes: int,
    *,
    multiplicity: dict | None = None,
) -> dict:
    """Eigenpairs of every group, enough of them for the ``n_modes`` lowest overall.

    Parameters
    ----------
    solve : callable
        ``solve(group, k)`` -> the k lowest eigenvalues of the group (ascending) and vectors.
    sizes : dict
        Size of each group's problem (an upper bound on k).
    first : dict
        First k of each group.
    n_modes : int
        Modes wanted overall.
    multiplicity : dict, optional
        Times each eigenvalue of a group counts (2 for a degenerate cos/sin pair); default 1.

    Returns
    -------
    dict
        ``{group: (eigenvalues, vectors)}``. Every group whose highest computed eigenvalue is
        at or below the global ``n_modes``-th lowest was solved again for twice as many (or all
        of it), so no eigenvalue below that cut-off is missing.
    """
    mult = multiplicity or {}
    k = {g: int(min(max(first[g], 1), sizes[g])) for g in sizes}
    found = {g: solve(g, k[g]) for g in sizes}
    while True:
        lam = np.sort(np.concatenate([np.repeat(found[g][0], mult.get(g, 1)) for g in sizes]))
        cut = lam[min(n_modes, lam.size) - 1]
        short = [g for g in sizes if found[g][0].size < sizes[g] and found[g][0][-1] <= cut]
        if not short:
            return found
        for g in short:
            k[g] = min(2 * k[g], sizes[g])
            found[g] = solve(g, k[g])
