"""Frequency responses of the rotating reduced model: FRFs, hub force, dispersion maps.

With the state matrix diagonalised once, A = V Λ V⁻¹, the receptance between physical outputs
y = S_out u and inputs f = S_inᵀ F is

    H(iω) = S_out Φ V₁ diag(1/(iω − λ_k)) (V⁻¹)₂ Φᵀ S_inᵀ

(V₁: displacement rows of V; (V⁻¹)₂: velocity columns of V⁻¹), so 1000 frequencies of 200 modes
cost one small einsum. Mobility and accelerance are iω H and −ω² H.

Dispersion map (thesis figs. 4.9, 6.4): FRFs from a radial drive at the tread to the radial
response of every tread node, Fourier-transformed around the circumference (relative angle
β − β_drive): ``Ĥ(n, f) = (1/2π) Σ_j w_j H(β_j, f) e^{+in(β_j − β_d)}``. Positive n are waves
travelling with the rotation (downstream, e^{i(ωt − nβ)}), with k = n/a. The Kim–Bolton lines
``f = f_s + n Ω / 2π`` (pure transport of the standing-tyre frequencies f_s) are returned as a
reference overlay, not as the model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..eigen.modes import ModalBasis, angle_weights
from ..results_io import SavedResult, ordered_dict
from .rotating import ComplexModes, RotatingModel
from .speed import kmh_from_omega
from .stability import StabilityReport, check_stable

__all__ = [
    "UNITS",
    "DispersionResult",
    "FRFResult",
    "dispersion",
    "frf",
    "hub_frf",
    "probe",
    "tread_node_at",
]

UNITS = {
    "receptance": "m/N",
    "mobility": "m/s/N",
    "accelerance": "m/s²/N",
    "hub force": "N/N",
}
"""Unit of an FRF by its kind."""

_DIRS = {"radial": 0, "tangential": 1, "axial": 2}
_KINDS = {"receptance": 0, "mobility": 1, "accelerance": 2}


def tread_node_at(basis: ModalBasis, beta: float) -> int:
    """The tread-line node nearest to angle β (rad)."""
    d = np.angle(np.exp(1j * (basis.tread_beta - beta)))
    return int(basis.tread_nodes[np.argmin(np.abs(d))])


def probe(basis: ModalBasis, node: int, direction: str | np.ndarray) -> np.ndarray:
    """A unit DOF-space vector for a node and a direction.

    Parameters
    ----------
    node : int
        Node index.
    direction : {"radial", "tangential", "axial", "x", "y", "z"} or array of shape (dim,)
        Cylindrical directions are taken at the node's reference position.
    """
    dim = basis.dim
    x = basis.coords[node]
    if isinstance(direction, str):
        r = np.hypot(x[0], x[1])
        er = np.array([x[0] / r, x[1] / r, 0.0])[:dim]
        et = np.array([-x[1] / r, x[0] / r, 0.0])[:dim]
        table = {"radial": er, "tangential": et, "x": np.eye(3)[0][:dim], "y": np.eye(3)[1][:dim]}
        if dim == 3:
            table["axial"] = table["z"] = np.array([0.0, 0.0, 1.0])
        if direction not in table:
            raise ValueError(
                f"direction {direction!r} must be one of {sorted(table)} for a {dim}D model"
            )
        vec = table[direction]
    else:
        vec = np.asarray(direction, dtype=float)
        if vec.shape != (dim,) or not np.linalg.norm(vec) > 0:
            raise ValueError(f"direction must be a non-zero vector of length {dim}")
        vec = vec / np.linalg.norm(vec)
    out = np.zeros(basis.ndof)
    out[dim * node : dim * node + dim] = vec
    return out


@dataclass(frozen=True, eq=False)
class FRFResult(SavedResult):
    """Frequency response functions.

    Attributes
    ----------
    omega : ndarray, shape (nf,)
        Angular frequencies (rad/s).
    frf : ndarray, complex, shape (nout, nin, nf)
        Response per unit input: m/N (receptance), m/s/N (mobility), m/s²/N (accelerance), or N/N.
    kind : str
    speed : float
        Ω (rad/s).
    stability : StabilityReport or None
        Stability of the model at Ω (:mod:`tyremodal.solver.rolling.stability`).
    context : dict
        Where the result comes from, JSON-ready (:meth:`with_context`): e.g. ``model``,
        ``rolling_radius_m`` (R_e, m: adds ``speed_kmh`` to :meth:`to_dict`), ``drive``,
        ``response`` and ``outputs`` (one name per output, used as CSV column prefixes).

    Notes
    -----
    :meth:`to_dict` is the ``tyremodal frf --json`` object; :meth:`save` / :meth:`load` write
    and read every field as npz (:mod:`tyremodal.solver.results_io`); :meth:`to_csv` writes
    frequency × (``real``, ``imag``, ``magnitude`` in the unit of :attr:`units`, ``phase_deg``) per
    output, prefixed by the output's name when there are several. Plots:
    ``tyremodal.explorer.plots.plot_frf``.
    """

    omega: np.ndarray
    frf: np.ndarray
    kind: str
    speed: float
    stability: StabilityReport | None = None
    context: dict = field(default_factory=dict)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)

    @property
    def units(self) -> str:
        """Unit of the response per unit input, by :attr:`kind` (:data:`UNITS`)."""
        return UNITS.get(self.kind, "")

    def to_dict(self) -> dict:
        """The CLI's ``--json`` object: the context's model fields, Ω (and v in km/h with a
        rolling radius in the context), the stability fields, the FRF as real and imaginary
        parts ``[out][in][freq]``, its unit, then the rest of the context."""
        own = {"speed_rad_s": self.speed}
        if self.stability is not None:
            own.update(self.stability.to_dict())
        own |= {
            "kind": self.kind,
            "frequencies_hz": self.frequencies_hz.tolist(),
            "real": self.frf.real.tolist(),
            "imag": self.frf.imag.tolist(),
        }
        context = dict(self.context)
        if not context:
            return own
        radius = context.get("rolling_radius_m")
        context["speed_rad_s"] = float(self.speed)
        if radius is not None:
            context["speed_kmh"] = float(kmh_from_omega(float(self.speed), radius_m=radius))
        context["units"] = self.units
        return ordered_dict(
            own,
            context,
            leading=(
                "model",
                "rolling_radius_m",
                "speed_rad_s",
                "speed_kmh",
                "centrifugal",
                "prestress_model",
                "prestress_state_speed_rad_s",
                "prestress_range_rad_s",
            ),
            trailing=("units", "drive", "response", "outputs"),
        )

    def csv_columns(self) -> list[tuple[str, np.ndarray]]:
        """Frequency (Hz) and, per (output, input), real and imaginary part, magnitude (in
        :attr:`units`) and phase (degrees)."""
        nout, nin = self.frf.shape[:2]
        names = list(self.context.get("outputs") or [f"out{o}" for o in range(nout)])
        if len(names) != nout:
            names = [f"out{o}" for o in range(nout)]
        cols = [("frequency_hz", self.frequencies_hz)]
        for o in range(nout):
            for i in range(nin):
                pre = names[o] + (f"_in{i}" if nin > 1 else "") + "_" if nout * nin > 1 else ""
                h = self.frf[o, i]
                cols += [
                    (f"{pre}real", h.real),
                    (f"{pre}imag", h.imag),
                    (f"{pre}magnitude", np.abs(h)),
                    (f"{pre}phase_deg", np.degrees(np.angle(h))),
                ]
        return cols


MAX_CONDITION = 1e8
"""Above this condition number of the eigenvector matrix the state matrix is treated as defective
(e.g. a free ring's rigid-body modes at Ω = 0: double zero eigenvalues with one eigenvector) and
responses are computed by direct solves instead of the modal expansion."""


def _modal_terms(rot: RotatingModel):
    lam, v, vinv = rot.diagonalise()
    m = rot.nmodes
    return lam, v[:m], vinv[:, m:]


def _defective(rot: RotatingModel) -> bool:
    return rot.eigenvector_condition() > MAX_CONDITION


def _direct_modal_response(rot: RotatingModel, omega: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """η(ω) = (K̃ − ω²I + iωC̃)⁻¹ rhs by direct solves, shape (m, nin, nf)."""
    m = rot.nmodes
    out = np.empty((m, rhs.shape[1], omega.size), dtype=complex)
    eye = np.eye(m)
    for i0 in range(0, omega.size, 64):
        w = omega[i0 : i0 + 64]
        a = (
            rot.stiffness[None]
            - (w**2)[:, None, None] * eye[None]
            + 1j * w[:, None, None] * rot.damping_matrix[None]
        )
        out[:, :, i0 : i0 + 64] = np.moveaxis(
            np.linalg.solve(a, np.broadcast_to(rhs, (w.size, *rhs.shape))), 0, -1
        )
    return out


def _modal_response(rot: RotatingModel, omega: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Modal displacement per unit input, shape (m, nin, nf); ``forces`` = Φᵀ S_inᵀ (m, nin)."""
    if _defective(rot):
        return _direct_modal_response(rot, omega, forces)
    lam, v1, w2 = _modal_terms(rot)
    resolvent = 1.0 / (1j * omega[None, :] - lam[:, None])
    return np.einsum("mk,ki,kf->mif", v1, w2 @ forces, resolvent)


def _kind_factor(kind: str, omega: np.ndarray) -> np.ndarray:
    if kind not in _KINDS:
        raise ValueError(f"kind {kind!r} must be one of {sorted(_KINDS)}")
    return {
        "receptance": 1.0 + 0j * omega,
        "mobility": 1j * omega,
        "accelerance": -(omega**2) + 0j,
    }[kind]


def _check_omega(omega) -> np.ndarray:
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if omega.ndim != 1 or not np.all(np.isfinite(omega)):
        raise ValueError("frequencies must be a finite 1-D array")
    return omega


def frf(
    rot: RotatingModel,
    omega,
    *,
    outputs: np.ndarray,
    inputs: np.ndarray,
    kind: str = "receptance",
    allow_unstable: bool = False,
) -> FRFResult:
    """FRFs between physical outputs and inputs of a rotating reduced model.

    Parameters
    ----------
    rot : RotatingModel
    omega : array_like
        Angular frequencies (rad/s).
    outputs, inputs : ndarray, shape (nout, ndof) and (nin, ndof)
        Rows are DOF-space vectors (see :func:`probe`); a 1-D vector is one row.
    kind : {"receptance", "mobility", "accelerance"}
    allow_unstable : bool
        Compute even when the model is unstable at its speed (an FRF then describes no steady
        state); by default that raises
        :class:`tyremodal.solver.rolling.stability.UnstableSpeedError`.
    """
    omega = _check_omega(omega)
    stability = check_stable(rot, allow_unstable=allow_unstable)
    outputs = np.atleast_2d(outputs)
    inputs = np.atleast_2d(inputs)
    phi = rot.basis.shapes
    if _defective(rot):
        eta = _direct_modal_response(rot, omega, phi.T @ inputs.T)
        h = np.einsum("om,mif->oif", outputs @ phi, eta)
    else:
        lam, v1, w2 = _modal_terms(rot)
        left = (outputs @ phi) @ v1  # (nout, 2m)
        right = w2 @ (phi.T @ inputs.T)  # (2m, nin)
        resolvent = 1.0 / (1j * omega[None, :] - lam[:, None])  # (2m, nf)
        h = np.einsum("ok,ki,kf->oif", left, right, resolvent)
    h *= _kind_factor(kind, omega)[None, None, :]
    return FRFResult(omega=omega, frf=h, kind=kind, speed=rot.speed, stability=stability)


def hub_frf(
    rot: RotatingModel, omega, *, inputs: np.ndarray, allow_unstable: bool = False
) -> FRFResult:
    """Force of the tyre on the hub (x, y[, z] components, N) per unit input force.

    ``allow_unstable`` as in :func:`frf`.
    """
    omega = _check_omega(omega)
    stability = check_stable(rot, allow_unstable=allow_unstable)
    inputs = np.atleast_2d(inputs)
    b = rot.basis
    ops = b.rotating
    if ops is None or not ops.has_hub:
        raise ValueError("the basis has no hub-force rows")
    eta = _modal_response(rot, omega, b.shapes.T @ inputs.T)  # (m, nin, nf)
    om = rot.speed
    k_h, m_h, b_h, w_h = ops.hub_stiffness, ops.hub_mass, ops.hub_convective, ops.hub_w
    iw = 1j * omega
    h = (
        np.einsum("dm,mif->dif", k_h - om**2 * w_h, eta)
        + np.einsum("dm,mif->dif", m_h, eta) * (iw**2)[None, None, :]
        + np.einsum("dm,mif->dif", 2 * om * b_h, eta) * iw[None, None, :]
    )
    return FRFResult(omega=omega, frf=h, kind="hub force", speed=om, stability=stability)


@dataclass(frozen=True, eq=False)
class DispersionResult(SavedResult):
    """Spatial Fourier transform of tread FRFs around the circumference.

    Attributes
    ----------
    omega : ndarray, (nf,)
        rad/s.
    n : ndarray of int, (nk,)
        Signed circumferential order; positive: travelling with the rotation.
    wavenumber : ndarray, (nk,)
        k = n / a (rad/m), a the tread radius.
    magnitude : ndarray, (nk, nf)
        |Ĥ(n, f)| (m/N).
    kim_bolton : ndarray, (nlines, nk)
        Reference lines f = f_s + nΩ/2π (Hz) for the standing-tyre frequencies f_s of the basis
        (one line per mode, evaluated at every n; NaN outside the mode's own |n|).
    speed : float
        Ω (rad/s).
    modes : ComplexModes or None
        The rotating model's complex modes at the same speed (``rot.modes()``), if attached.
    context : dict
        Where the result comes from, JSON-ready (:meth:`with_context`): e.g. ``model``,
        ``tread_radius_m``, ``rolling_radius_m`` (R_e, m: adds ``speed_kmh``).

    Notes
    -----
    :meth:`to_dict` is the ``tyremodal dispersion --json`` object; :meth:`save` / :meth:`load`
    write and read every field as npz (``magnitude`` etc. under their own names,
    :mod:`tyremodal.solver.results_io`); :meth:`to_csv` writes frequency × order (``frequency_hz``,
    then ``n{±k}_magnitude_m_per_n``). Plots: ``tyremodal.explorer.plots.plot_dispersion``.
    """

    omega: np.ndarray
    n: np.ndarray
    wavenumber: np.ndarray
    magnitude: np.ndarray
    kim_bolton: np.ndarray
    speed: float
    modes: ComplexModes | None = None
    context: dict = field(default_factory=dict)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)

    def ridge_frequency(self, n: int) -> float:
        """Frequency (Hz) of the largest |Ĥ| at order n."""
        row = self.magnitude[np.searchsorted(self.n, n)]
        return float(self.frequencies_hz[np.argmax(row)])

    def to_dict(self) -> dict:
        """The CLI's ``--json`` object: the context's model fields, Ω (and v in km/h with a
        rolling radius in the context), the map ``magnitude[n][freq]``, the Kim–Bolton lines
        (null outside a mode's own order) and the attached complex modes."""
        own = {
            "speed_rad_s": float(self.speed),
            "n": [int(k) for k in self.n],
            "wavenumber_rad_m": [float(k) for k in self.wavenumber],
            "frequencies_hz": [float(f) for f in self.frequencies_hz],
            "magnitude": self.magnitude.tolist(),
            "kim_bolton_hz": [
                [None if not np.isfinite(v) else float(v) for v in row]
                for row in np.atleast_2d(self.kim_bolton)
            ],
        }
        if self.modes is not None:
            own["modes"] = self.modes.rows()
        context = dict(self.context)
        radius = context.get("rolling_radius_m")
        if radius is not None:
            context["speed_kmh"] = float(kmh_from_omega(float(self.speed), radius_m=radius))
        if context:
            context["speed_rad_s"] = own["speed_rad_s"]
        return ordered_dict(
            own,
            context,
            leading=(
                "model",
                "speed_rad_s",
                "speed_kmh",
                "centrifugal",
                "prestress_model",
                "prestress_state_speed_rad_s",
                "prestress_range_rad_s",
                "tread_radius_m",
                "rolling_radius_m",
            ),
        )

    def csv_columns(self) -> list[tuple[str, np.ndarray]]:
        """Frequency (Hz) and |Ĥ(n, f)| (m/N) of every order n."""
        cols = [("frequency_hz", self.frequencies_hz)]
        cols += [
            (f"n{int(k):+d}_magnitude_m_per_n", self.magnitude[j]) for j, k in enumerate(self.n)
        ]
        return cols


