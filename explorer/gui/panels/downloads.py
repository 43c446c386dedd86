"""Downloads of the operating point: mode shapes (VTU), complex modes (UFF 55), FRF (UFF 58).

Every file is built on the server from the result the worker last showed, in a fresh temporary
folder that is removed afterwards, and sent with viser's ``send_file_download``; no client value
names a path or a file name (the names are fixed here). The FRF is the radial point FRF at the
contact patch (β = −90°) of the FRF panel's rotating model, 900 points to its frequency range.
"""

from __future__ import annotations

import io
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from tyremodal.solver.fe.model import fe_mesh
from tyremodal.solver.interop.uff import write_uff55, write_uff58
from tyremodal.solver.interop.vtk import write_mode_vtus
from tyremodal.solver.rolling.frf import tread_node_at

from .base import Panel, PanelHost

__all__ = ["DownloadsPanel", "complex_modes_uff55", "frf_uff58", "mode_shapes_vtu_zip"]

CONTACT_BETA = -np.pi / 2
"""Drive and response angle of the downloaded FRF (rad): the contact patch."""


def _label(fast) -> str:
    return f"tyre-modal {fast.bundle.preset.name} at {fast.speed:.6g} rad/s"


def complex_modes_uff55(fast) -> bytes:
    """The complex modes of a result as UFF 55 (with the node geometry, dataset 2411)."""
    basis = fast.bundle.basis
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "modes.uff"
        write_uff55(
            path,
            coords=basis.coords,
            shapes=fast.modes.physical(basis),
            eigenvalues=fast.modes.eigenvalues,
            description=_label(fast),
        )
        return path.read_bytes()


def mode_shapes_vtu_zip(fast) -> bytes:
    """The complex mode shapes of a result, one VTU per mode, in a zip."""
    preset = fast.bundle.preset
    mesh = fe_mesh(preset)
    basis = fast.bundle.basis
    if mesh.coords.shape != basis.coords.shape or not np.allclose(mesh.coords, basis.coords):
        raise ValueError(f"the mesh of {preset.name} does not match its modal basis")
    with tempfile.TemporaryDirectory() as tmp:
        paths = write_mode_vtus(
            tmp,
            mesh=mesh,
            shapes=fast.modes.physical(basis),
            frequencies_hz=fast.modes.eigenvalues.imag / (2 * np.pi),
        )
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
            for p in paths:
                zf.write(p, arcname=p.name)
        return buf.getvalue()


def frf_uff58(engine, fast) -> bytes:
    """The radial point FRF at the contact patch as UFF 58 (with the node geometry)."""
    res = engine.point_frf(fast, drive_beta=CONTACT_BETA, direction="radial")
    basis = fast.bundle.basis
    node = int(tread_node_at(basis, CONTACT_BETA))
    f = res.frequencies_hz
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "frf.uff"
        write_uff58(
            path,
            frequencies_hz=f,
            frf=res.frf[:, 0, :],
            response_nodes=[node],
            response_directions=["radial"],
            reference_node=node,
            reference_direction="radial",
            coords=basis.coords,
            kind=res.kind,
            description=_label(fast),
        )
        return path.read_bytes()


class DownloadsPanel(Panel):
    """Three buttons: mode shapes (VTU zip), complex modes (UFF 55), FRF (UFF 58)."""

    title = "Downloads"
    fast = True

    def __init__(self) -> None:
        self._fast = None
        self.sent: list[str] = []  # names of the files sent (for the tests)

    def build(self, app: PanelHost) -> None:
        import viser

        gui = app.server.gui
        self.note = gui.add_markdown("Files of the operating point shown, built on the server.")
        buttons = {
            "tyre-modal-modes-vtu.zip": ("Mode shapes (VTU, zip)", mode_shapes_vtu_zip),
            "tyre-modal-modes.uff": ("Complex modes (UFF 55)", complex_modes_uff55),
            "tyre-modal-frf.uff": (
                "FRF at the contact (UFF 58)",
                lambda f: frf_uff58(app.engine, f),
            ),
        }
        self.buttons = {}
        for name, (label, make) in buttons.items():
            button = gui.add_button(label, icon=viser.Icon.DOWNLOAD)
            self.buttons[name] = button
            button.on_click(self._sender(app, name, make))

    def _sender(self, app: PanelHost, name: str, make):
        def send(event) -> None:
            fast = self._fast
            if fast is None:
                self.note.content = "No result yet: wait for the modes."
                return
            try:
                data = make(fast)
            except ValueError as exc:  # e.g. the FRF refused at an unstable speed
                self.note.content = f"Download refused: {exc}"
                return
            target = event.client if event.client is not None else app.server
            target.send_file_download(name, data, save_immediately=True)
            self.sent.append(name)

        return send

    def compute(self, app: PanelHost, fast, check):
        return None

    def show(self, app: PanelHost, fast, data) -> None:
        self._fast = fast

    def clear(self, app: PanelHost, message: str) -> None:
        self._fast = None
