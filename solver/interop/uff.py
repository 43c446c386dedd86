"""Universal File Format (UFF) export: node geometry (2411), mode shapes (55) and FRFs (58).

The files are written by `pyuff <https://pypi.org/project/pyuff/>`_ in its ASCII form, which
keeps about six significant digits (``E13.5`` fields); node numbers are the 0-based node index
of the model plus one (UFF node numbers start at 1). Coordinates and shapes are in SI units
(m), a 2D model is written with z = 0.

Dataset 55 carries one mode per record:

* real normal modes (analysis type 2): frequency f (Hz), modal mass 1 (our shapes are
  mass-normalised, ΦᵀMΦ = I), viscous damping ratio ζ;
* complex modes of the rotating model (analysis type 3, complex eigenvalue first order): the
  eigenvalue λ = σ + iω (rad/s, as UFF 55 specifies) and the complex shape ``shapes[:, k]``.
  Modal A and B are written as 0: the rotating (gyroscopic, non-symmetric) system has no
  symmetric first-order normalisation λ-independent of the left eigenvectors, and we do not
  invent one.

Dataset 58 carries one FRF per record (function type 4), response per reference, complex,
evenly spaced in frequency (Hz).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["UFF_DIRECTIONS", "write_uff55", "write_uff58"]

UFF_DIRECTIONS = {"x": 1, "y": 2, "z": 3, "-x": -1, "-y": -2, "-z": -3}
"""UFF direction codes of the global axes; any other direction (radial, tangential, a vector)
is written as 0 ("scalar") with its name in the record's ID line 4."""


def _geometry_set(coords: np.ndarray, node_numbers: np.ndarray) -> dict:
    import pyuff

    x = np.zeros((coords.shape[0], 3))
    x[:, : coords.shape[1]] = coords
    return pyuff.prepare_2411(
        node_nums=node_numbers,
        def_cs=np.ones(node_numbers.size, dtype=int),
        disp_cs=np.ones(node_numbers.size, dtype=int),
        color=np.ones(node_numbers.size, dtype=int),
        x=x[:, 0],
        y=x[:, 1],
        z=x[:, 2],
    )


def _check_finite(name: str, a: np.ndarray) -> None:
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} has non-finite entries (NaN or inf): nothing written")


def write_uff55(
    path: str | Path,
    *,
    coords: np.ndarray,
    shapes: np.ndarray,
    frequencies_hz: np.ndarray | None = None,
    eigenvalues: np.ndarray | None = None,
    damping_ratio: np.ndarray | None = None,
    description: str = "tyre-modal",
) -> Path:
    """Write node geometry (dataset 2411) and mode shapes (dataset 55) to a UFF file.

    Parameters
    ----------
    path : str or Path
        File to write (overwritten).
    coords : ndarray, shape (nnodes, dim)
        Node coordinates (m), dim = 2 or 3.
    shapes : ndarray, shape (nnodes * dim, nmodes), real or complex
        Mode shapes on all DOFs (DOF ``dim*node + c``), ``shapes[dof, mode]``.
    frequencies_hz : ndarray, shape (nmodes,), optional
        Real normal modes: natural frequencies f (Hz). Give this or ``eigenvalues``.
    eigenvalues : ndarray, complex, shape (nmodes,), optional
        Complex modes: λ = σ + iω (rad/s) of ``u(t) = Re(φ e^{λt})``.
    damping_ratio : ndarray, shape (nmodes,), optional
        Real modes: viscous damping ratio ζ written in the record (default 0).
    description : str
        Written into ID line 1 of every record (80 characters at most are kept).

    Returns
    -------
    Path
        The file written.
    """
    import pyuff

    coords = np.asarray(coords, dtype=float)
    shapes = np.asarray(shapes)
    if shapes.ndim == 1:
        shapes = shapes[:, None]
    nnodes, dim = coords.shape
    if dim not in (2, 3):
        raise ValueError(f"coords must have 2 or 3 columns, got {dim}")
    if shapes.shape[0] != nnodes * dim:
        raise ValueError(
            f"shapes has {shapes.shape[0]} rows; {nnodes} nodes × {dim} components need "
            f"{nnodes * dim}"
        )
    if (frequencies_hz is None) == (eigenvalues is None):
        raise ValueError("give exactly one of frequencies_hz (real modes) and eigenvalues")
    nmodes = shapes.shape[1]
    complex_modes = eigenvalues is not None
    values = np.asarray(eigenvalues if complex_modes else frequencies_hz)
    if values.shape != (nmodes,):
        raise ValueError(
            f"{nmodes} modes need {nmodes} frequencies/eigenvalues, got {values.shape}"
        )
    zeta = np.zeros(nmodes) if damping_ratio is None else np.asarray(damping_ratio, dtype=float)
    _check_finite("coords", coords)
    _check_finite("shapes", shapes)
    _check_finite("frequencies/eigenvalues", values)
    _check_finite("damping_ratio", zeta)

    nodes = np.arange(1, nnodes + 1)
    sets = [_geometry_set(coords, nodes)]
    for k in range(nmodes):
        comp = shapes[:, k].reshape(nnodes, dim)
        r = [comp[:, c] for c in range(dim)] + [np.zeros(nnodes)] * (3 - dim)
        common = dict(
            id1=description[:80],
            id2=f"mode {k + 1}",
            id3="displacement, mass-normalised (modal mass 1 kg)",
            id4="NONE",
            id5="NONE",
            model_type=1,
            data_ch=2,
            spec_data_type=8,
            n_data_per_node=3,
            node_nums=nodes,
            load_case=1,
            mode_n=k + 1,
            r1=r[0],
            r2=r[1],
            r3=r[2],
        )
        if complex_modes:
            rec = pyuff.prepare_55(
                analysis_type=3,
                data_type=5,
                eig=complex(values[k]),
                modal_a=0j,
                modal_b=0j,
                **{**common, "r1": r[0] + 0j, "r2": r[1] + 0j, "r3": r[2] + 0j},
            )
        else:
            rec = pyuff.prepare_55(
                analysis_type=2,
                data_type=2,
                freq=float(values[k]),
                modal_m=1.0,
                modal_damp_vis=float(zeta[k]),
                modal_damp_his=0.0,
                **{**common, "r1": r[0].real, "r2": r[1].real, "r3": r[2].real},
            )
        sets.append(rec)
    return _write(path, sets)


