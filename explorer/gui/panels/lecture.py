"""The Lecture folder of the controls: ready-made demo scenes, reset, screenshot and export.

:func:`build` adds the folder's controls to the host (``scene_dd``, ``scene_note``,
``reset_button``, ``screenshot_button``, ``export_button``); :func:`wire` connects them;
:func:`load_scene` is what choosing a scene does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import viser

from ..scenes import SCENES, Scene, get_scene
from ..state import InputError
from .base import on_input

if TYPE_CHECKING:  # pragma: no cover
    from .base import PanelHost

__all__ = ["DEFAULT_CAMERA", "NO_SCENE", "build", "load_scene", "set_camera", "wire"]

NO_SCENE = "— choose a demo —"
DEFAULT_CAMERA = ((0.46, 0.26, 0.80), (0.0, -0.05, 0.0))
"""Camera position and look-at point (m, y up) a client starts with."""


def build(app: PanelHost) -> None:
    """Add the Lecture folder's controls to ``app`` (inside the current GUI container)."""
    gui = app.server.gui
    with gui.add_folder("Lecture"):
        app.scene_dd = gui.add_dropdown(
            "Scene",
            [NO_SCENE, *(s.title for s in SCENES)],
            initial_value=NO_SCENE,
            hint="a ready-made demo: model, operating point, mode, camera and a few words",
        )
        app.scene_note = gui.add_markdown("")
        app.reset_button = gui.add_button(
            "Reset to defaults", icon=viser.Icon.REFRESH, hint="model, operating point, view"
        )
        app.screenshot_button = gui.add_button(
            "Screenshot (PNG)", icon=viser.Icon.CAMERA, hint="the 3D view as you see it"
        )
        app.export_button = gui.add_button(
            "Export table + plots (.zip)",
            icon=viser.Icon.DOWNLOAD,
            hint="modes.csv and the Campbell, FRF and dispersion PNGs",
        )


def send_download(app: PanelHost, event, name: str, make) -> None:
    """Send ``make(event.client)`` as the file ``name`` to the clicking client (or every client);
    an export that fails (no result yet, a render timeout) is shown instead."""
    try:
        data = make(event.client)
    except (ValueError, TimeoutError) as exc:
        app.show_error(f"export failed: {exc}")
        return
    target = event.client if event.client is not None else app.server
    target.send_file_download(name, data, save_immediately=True)


def wire(app: PanelHost) -> None:
    """Connect the Lecture folder's controls."""
    on_input(app, app.scene_dd, lambda label: select_scene(app, label))

    @app.reset_button.on_click
    def _(event):
        app.reset()

    @app.screenshot_button.on_click
    def _(event):
        if event.client is None:
            return
        send_download(app, event, "tyre-modal-view.png", app.screenshot_png)

    @app.export_button.on_click
    def _(event):
        send_download(app, event, "tyre-modal-export.zip", lambda client: app.plots_zip())


def select_scene(app: PanelHost, label) -> None:
    """The Scene dropdown's choice ``label`` (a scene title; the placeholder does nothing).

    Raises
    ------
    InputError
        ``label`` is no listed scene.
    """
    if label == NO_SCENE:
        return
    scene = next((s for s in SCENES if s.title == label), None)
    if scene is None:
        raise InputError("scene", f"Scene = {label!r} refused: choose a listed scene")
    app.load_scene(scene.name)


def set_camera(app: PanelHost, position, look_at) -> None:
    """Point the initial camera and every connected client's camera (m, y up)."""
    cam = app.server.initial_camera
    cam.position, cam.look_at = position, look_at
    for client in app.server.get_clients().values():
        client.camera.position = position
        client.camera.look_at = look_at


def load_scene(app: PanelHost, name: str) -> int:
    """Load the scene ``name`` (:mod:`tyremodal.explorer.gui.scenes`): its model and operating point
    (validated like any input), the mode to animate, the camera and its text; a scene with a
    transient run configures and starts it. The request number."""
    scene: Scene = get_scene(name)
    app.hand_back_view()
    app.pending_mode = (scene.n, scene.direction)
    app.current_scene = scene
    app.side_by_side.set_enabled(scene.side_by_side)
    with app.muted():
        app.scene_dd.value = scene.title
    app.scene_note.content = f"**{scene.title}.** {scene.text}"
    set_camera(app, scene.camera_position, scene.camera_look_at)
    gen = app.set_params(
        model=scene.model,
        speed_kmh=scene.speed_kmh,
        load_n=scene.load_n,
        centrifugal=scene.centrifugal,
        campbell_fmax_hz=scene.campbell_fmax_hz,
        pressure_kpa=None,
        cavity_radius_m=None,
    )
    if scene.transient is not None:
        for panel in app.panels:
            configure = getattr(panel, "configure_run", None)
            if configure is not None:
                gen = configure(scene.transient, run=True) or gen
    return gen
