"""Memory needed by a model, estimated from its preset before anything is allocated.

``estimate_model_bytes(preset, n_modes=...)`` predicts the peak resident memory of building the
FE model, solving its loaded state and computing its modal basis, from counts that follow from the
preset's mesh alone (no array is built):

* ``N``, the DOFs of the structured quadratic lattice (ring: 2 · 2n_c · (2n_r + 1); torus:
  3 · 2n_c · (2n_s + 1) · (2n_w + 1));
* ``nnz``, the non-zeros of the assembled CSR matrices: two lattice nodes couple when they share
  an element in every direction, so the node graph is a tensor product and
  ``nnz = d² · Π_k S_k`` with ``S = 8 n`` around the (periodic) circumference and ``S = 8 n + 1``
  along an open direction of ``n`` quadratic elements;
* the factor fill of a banded ordering, ``N · s`` with ``s`` the DOFs of one circumferential
  station (ring 2(2n_r + 1), torus 3(2n_s + 1)(2n_w + 1));
* the eigenvector storage ``N · n_modes`` (Lanczos basis, mode shapes, their cylindrical copy);
* the dense per-station tables ``n_J²`` (n_J = 2n_c lattice lines around), which dominate long
  rings.

The peak is ``B = B0 + 8 (c_N N + c_nnz nnz + c_fill N s + c_modes N n_modes + c_J n_J²)``
bytes. The constants were fitted (non-negative least squares on relative error) to the measured
growth of the peak resident set size (``resource.getrusage``, a fresh process per case, after the
imports) of ``tyremodal.solver.pipeline.modal_basis`` for the three presets (loaded and unloaded)
and nine refined variants from 2 160 to 136 000 DOFs and 30 to 300 modes. The estimate lies within
-25 % / +16 % of every measured peak: seed-ring 20 MB (22 MB estimated), tyre-ring at 3 kN
24 MB (22 MB), seed-torus 1.26 GB unloaded and 1.38 GB at 500 N (1.32 GB); the worst case is a
2000 × 8 element seed-ring, 1.26 GB estimated for 1.68 GB measured. A live peak itself varies
from run to run (144-171 MB for a 1000-element tyre-ring at 3 kN, estimated 145 MB).

``check_fits(preset, limit_bytes=...)`` raises :class:`ModelTooLargeError` when the estimate
exceeds the limit, by default :data:`DEFAULT_MEMORY_FRACTION` of the machine's physical memory.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from .presets import RingPreset, TorusPreset

__all__ = [
    "DEFAULT_MEMORY_FRACTION",
    "MeshCounts",
    "ModelTooLargeError",
    "check_fits",
    "estimate_model_bytes",
    "mesh_counts",
    "physical_memory_bytes",
]

#: share of physical memory a model may use by default (the rest is left to the OS, the GUI and
#: other processes)
DEFAULT_MEMORY_FRACTION = 0.5

# fitted constants (see the module docstring): bytes, and float64 words per unit of each count
_B0 = 5.6e6  # scratch of lazily imported modules and small work arrays (bytes)
_C_DOF = 320.0  # quadrature-point arrays (gradients, stresses), states and Newton vectors per DOF
_C_NNZ = 14.7  # CSR matrices (M, K, K_f, tangents, restrictions) and element matrices per non-zero
_C_FILL = 0.42  # factor fill per DOF and station DOF
_C_MODES = 4.8  # eigenvector storage per DOF and mode
_C_STATIONS = 1.9  # dense per-station tables per (lattice line)²


class ModelTooLargeError(ValueError):
    """The model of a preset would need more memory than the limit allows."""


@dataclass(frozen=True)
class MeshCounts:
    """Sizes of a preset's FE model that follow from its mesh fields alone.

    Attributes
    ----------
    ndof : int
        DOFs of the node lattice (constrained ones included).
    nnz : int
        Structural non-zeros of an assembled matrix over all DOFs.
    station_dofs : int
        DOFs of one circumferential lattice line (the band of a circumferential ordering).
    lines : int
        Lattice lines around the circumference, n_J = 2 n_c.
    """

    ndof: int
    nnz: int
    station_dofs: int
    lines: int


def mesh_counts(preset: RingPreset | TorusPreset) -> MeshCounts:
    """The DOF, non-zero and station counts of a preset's mesh (exact integers, no arrays).

    Parameters
    ----------
    preset : RingPreset | TorusPreset
        Its ``circumferential_elements`` n_c and ``radial_elements`` n_r (ring) or
        ``section_elements`` n_s and ``wall_elements`` n_w (torus) are used.
    """
    if getattr(preset, "kind", None) == "mesh":  # an imported mesh counts itself when loaded
        ndof = 3 * int(preset.nodes)
        lines = max(int(preset.lines), 1)
        return MeshCounts(ndof=ndof, nnz=int(preset.nnz), station_dofs=ndof // lines, lines=lines)
    nc = int(preset.circumferential_elements)
    if isinstance(preset, RingPreset):
        nr = int(preset.radial_elements)
        dim, around, across = 2, 2 * nc, 2 * nr + 1
        couplings = (8 * nc) * (8 * nr + 1)
    elif isinstance(preset, TorusPreset):
        ns, nw = int(preset.section_elements), int(preset.wall_elements)
        dim, around, across = 3, 2 * nc, (2 * ns + 1) * (2 * nw + 1)
        couplings = (8 * nc) * (8 * ns + 1) * (8 * nw + 1)
    else:
        raise TypeError(f"not a preset: {type(preset).__name__}")
    return MeshCounts(
        ndof=dim * around * across,
        nnz=dim * dim * couplings,
        station_dofs=dim * across,
        lines=around,
    )


def estimate_model_bytes(preset: RingPreset | TorusPreset, *, n_modes: int = 40) -> int:
    """Estimated peak memory (bytes) of building the model, its loaded solve and its modal basis.

    ``B = B0 + 8 (c_N N + c_nnz nnz + c_fill N s + c_modes N n_modes + c_J n_J²)`` with the counts
    of :func:`mesh_counts` and constants fitted to measured peaks (module docstring: within
    -25 % / +16 % of the measurements from 2 160 to 136 000 DOFs).

    Parameters
    ----------
    preset : RingPreset | TorusPreset
        The model.
    n_modes : int
        Modes of the basis (rigid-body modes included).

    Returns
    -------
    int
        Bytes (an exact integer even for absurd mesh sizes: nothing is allocated).
    """
    c = mesh_counts(preset)
    words = (
        _C_DOF * c.ndof
        + _C_NNZ * c.nnz
        + _C_FILL * c.ndof * c.station_dofs
        + _C_MODES * c.ndof * max(int(n_modes), 1)
        + _C_STATIONS * c.lines**2
    )
    return int(_B0) + 8 * math.ceil(words)


def physical_memory_bytes() -> int:
    """Physical memory of the machine (bytes), from ``sysconf``."""
    return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB" if b >= 2**30 else f"{b / 2**20:.3g} MiB"


def _mesh_text(preset: RingPreset | TorusPreset) -> str:
    if getattr(preset, "kind", None) == "mesh":
        return f"mesh.mesh_file = {preset.mesh_file} ({preset.nodes} nodes)"
    if isinstance(preset, RingPreset):
        return (
            f"mesh.circumferential_elements = {preset.circumferential_elements}, "
            f"mesh.radial_elements = {preset.radial_elements}"
        )
    return (
        f"mesh.circumferential_elements = {preset.circumferential_elements}, "
        f"mesh.section_elements = {preset.section_elements}, "
        f"mesh.wall_elements = {preset.wall_elements}"
    )


def check_fits(
    preset: RingPreset | TorusPreset, *, n_modes: int = 40, limit_bytes: int | None = None
) -> int:
    """Refuse a model whose estimated peak memory exceeds the limit; return the estimate (bytes).

    Parameters
    ----------
    preset : RingPreset | TorusPreset
        The model (its mesh fields decide the size).
    n_modes : int
        Modes of the basis.
    limit_bytes : int, optional
        The allowed peak; default :data:`DEFAULT_MEMORY_FRACTION` of the physical memory.

    Raises
    ------
    ModelTooLargeError
        Naming the mesh fields, the estimated need and the limit.
    """
    need = estimate_model_bytes(preset, n_modes=n_modes)
    if limit_bytes is None:
        total = physical_memory_bytes()
        limit = int(DEFAULT_MEMORY_FRACTION * total)
        allowed = (
            f"{_gib(limit)} are allowed ({DEFAULT_MEMORY_FRACTION:.0%} of "
            f"{_gib(total)} physical memory)"
        )
    else:
        limit = int(limit_bytes)
        allowed = f"the limit is {_gib(limit)}"
    if need > limit:
        raise ModelTooLargeError(
            f"model {preset.name} ({_mesh_text(preset)}, {n_modes} modes) would need about "
            f"{_gib(need)} of memory but {allowed}: use a coarser mesh or fewer modes"
        )
    return need