def _write(path: str | Path, sets: list[dict]) -> Path:
    import pyuff

    path = Path(path)
    if path.exists():
        path.unlink()  # pyuff's "overwrite" only replaces datasets of the same type
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path


def _direction_code(direction: str) -> tuple[int, str]:
    code = UFF_DIRECTIONS.get(direction.lower())
    return (code, direction) if code is not None else (0, direction)


def write_uff58(
    path: str | Path,
    *,
    frequencies_hz: np.ndarray,
    frf: np.ndarray,
    response_nodes: Sequence[int],
    response_directions: Sequence[str],
    reference_node: int,
    reference_direction: str,
    coords: np.ndarray | None = None,
    kind: str = "receptance",
    description: str = "tyre-modal",
) -> Path:
    """Write FRFs (dataset 58, one record per response) and optionally the geometry (2411).

    Parameters
    ----------
    path : str or Path
        File to write (overwritten).
    frequencies_hz : ndarray, shape (nf,)
        Evenly spaced frequencies (Hz).
    frf : ndarray, complex, shape (nout, nf)
        H(f) of each response per unit reference input (SI: m/N, m/s/N, m/s²/N or N/N).
    response_nodes, response_directions : sequences of length nout
        0-based node index and direction name ("x", "y", "z", "radial", ...) of each response.
    reference_node, reference_direction : int, str
        The drive point.
    coords : ndarray, shape (nnodes, dim), optional
        Node coordinates (m): written as dataset 2411 first when given.
    kind : str
        "receptance", "mobility", "accelerance" or "hub force" (written in ID line 2).

    Returns
    -------
    Path
    """
    import pyuff

    f = np.asarray(frequencies_hz, dtype=float)
    h = np.atleast_2d(np.asarray(frf))
    if h.shape[1] != f.size:
        raise ValueError(f"frf has {h.shape[1]} frequencies, frequencies_hz {f.size}")
    if len(response_nodes) != h.shape[0] or len(response_directions) != h.shape[0]:
        raise ValueError("one response node and direction per FRF row")
    if f.size < 2:
        raise ValueError("dataset 58 needs at least two frequencies")
    step = np.diff(f)
    if not np.allclose(step, step[0], rtol=1e-9, atol=0.0):
        raise ValueError(
            "dataset 58 is written with even abscissa spacing: frequencies must be evenly spaced"
        )
    _check_finite("frf", h)
    sets = []
    if coords is not None:
        coords = np.asarray(coords, dtype=float)
        _check_finite("coords", coords)
        sets.append(_geometry_set(coords, np.arange(1, coords.shape[0] + 1)))
    ref_code, ref_name = _direction_code(reference_direction)
    for o in range(h.shape[0]):
        rsp_code, rsp_name = _direction_code(response_directions[o])
        sets.append(
            pyuff.prepare_58(
                binary=0,
                id1=description[:80],
                id2=f"{kind}",
                id3=f"response node {int(response_nodes[o]) + 1} {rsp_name}",
                id4=f"reference node {int(reference_node) + 1} {ref_name}",
                id5="NONE",
                func_type=4,
                ver_num=0,
                load_case_id=0,
                rsp_ent_name="TYRE",
                rsp_node=int(response_nodes[o]) + 1,
                rsp_dir=rsp_code,
                ref_ent_name="TYRE",
                ref_node=int(reference_node) + 1,
                ref_dir=ref_code,
                ord_data_type=5,
                num_pts=f.size,
                abscissa_spacing=1,
                abscissa_min=float(f[0]),
                abscissa_inc=float(step[0]),
                z_axis_value=0.0,
                abscissa_spec_data_type=18,
                ordinate_spec_data_type=8,
                orddenom_spec_data_type=13,
                data=h[o].astype(complex),
                x=f,
            )
        )
    return _write(path, sets)