def dispersion(
    rot: RotatingModel, omega, *, drive_beta: float = 0.0, max_order: int | None = None
) -> DispersionResult:
    """Dispersion map of the tread's radial response to a radial drive at ``drive_beta``."""
    omega = _check_omega(omega)
    b = rot.basis
    drive = tread_node_at(b, drive_beta)
    beta_d = float(np.arctan2(b.coords[drive, 1], b.coords[drive, 0]))
    # radial rows of Φ along the tread, without dense DOF-space probes
    x = b.coords[b.tread_nodes]
    er = x[:, :2] / np.hypot(x[:, 0], x[:, 1])[:, None]
    dim = b.dim
    phi_r = (
        er[:, 0, None] * b.shapes[dim * b.tread_nodes]
        + er[:, 1, None] * b.shapes[dim * b.tread_nodes + 1]
    )  # (ntread, m)
    eta = _modal_response(rot, omega, b.shapes.T @ probe(b, drive, "radial")[:, None])
    h = np.einsum("jm,mf->jf", phi_r, eta[:, 0, :])
    rel = b.tread_beta - beta_d
    w = angle_weights(b.tread_beta)
    nmax = max_order if max_order is not None else b.tread_beta.size // 2
    orders = np.arange(-nmax, nmax + 1)
    kernel = np.exp(1j * np.outer(orders, rel)) * w / (2 * np.pi)
    mag = np.abs(kernel @ h)
    radius = float(np.mean(np.hypot(b.coords[b.tread_nodes, 0], b.coords[b.tread_nodes, 1])))
    fs = b.frequencies_hz
    lines = fs[:, None] + orders[None, :] * rot.speed / (2 * np.pi)
    lines = np.where(np.abs(orders)[None, :] == b.n[:, None], lines, np.nan)
    return DispersionResult(
        omega=omega,
        n=orders,
        wavenumber=orders / radius,
        magnitude=mag,
        kim_bolton=lines,
        speed=rot.speed,
    )
