"""The Animation folder of the controls: the animated mode and how it is drawn.

:func:`build` adds ``mode_dd``, ``play_button``, ``prev_button``, ``next_button``,
``partner_button``, ``view_note``, ``amplitude``, ``rate``, ``colour_dd``, ``legend`` and
``light_box`` to the host; :func:`wire` connects them. :func:`step_index` and
:func:`partner_index` are the rules of the mode buttons.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import viser

from tyremodal.solver.presets import is_mounted

from ..compare import SideBySide
from ..compare import partner_index as compare_partner
from ..describe import colour_legend
from ..keys import install_shortcuts
from ..state import VIEW_FIELDS, InputError
from .base import as_number, on_input

if TYPE_CHECKING:  # pragma: no cover
    from .base import PanelHost

__all__ = ["COLOUR_MODES", "build", "partner_index", "step_index", "wire"]

COLOUR_MODES = {"instantaneous |u(t)|": "instantaneous", "amplitude |shape|": "amplitude"}
"""The Colour by dropdown's labels and the :class:`~tyremodal.explorer.gui.state.ViewState`
values."""

_FIELD = {f.name: f for f in VIEW_FIELDS}


def build(app: PanelHost) -> None:
    """Add the Animation folder's controls to ``app`` (inside the current GUI container)."""
    gui = app.server.gui
    with gui.add_folder("Animation"):
        app.mode_dd = gui.add_dropdown("Mode", ["—"], initial_value="—")
        app.play_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
        app.prev_button = gui.add_button("Previous mode", icon=viser.Icon.CHEVRON_LEFT)
        app.next_button = gui.add_button("Next mode", icon=viser.Icon.CHEVRON_RIGHT)
        app.partner_button = gui.add_button(
            "Forward ⇄ backward",
            icon=viser.Icon.ARROWS_LEFT_RIGHT,
            hint="the same n travelling the other way",
        )
        app.shortcuts = install_shortcuts(app)  # Space, N, P, B, R and their legend
        app.side_by_side = SideBySide(app, mounted=is_mounted, legend=colour_legend)
        app.view_note = gui.add_markdown("")
        va, vr = _FIELD["amplitude_pct"], _FIELD["rate_hz"]
        app.amplitude = gui.add_slider(va.label, va.lo, va.hi, 0.5, 4.0)
        app.rate = gui.add_slider(vr.label, vr.lo, vr.hi, 0.05, 0.5)
        app.colour_dd = gui.add_dropdown(
            "Colour by", list(COLOUR_MODES), initial_value=next(iter(COLOUR_MODES))
        )
        app.legend = gui.add_html("")
        app.light_box = gui.add_checkbox(
            "Light rendering", app.light, hint="no shadows, no environment map"
        )


def wire(app: PanelHost) -> None:
    """Connect the Animation folder's controls."""
    on_input(app, app.mode_dd, app.select_mode)
    on_input(app, app.amplitude, lambda v: app.set_view(amplitude_pct=as_number(v)))
    on_input(app, app.rate, lambda v: app.set_view(rate_hz=as_number(v)))
    on_input(app, app.light_box, lambda v: set_light_checked(app, v))
    on_input(app, app.colour_dd, lambda v: select_colour(app, v))

    @app.play_button.on_click
    def _(event):
        app.set_view(playing=not app.view.playing)

    @app.prev_button.on_click
    def _(event):
        app.step_mode(-1)

    @app.next_button.on_click
    def _(event):
        app.step_mode(+1)

    @app.partner_button.on_click
    def _(event):
        app.partner_mode()


def select_colour(app: PanelHost, label) -> None:
    """The Colour by dropdown's choice (raises InputError for an unlisted label)."""
    if label not in COLOUR_MODES:
        raise InputError(
            "colour_by", f"Colour by = {label!r} refused: one of {', '.join(COLOUR_MODES)}"
        )
    app.set_view(colour_by=COLOUR_MODES[label])


def set_light_checked(app: PanelHost, value) -> None:
    """The Light rendering checkbox (raises InputError for a value that is no bool)."""
    if not isinstance(value, bool):
        raise InputError("light", f"Light rendering = {value!r} refused: on or off")
    app.set_light(value)
    app.schedule_sync()


def step_index(count: int, index: int, step: int) -> int:
    """The mode ``step`` places after ``index`` in a table of ``count`` modes (wrapping)."""
    return (int(index) + int(step)) % int(count)


def partner_index(modes, index: int) -> int:
    """The mode of the same order n as ``index`` travelling the other way, nearest in frequency
    (``index`` itself for a standing mode or one without partner; the rule is
    :func:`tyremodal.explorer.gui.compare.partner_index`, which says None there)."""
    k = compare_partner(modes, index)
    return min(int(index), modes.n.size - 1) if k is None else k
