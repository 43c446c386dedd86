"""Exchange with other FE codes and test rigs: bring your own tyre, take results elsewhere.

* :mod:`tyremodal.solver.interop.calculix` — the torus as a CalculiX ``.inp`` deck (20-node
  hexahedra on our node positions, the rim clamp, the inflation pressure on the inner wall), ``ccx``
  run and its eigenfrequencies and nodal results read back (the peer code of the tests).
* :mod:`tyremodal.solver.interop.inp_mesh` — 27-node hexahedral solids from Abaqus/CalculiX decks
  (element sets to materials, the rim by a node set, the tread found from the mesh).
* :mod:`tyremodal.solver.interop.revolve` — an axisymmetric CAX4/CAX8 cross-section revolved into
  3D.
* :mod:`tyremodal.solver.interop.hex_upgrade` — C3D8 / C3D20 decks completed to C3D27 on their
  geometry.
* :mod:`tyremodal.solver.interop.mesh_preset` — presets of ``kind = "mesh"``: an imported mesh as a
  full FE model (inflation, road contact, rotating operators), registered with
  :func:`tyremodal.solver.presets.register_preset_kind`.
* :mod:`tyremodal.solver.interop.plane_mesh`, :mod:`tyremodal.solver.interop.plane_preset` — a
  ring's CPS8 plane mesh recognised as its lattice, and presets of ``kind = "plane-mesh"`` that run
  the ring's model on it.
* :mod:`tyremodal.solver.interop.matrices` — Abaqus ``*MATRIX GENERATE`` ``.mtx`` and Matrix Market
  K, M with a node table, to a modal basis.
* :mod:`tyremodal.solver.interop.measured` — measured modes from UFF dataset 55 (geometry 15/2411).
* :mod:`tyremodal.solver.interop.uff`, :mod:`tyremodal.solver.interop.vtk` — export of modes and
  FRFs as UFF 55/58, of mode shapes and transient frames as VTU / XDMF series (ParaView).

The file-format modules import meshio / pyuff when they are imported, so they are not re-exported
here: import the submodule you need.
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
