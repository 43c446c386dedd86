"""The interface between the explorer and its result panels.

:class:`Panel` is one tab of the results window; :class:`PanelHost` is what a panel may use of
the app that hosts it (:class:`tyremodal.explorer.gui.app.ExplorerApp` is one): the viser server,
the engine and worker, the tyre view, and the two rules a panel must follow — GUI values it sets go
inside ``host.muted()`` (so they do not count as user input), and a panel drawing the tyre itself
sets ``host.scene_owner`` to itself (the mode animation then waits). Panels import this module,
never the app, so the app can import its panels without an import cycle.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:  # pragma: no cover
    from ..engine import Engine, FastResult
    from ..scene import ViserTyreView
    from ..state import Check, Params, ViewState, Worker

__all__ = ["Panel", "PanelHost", "as_number", "on_input", "resend"]


def resend(handle) -> None:
    """Send a control's current server value to every client again (viser's own setter
    sends only a change; this repairs a client that shows a stale value).

    Uses viser's internal message queue: viser 1.1 has no public way to force a re-send."""
    from viser._messages import GuiUpdateMessage

    impl = handle._impl
    if impl.is_button:
        return
    impl.gui_api._websock_interface.queue_message(
        GuiUpdateMessage(impl.uuid, {"value": impl.value})
    )


def as_number(value):
    """A GUI number as float; anything else (a bool, a string) unchanged, for the field check
    to refuse."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return value


def on_input(host: PanelHost, handle, apply) -> None:
    """Call ``apply(handle.value)`` for a client's new value of ``handle`` (not for a value the
    server sets muted), through ``host.user_input``: a refused value changes nothing."""

    def cb(event):
        if not host.is_muted():
            host.user_input(handle, apply, handle.value)

    handle.on_update(cb)


class PanelHost(Protocol):
    """What a :class:`Panel` may use of the app that hosts it.

    The controls of the side bar are public attributes of the host too, each built by the module
    of its folder (:mod:`~tyremodal.explorer.gui.panels.lecture`,
    :mod:`~tyremodal.explorer.gui.panels.model_folder`,
    :mod:`~tyremodal.explorer.gui.panels.operating_point`,
    :mod:`~tyremodal.explorer.gui.panels.animation_folder`,
    :mod:`~tyremodal.explorer.gui.panels.markers_folder`,
    :mod:`~tyremodal.explorer.gui.panels.rerun_folder`), which names them; a result panel uses only
    those listed here.
    """

    server: Any
    """The ``viser.ViserServer`` (GUI elements and the 3D scene)."""
    engine: Engine
    worker: Worker
    tyre_view: ViserTyreView
    legend: Any
    """The colour-legend HTML element of the Animation folder."""
    mode_dd: Any
    play_button: Any
    live: Any
    """The live rerun logger (``tyremodal.explorer.recording.LiveLogger``) or None."""
    scene_owner: Panel | None
    """The panel drawing the tyre, or None (then the mode animation does)."""
    catalogue: Any
    """The models and roads a client may pick by name
    (``tyremodal.explorer.gui.userfiles.Catalogue``)."""
    refused: int
    """How many GUI values were refused (a panel counts its own refusals here too)."""
    params: Params
    """The physics inputs last accepted (read only: change them with :meth:`set_params`)."""
    view: ViewState
    """The animation inputs (selected mode, amplitude, rate, colouring, playing)."""
    result: FastResult | None
    """The fast result on screen, or None before the first one."""
    panels: list[Panel]
    """The result panels, in tab order."""
    light: bool
    """The light render setting (no shadows, no environment map)."""
    cancel_event: Any
    """A ``threading.Event`` that cancels the computation under way."""
    pending_mode: tuple | None
    """(n, direction) a scene asks to animate on its next result, or None."""

    def muted(self) -> AbstractContextManager[None]:
        """GUI values set by the server in this block do not count as user input."""
        ...

    def is_muted(self) -> bool:
        """Whether the calling thread is inside :meth:`muted`."""
        ...

    def set_params(self, **changes) -> int:
        """Submit the current parameters with ``changes`` to the worker; the request number."""
        ...

    def user_input(self, handle, apply, value) -> bool:
        """Apply one client's ``value`` of ``handle`` with ``apply``; a refused value (an
        ``InputError``) is shown and undone on every client. Whether it was accepted."""
        ...

    def show_error(self, message: str) -> None:
        """Show ``message`` as the explorer's error (under the Preset control)."""
        ...

    def set_view(self, **changes) -> None:
        """Record new animation inputs (checked like every input)."""
        ...

    def schedule_sync(self) -> None:
        """Push the server's values to every client once input has rested."""
        ...

    def hand_back_view(self) -> None:
        """The panel drawing the 3D view (if any) hands it back to the mode animation."""
        ...

    def bind_param(self, handle, name: str) -> None:
        """Make the panel's control ``handle`` set the physics input ``name`` (checked like
        every input) and show the server's value on every client."""
        ...


class Panel:
    """One tab of the results window.

    Subclasses set ``title`` and implement ``build`` (GUI elements, called inside the tab),
    ``compute`` (on the worker thread, solver calls only; call ``check()`` between long steps)
    and ``show`` (push the data to the GUI). ``fast`` panels run right after the complex modes, in
    the 150 ms budget; the others once the sliders rest.

    A transient panel looks like this (``tyremodal.solver.transient.stepping.simulate`` polls
    ``cancel``, so a slider moved during a long run stops it at once; the full one, with a Run
    button, playback and rerun logging, is
    :class:`tyremodal.explorer.gui.panels.transient.TransientPanel`)::

        class TransientPanel(Panel):
            title = "Transient"

            def build(self, app):
                self.image = app.server.gui.add_image(plots.text_image("…"))

            def compute(self, app, fast, check):
                rot = rotating_model(fast.bundle.basis, fast.speed,
                                     damping=app.engine.damping(fast.params))  # no road springs
                return simulate(rot, duration=0.2, cancel=check.stale)

            def show(self, app, fast, res):
                self.image.image = ...  # a figure of res.hub_force, res.total_contact_force

        app.add_panel(TransientPanel())

    and ``tyremodal.explorer.recording.record_transient`` logs its series to rerun.
    """

    title = "Panel"
    icon = None
    fast = False

    def build(self, app: PanelHost) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def compute(self, app: PanelHost, fast: FastResult, check: Check):
        return None

    def show(self, app: PanelHost, fast: FastResult, data) -> None:  # pragma: no cover
        raise NotImplementedError

    def clear(self, app: PanelHost, message: str) -> None:
        """Show that the panel has no data (e.g. after an error)."""
