"""Mode shapes and time series for ParaView: VTU files and XDMF time series (meshio).

Cells are the model's own quadratic elements, node for node: the ring's 9-node quadrilaterals
as VTK ``quad9`` (scikit-fem's node order is VTK's) and the torus's 27-node hexahedra as VTK
``hexahedron27`` (scikit-fem's order permuted by ``skfem.io.meshio.HEX_MAPPING``, and
mirrored where that leaves the corners left-handed, as our torus elements are, so that VTK
sees positive volumes). Points are
the reference node coordinates (m), always 3-component (z = 0 for the ring); vector point data
are 3-component too, so ParaView's *Warp By Vector* applies directly.

A complex mode φ (of the rotating model) is written as ``mode_real`` = Re φ and
``mode_imag`` = Im φ; the physical motion is u(t) = Re(φ e^{iωt}), which
:func:`complex_mode_frames` samples over one period for an animated XDMF series.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..fe.mesh import StructuredMesh

__all__ = [
    "complex_mode_frames",
    "mesh_cells",
    "modal_frames",
    "write_mode_vtus",
    "write_xdmf_series",
]


_HEX27_MIRROR_ZETA = [4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11, 16, 17, 18, 19, 20, 21,
                      22, 23, 25, 24, 26]  # fmt: skip
"""VTK hexahedron27 node permutation ζ -> -ζ (corners, edges and faces swap bottom/top)."""


def mesh_cells(mesh: StructuredMesh) -> tuple[str, np.ndarray]:
    """VTK cell type and connectivity of a model mesh (node indices, VTK node order).

    Returns
    -------
    cell_type : str
        ``"quad9"`` (ring) or ``"hexahedron27"`` (torus).
    cells : ndarray of int, shape (nelements, 9 or 27)
    """
    from skfem import MeshHex2, MeshQuad2
    from skfem.io.meshio import HEX_MAPPING

    if mesh.cells is not None:  # a native C3D8/C3D20/C3D10 mesh: Abaqus's order is VTK's
        return mesh.cell_type, np.ascontiguousarray(mesh.cells)
    sk = mesh.skfem_mesh
    t = sk.dofs.element_dofs
    if isinstance(sk, MeshHex2):
        cells = np.ascontiguousarray(t[HEX_MAPPING].T)
        x = mesh.coords[cells[:, :8]]
        det = np.linalg.det(np.stack([x[:, 1] - x[:, 0], x[:, 3] - x[:, 0], x[:, 4] - x[:, 0]], 1))
        flip = det < 0  # VTK wants a right-handed corner order: mirror those in ζ
        cells[flip] = cells[flip][:, _HEX27_MIRROR_ZETA]
        return "hexahedron27", cells
    if isinstance(sk, MeshQuad2):
        return "quad9", np.ascontiguousarray(t.T)
    raise TypeError(f"no VTK cell type for a {type(sk).__name__} mesh")


def _points(mesh: StructuredMesh) -> np.ndarray:
    p = np.zeros((mesh.nnodes, 3))
    p[:, : mesh.dim] = mesh.coords
    return p


def _vectors(mesh: StructuredMesh, field: np.ndarray) -> np.ndarray:
    """(ndof,) DOF vector -> (nnodes, 3) point vectors."""
    out = np.zeros((mesh.nnodes, 3), dtype=field.dtype)
    out[:, : mesh.dim] = field.reshape(mesh.nnodes, mesh.dim)
    return out


def _check(mesh: StructuredMesh, a: np.ndarray, name: str) -> None:
    if a.shape[0] != mesh.ndof:
        raise ValueError(f"{name} has {a.shape[0]} rows, the mesh has {mesh.ndof} DOFs")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} has non-finite entries (NaN or inf): nothing written")


def write_mode_vtus(
    folder: str | Path,
    *,
    mesh: StructuredMesh,
    shapes: np.ndarray,
    frequencies_hz: np.ndarray,
    prefix: str = "mode",
) -> list[Path]:
    """One VTU file per mode, ``{prefix}_{k:03d}.vtu`` (k from 1), in ``folder``.

    Parameters
    ----------
    folder : str or Path
        An existing folder.
    mesh : StructuredMesh
        The model mesh the shapes live on.
    shapes : ndarray, shape (ndof, nmodes), real or complex
        Mode shapes on all DOFs (m per unit modal coordinate).
    frequencies_hz : ndarray, shape (nmodes,)
        Written as field data ``frequency_hz`` of each file.

    Point data: ``mode_real`` and ``mode_imag`` (3-vectors) and ``magnitude`` = |φ| per node.
    """
    import meshio

    shapes = np.asarray(shapes)
    if shapes.ndim == 1:
        shapes = shapes[:, None]
    _check(mesh, shapes, "shapes")
    f = np.asarray(frequencies_hz, dtype=float)
    if f.shape != (shapes.shape[1],):
        raise ValueError(f"{shapes.shape[1]} modes need {shapes.shape[1]} frequencies")
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"folder {str(folder)!r} does not exist")
    cell_type, cells = mesh_cells(mesh)
    points = _points(mesh)
    paths = []
    for k in range(shapes.shape[1]):
        v = _vectors(mesh, shapes[:, k].astype(complex))
        out = meshio.Mesh(
            points,
            [(cell_type, cells)],
            point_data={
                "mode_real": v.real,
                "mode_imag": v.imag,
                "magnitude": np.sqrt((np.abs(v) ** 2).sum(axis=1)),
            },
            field_data={"frequency_hz": np.array([f[k]])},
        )
        path = folder / f"{prefix}_{k + 1:03d}.vtu"
        meshio.write(path, out, file_format="vtu")
        paths.append(path)
    return paths


def complex_mode_frames(
    shape: np.ndarray, omega: float, *, frames: int = 24
) -> tuple[np.ndarray, np.ndarray]:
    """One period of u(t) = Re(φ e^{iωt}) at ``frames`` evenly spaced times.

    Parameters
    ----------
    shape : ndarray, complex, shape (ndof,)
    omega : float
        ω > 0 (rad/s): the period is 2π/ω.
    frames : int
        Number of frames (≥ 2), t_k = k T / frames.

    Returns
    -------
    times : ndarray, shape (frames,)  (s)
    displacements : ndarray, shape (frames, ndof)  (m per unit modal amplitude)
    """
    if not omega > 0 or not np.isfinite(omega):
        raise ValueError(f"omega {omega!r}: a mode animation needs a finite frequency > 0 rad/s")
    if frames < 2:
        raise ValueError(f"frames {frames} is out of range [2, inf)")
    t = 2 * np.pi / omega * np.arange(frames) / frames
    u = (np.asarray(shape, dtype=complex)[None, :] * np.exp(1j * omega * t)[:, None]).real
    return t, u


def modal_frames(
    shapes: np.ndarray, modal: np.ndarray, time: np.ndarray, *, every: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Physical displacement frames u(t) = Φ η(t) of a transient, every ``every``-th step.

    Parameters
    ----------
    shapes : ndarray, shape (ndof, nmodes)
        The basis the transient ran on.
    modal : ndarray, shape (nmodes, nt)
        Modal coordinates η (e.g.
        :attr:`tyremodal.solver.transient.stepping.TransientResult.modal`).
    time : ndarray, shape (nt,)
        Times (s).

    Returns
    -------
    times : ndarray, shape (nframes,)
    displacements : ndarray, shape (nframes, ndof)  (m, from the static state)
    """
    if every < 1:
        raise ValueError(f"every {every} is out of range [1, inf)")
    if modal.shape != (shapes.shape[1], time.size):
        raise ValueError(
            f"modal has shape {modal.shape}; {shapes.shape[1]} modes × {time.size} times expected"
        )
    idx = np.arange(0, time.size, every)
    return time[idx], (shapes @ modal[:, idx]).T


