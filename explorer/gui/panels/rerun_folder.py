"""The Recording (rerun) folder of the controls: an ``.rrd`` of the selected mode.

:func:`build` adds ``cycles``, ``download`` and ``rerun_note`` to the host; :func:`wire`
connects them; :func:`mode_recording` makes the file.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import viser

from ...recording import APP_MODE, mode_blueprint, record_mode, rrd_bytes
from ..state import VIEW_FIELDS
from .base import on_input

if TYPE_CHECKING:  # pragma: no cover
    from ..engine import FastResult
    from ..state import ViewState
    from .base import PanelHost

__all__ = ["build", "mode_recording", "wire"]

_FIELD = {f.name: f for f in VIEW_FIELDS}


def build(app: PanelHost) -> None:
    """Add the Recording folder's controls to ``app`` (inside the current GUI container)."""
    gui = app.server.gui
    with gui.add_folder("Recording (rerun)", expand_by_default=False):
        fy = _FIELD["cycles"]
        app.cycles = gui.add_slider(fy.label, fy.lo, fy.hi, 1, 3)
        app.download = gui.add_button("Download .rrd", icon=viser.Icon.DOWNLOAD)
        app.rerun_note = gui.add_markdown(
            app.rerun_message
            or "Records the selected mode in physical time: mesh, modal amplitudes, "
            "contact-node displacement."
        )


def wire(app: PanelHost) -> None:
    """Connect the Recording folder's controls."""
    on_input(app, app.cycles, lambda v: app.set_view(cycles=v))

    @app.download.on_click
    def _(event):
        data = app.recording_bytes()
        if data is None:
            return
        name = f"tyre-modal-{app.result.bundle.preset.name}.rrd"
        target = event.client if event.client is not None else app.server
        target.send_file_download(name, data, save_immediately=True)  # one click


def mode_recording(fast: FastResult | None, view: ViewState) -> bytes | None:
    """An ``.rrd`` of the selected mode of ``fast`` in physical time (``view``: the selection,
    amplitude and number of cycles), or None without a result."""
    if fast is None:
        return None
    v = view.snapshot()
    index = min(v.mode_index, fast.modes.eigenvalues.size - 1)
    return rrd_bytes(
        lambda rec: record_mode(
            rec,
            fast,
            index,
            amplitude_fraction=max(v.amplitude_pct, 0.5) / 100.0,
            cycles=float(v.cycles),
        ),
        blueprint=mode_blueprint(
            radius=fast.bundle.radius, frequency_hz=float(fast.modes.frequencies_hz[index])
        ),
        application_id=APP_MODE,
    )
