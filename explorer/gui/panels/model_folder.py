"""The Model folder of the controls: the preset, a preset upload, the model's note, and the
progress bar with its Cancel button for a basis that takes a while.

:func:`build` adds ``model_dd``, ``upload_preset``, ``model_note``, ``progress`` and
``cancel_button`` to the host; :func:`wire` connects them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import viser

from ..userfiles import UserFileError
from .base import on_input

if TYPE_CHECKING:  # pragma: no cover
    from .base import PanelHost

__all__ = ["add_preset_upload", "build", "end_progress", "show_progress", "wire"]


def build(app: PanelHost) -> None:
    """Add the Model folder's controls to ``app`` (inside the current GUI container)."""
    gui = app.server.gui
    with gui.add_folder("Model"):
        app.model_dd = gui.add_dropdown(
            "Preset", app.catalogue.model_names(), initial_value=app.params.model
        )
        app.upload_preset = gui.add_upload_button(
            "Upload preset (.toml)",
            icon=viser.Icon.FILE_UPLOAD,
            mime_type=".toml",
            hint="a preset file from your computer, parsed on the server in memory "
            "(at most 1 MB); it joins the Preset list",
        )
        app.model_note = gui.add_markdown("")
        app.progress = gui.add_progress_bar(0.0, animated=True, visible=False)
        app.cancel_button = gui.add_button(
            "Cancel computation", color="red", icon=viser.Icon.X, visible=False
        )


def wire(app: PanelHost) -> None:
    """Connect the Model folder's controls."""
    on_input(
        app,
        app.model_dd,
        lambda v: app.set_params(model=v, pressure_kpa=None, cavity_radius_m=None),
    )

    @app.upload_preset.on_upload
    def _(event):
        f = app.upload_preset.value
        app.user_input(app.upload_preset, app.add_preset_upload, (f.name, f.content))

    @app.cancel_button.on_click
    def _(event):
        app.cancel_event.set()


def add_preset_upload(app: PanelHost, upload: tuple[str, bytes]) -> str:
    """An uploaded preset (file name, bytes): parsed in memory, added to the Preset list and
    chosen; the catalogue key.

    Raises
    ------
    UserFileError
        The file's own problem (not TOML, not a preset, too big); nothing changes.
    """
    name, content = upload
    try:
        key = app.catalogue.add_preset_upload(name, content)
    except ValueError as exc:  # PresetError, UserFileError: the file's own problem
        raise UserFileError(str(exc)) from None
    with app.muted():
        app.model_dd.options = app.catalogue.model_names()
    app.set_params(model=key, pressure_kpa=None, cavity_radius_m=None)
    return key


def show_progress(app: PanelHost, fraction: float | None, text: str) -> None:
    """Show the basis's progress (``fraction`` in [0, 1], None: unknown) and the Cancel button."""
    app.progress.visible = True
    app.progress.animated = fraction is None
    app.progress.value = 100.0 if fraction is None else float(100 * fraction)
    app.cancel_button.visible = True
    app.model_note.content = f"⏳ {text}"


def end_progress(app: PanelHost) -> None:
    """Hide the progress bar and the Cancel button."""
    if app.progress.visible:
        app.progress.visible = False
        app.cancel_button.visible = False
