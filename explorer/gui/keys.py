"""Keyboard shortcuts of the explorer, through viser's command palette (``gui.add_command``).

viser 1.1 has no raw key events for an app, but its (experimental) command palette binds a
*hotkey* to a command: the page listens for the key (Mantine's ``useHotkeys``, which ignores keys
typed into text and number fields) and sends the command's id, as a button click sends its own;
the server runs the callback only for a command it registered and has not disabled. No script of
ours runs in the page. The same commands are listed in the palette (Ctrl/Cmd+K).

Keys taken by viser itself are not bound: W A S D Q E move the camera and the arrow keys orbit
it (``client/src/CameraControls.tsx``, ``CAMERA_MOVEMENT_KEYS``), so next / previous mode are
N / P rather than → / ←.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = ["SHORTCUTS", "Shortcut", "Shortcuts", "install_shortcuts", "legend_markdown"]


@dataclass(frozen=True)
class Shortcut:
    """One key of the explorer.

    Attributes
    ----------
    key : str
        viser's hotkey name (``viser._messages.HotkeyKey``: "space", "N", ...).
    shown : str
        The key as the legend writes it.
    label : str
        The command's name in the palette (the button it stands for, where there is one).
    action : str
        Name of the :class:`Shortcuts` method it runs.
    """

    key: str
    shown: str
    label: str
    action: str


SHORTCUTS: tuple[Shortcut, ...] = (
    Shortcut("space", "Space", "Play / pause", "play_pause"),
    Shortcut("N", "N", "Next mode", "next_mode"),
    Shortcut("P", "P", "Previous mode", "previous_mode"),
    Shortcut("B", "B", "Forward ⇄ backward", "partner"),
    Shortcut("R", "R", "Reset camera", "reset_camera"),
)
"""The keys, in the order of the legend."""


def legend_markdown() -> str:
    """The shortcut legend shown beside the animation buttons."""
    keys = " · ".join(f"**{s.shown}** {s.label.lower()}" for s in SHORTCUTS)
    return f"⌨ Keys (click the 3D view first): {keys} · **Ctrl+K** all commands"


class Shortcuts:
    """The registered commands of one app and what they do (the buttons' own actions).

    Parameters
    ----------
    app : ExplorerApp
        Provides ``server``, ``view``, ``scene_owner``, ``set_view``, ``step_mode`` and
        ``partner_mode``.
    """

    def __init__(self, app: Any) -> None:
        self.app = app
        self.triggered: dict[str, int] = {s.action: 0 for s in SHORTCUTS}
        self.commands = {}
        gui = app.server.gui
        for s in SHORTCUTS:
            handle = gui.add_command(s.label, description=f"key: {s.shown}", hotkey=s.key)
            handle.on_trigger(self._callback(s.action))
            self.commands[s.action] = handle
        self.note = gui.add_markdown(legend_markdown())

    def _callback(self, action: str) -> Callable:
        run = getattr(self, action)

        def cb(event) -> None:
            self.triggered[action] += 1
            run(event.client)

        return cb

    def play_pause(self, client=None) -> None:
        """Space: what the Play / Pause button does (nothing while a panel owns the 3D view,
        where that button is disabled)."""
        if self.app.scene_owner is not None:
            return
        self.app.set_view(playing=not self.app.view.playing)

    def next_mode(self, client=None) -> None:
        """N: the next mode of the table (the *Next mode* button)."""
        self.app.step_mode(+1)

    def previous_mode(self, client=None) -> None:
        """P: the previous mode (the *Previous mode* button)."""
        self.app.step_mode(-1)

    def partner(self, client=None) -> None:
        """B: the same n travelling the other way (the *Forward ⇄ backward* button)."""
        self.app.partner_mode()

    def reset_camera(self, client=None) -> None:
        """R: the camera of the client who pressed it back to the view's start (the scene's
        camera, or the explorer's default: what ``server.initial_camera`` holds)."""
        if client is None:
            return
        cam = self.app.server.initial_camera
        client.camera.position = tuple(cam.position)
        client.camera.look_at = tuple(cam.look_at)


def install_shortcuts(app: Any) -> Shortcuts:
    """Register the explorer's keys on ``app``'s server and add their legend (at the current
    place of the GUI: call it inside the Animation folder)."""
    return Shortcuts(app)