def write_xdmf_series(
    path: str | Path,
    *,
    mesh: StructuredMesh,
    times: np.ndarray,
    displacements: np.ndarray,
    name: str = "displacement",
) -> Path:
    """An XDMF time series of displacement frames, one self-contained file.

    The arrays are inline XML text (XDMF's ``XML`` format): no HDF5 library is needed and no
    side files are written (meshio's ``Binary`` format would put them in the working folder).
    ParaView opens it with its XDMF reader; for long series prefer fewer frames.

    Parameters
    ----------
    path : str or Path
        File name ending in ``.xdmf``.
    mesh : StructuredMesh
    times : ndarray, shape (nframes,)
        Time of each frame (s), increasing.
    displacements : ndarray, shape (nframes, ndof)
        Displacement of every DOF (m); written as a 3-vector point field ``name``.
    """
    import meshio

    path = Path(path)
    if path.suffix.lower() != ".xdmf":
        raise ValueError(f"{str(path)!r}: an XDMF series file name must end in .xdmf")
    times = np.asarray(times, dtype=float)
    d = np.asarray(displacements, dtype=float)
    if d.shape != (times.size, mesh.ndof):
        raise ValueError(
            f"displacements has shape {d.shape}; {times.size} frames × {mesh.ndof} DOFs expected"
        )
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(times))):
        raise ValueError("times/displacements have non-finite entries: nothing written")
    if times.size > 1 and not np.all(np.diff(times) > 0):
        raise ValueError("times must increase")
    cell_type, cells = mesh_cells(mesh)
    with meshio.xdmf.TimeSeriesWriter(str(path), data_format="XML") as writer:
        writer.write_points_cells(_points(mesh), [(cell_type, cells)])
        for t, u in zip(times, d, strict=True):
            writer.write_data(float(t), point_data={name: _vectors(mesh, u)})
    return path
