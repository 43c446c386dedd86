"""Exchange with other FE codes: input decks for peer solvers and readers of their results.

:mod:`solver.interop.calculix` writes the torus model as a CalculiX ``.inp`` deck (20-node
hexahedra on our node positions, the rim clamp, the inflation pressure on the inner wall),
runs ``ccx`` and reads the eigenfrequencies and nodal results back.
"""

from .calculix import (
    CalculixError,
    CalculixResult,
    c3d20_elements,
    ccx_available,
    parse_dat,
    run_ccx,
    solid_deck,
    torus_deck,
)

__all__ = [
    "CalculixError",
    "CalculixResult",
    "c3d20_elements",
    "ccx_available",
    "parse_dat",
    "run_ccx",
    "solid_deck",
    "torus_deck",
]
