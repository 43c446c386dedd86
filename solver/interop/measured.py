"""Measured modes from a UFF file: dataset 55 shapes on the geometry of dataset 15 or 2411.

:func:`read_uff_modes` reads, via pyuff, the node geometry (dataset 2411, else 15) and every
dataset-55 record of a file: real normal modes (analysis type 2) or complex modes (3, 7). All
records must carry the same nodes, each defined in the geometry, with three translational
values per node (r1..r3 = x, y, z components, m).

Mass normalisation (ΦᵀMΦ = I, as in :class:`tyremodal.solver.eigen.modes.ModalBasis`):

* a real mode whose record gives a modal mass m > 0 is scaled by 1/√m;
* a record with modal mass 0 (pyuff's and many exporters' "not given") is *assumed* to be
  mass-normalised already: test data scaled otherwise then have wrong modal amplitudes (the
  frequencies and shapes are unaffected). ``info["mass_normalisation"]`` says which applied;
* complex modes are kept as written (their modal A is not used to rescale).

Coordinates and shapes are turned into the axle frame (axle along +z through the origin) given
by ``axis`` and ``centre``, so that the labels (wave number n along the outermost nodes,
dominant direction) mean what they mean for our models.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..eigen.modes import RIGID_BODY_HZ, ModalBasis, label_modes
from .matrices import InteropError, axle_frame, tread_line

__all__ = ["MeasuredModes", "read_uff_modes"]

TREAD_RTOL = 1e-3
"""Nodes within this fraction of the largest radius form the tread line (measured geometry is
written to ~6 digits: dataset 15 is single precision)."""


@dataclass(frozen=True, eq=False)
class MeasuredModes:
    """Modes read from a file, in the axle frame.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (nmodes,)
        Natural (real modes) or damped (complex modes, Im λ / 2π) frequencies (Hz).
    damping_ratio : ndarray, shape (nmodes,)
        Viscous ratio ζ of each record (real modes) or -Re λ / |λ| (complex modes).
    shapes : ndarray, shape (3 nnodes, nmodes), real or complex
        ``shapes[3 p + c, k]``: component c of node p, mass-normalised as the module says.
    coords : ndarray, shape (nnodes, 3)
        Node positions in the axle frame (m).
    node_labels : ndarray of int
        The file's node numbers, in the order of ``coords``.
    complex_modes : bool
    n : ndarray of int
        Circumferential wave number (largest Fourier coefficient along the tread line).
    direction : tuple of str
        Dominant direction ("radial", "tangential", "axial"); nodes weigh equally.
    info : dict
        ``source``, ``mass_normalisation`` and the records' ID lines.
    """

    frequencies_hz: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray
    coords: np.ndarray
    node_labels: np.ndarray
    complex_modes: bool
    n: np.ndarray
    direction: tuple
    tread_nodes: np.ndarray
    tread_beta: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def nmodes(self) -> int:
        return self.frequencies_hz.size

    def basis(self, *, name: str = "measured") -> ModalBasis:
        """The real modes as a :class:`ModalBasis` (no convective operators: Ω = 0 only).

        Raises
        ------
        ValueError
            For complex modes (a ModalBasis holds real, mass-normalised shapes).
        """
        if self.complex_modes:
            raise ValueError(
                "complex measured modes (UFF 55 analysis type 3/7) have no real mass-normalised "
                "basis; use .shapes and .frequencies_hz directly"
            )
        omega = 2 * np.pi * self.frequencies_hz
        return ModalBasis(
            model=name,
            omega=omega,
            shapes=self.shapes,
            coords=self.coords,
            free_dofs=np.arange(self.shapes.shape[0]),
            n=self.n,
            direction=self.direction,
            rigid=self.frequencies_hz < RIGID_BODY_HZ,
            tread_nodes=self.tread_nodes,
            tread_beta=self.tread_beta,
            info=dict(self.info),
        )


def _geometry(sets: list[dict], path: Path) -> tuple[np.ndarray, np.ndarray]:
    for kind in (2411, 15):
        for s in sets:
            if s["type"] == kind:
                labels = np.asarray(s["node_nums"]).astype(np.int64)
                x = np.column_stack([s["x"], s["y"], s["z"]]).astype(float)
                if not np.all(np.isfinite(x)):
                    bad = int(labels[~np.isfinite(x).all(axis=1)][0])
                    raise InteropError(f"{path}: dataset {kind}: node {bad} has NaN coordinates")
                uniq, counts = np.unique(labels, return_counts=True)
                if (counts > 1).any():
                    dup = int(uniq[counts > 1][0])
                    raise InteropError(f"{path}: dataset {kind}: node {dup} is defined twice")
                return labels, x
    raise InteropError(f"{path}: no node geometry (dataset 15 or 2411) in the file")


def read_uff_modes(
    path: str | Path,
    *,
    axis=None,
    centre=None,
) -> MeasuredModes:
    """Modes from a UFF file (dataset 55 on the geometry of 2411 or 15).

    Parameters
    ----------
    path : str or Path
    axis, centre : array_like, optional
        The axle direction and a point on it (default +z through the origin).

    Raises
    ------
    InteropError
        One message naming the file, the record (1-based dataset-55 record) and what is wrong.
    """
    import pyuff

    path = Path(path)
    if not path.is_file():
        raise InteropError(f"{path}: no such file")
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exception on every malformed block
        raise InteropError(f"{path}: not a readable UFF file ({exc})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    labels, x = _geometry(sets, path)
    records = [s for s in sets if s["type"] == 55]
    if not records:
        raise InteropError(f"{path}: no mode shapes (dataset 55) in the file")
    kinds = {int(r["analysis_type"]) for r in records}
    if not kinds <= {2, 3, 7}:
        raise InteropError(
            f"{path}: dataset 55 analysis type {sorted(kinds - {2, 3, 7})[0]} is not a mode "
            "(2 real, 3/7 complex)"
        )
    if len(kinds) > 1 and 2 in kinds:
        raise InteropError(f"{path}: dataset 55 mixes real (2) and complex (3/7) modes")
    complex_modes = 2 not in kinds
    pos = {int(k): i for i, k in enumerate(labels)}
    nodes = np.asarray(records[0]["node_nums"]).astype(np.int64)
    shapes, freqs, zeta, normalised = [], [], [], []
    for k, rec in enumerate(records, 1):
        where = f"{path}: dataset 55 record {k} (mode {rec.get('mode_n', k)})"
        these = np.asarray(rec["node_nums"]).astype(np.int64)
        if these.shape != nodes.shape or (these != nodes).any():
            raise InteropError(f"{where}: its nodes differ from those of record 1")
        missing = [int(n) for n in these if int(n) not in pos]
        if missing:
            raise InteropError(f"{where}: node {missing[0]} is not in the geometry")
        r = np.column_stack([rec["r1"], rec["r2"], rec["r3"]])
        if not np.all(np.isfinite(r)):
            bad = int(these[~np.isfinite(r).all(axis=1)][0])
            raise InteropError(f"{where}: node {bad} has NaN or inf values")
        if complex_modes:
            lam = complex(rec["eig"])
            if not (np.isfinite(lam) and lam.imag > 0):
                raise InteropError(f"{where}: eigenvalue {lam} needs Im λ > 0 (rad/s)")
            freqs.append(lam.imag / (2 * np.pi))
            zeta.append(-lam.real / abs(lam))
            normalised.append("as written")
        else:
            f = float(rec["freq"])
            m = float(rec.get("modal_m", 0.0) or 0.0)
            if not (np.isfinite(f) and f >= 0):
                raise InteropError(f"{where}: frequency {f} Hz must be finite and >= 0")
            if not (np.isfinite(m) and m >= 0):
                raise InteropError(f"{where}: modal mass {m} must be finite and >= 0")
            if m > 0:
                r = r / np.sqrt(m)
                normalised.append("scaled by the file's modal mass")
            else:
                normalised.append("assumed (the file gives no modal mass)")
            freqs.append(f)
            zeta.append(float(rec.get("modal_damp_vis", 0.0) or 0.0))
        shapes.append(r)
    idx = np.array([pos[int(n)] for n in nodes])
    rot, c = axle_frame(axis, centre, 3)
    coords = (x[idx] - c) @ rot.T
    phi = np.stack([s @ rot.T for s in shapes], axis=-1).reshape(3 * nodes.size, len(shapes))
    tread, beta = tread_line(coords, rtol=TREAD_RTOL)
    if tread.size < 3:
        raise InteropError(
            f"{path}: only {tread.size} outermost node(s) about the axle: the wave number needs "
            "at least 3 (check axis/centre)"
        )
    n, direction = label_modes(coords, phi, tread, beta, np.ones(nodes.size))
    return MeasuredModes(
        frequencies_hz=np.asarray(freqs),
        damping_ratio=np.asarray(zeta),
        shapes=phi,
        coords=coords,
        node_labels=nodes,
        complex_modes=complex_modes,
        n=n,
        direction=direction,
        tread_nodes=tread,
        tread_beta=beta,
        info={
            "source": str(path),
            "mass_normalisation": sorted(set(normalised)),
            "id": [str(r.get("id2", "")).strip() for r in records],
        },
    )
