"""The Transient tab: the loaded, rolling tyre on a road, in the time domain.

:class:`TransientPanel` is one panel (a tab of the results window,
:class:`tyremodal.explorer.gui.panels.base.Panel`) made of four parts, one module each: the road
form (:mod:`.road_form`), run control (:mod:`.run_control`), the view with its playback
(:mod:`.view`, the presentation of a finished run in :mod:`.present`) and the rerun recording
(:mod:`.recording`). Errors (a bad road, an unloaded tyre) are shown in the panel; the worker
lives on. Nothing here computes physics: the response comes from ``simulate``, the road from the
``tyremodal.solver.transient.road_profiles`` constructors; these modules map both onto the display.
"""

from __future__ import annotations

import concurrent.futures
import logging
import threading

import numpy as np
import viser

from ...state import TRANSIENT_FIELDS, InputError, validate
from ...userfiles import UserFileError
from ..base import Panel, PanelHost
from .present import INTRO, Presentation, TimeSeriesPlot
from .recording import Recorder
from .road_form import NO_FILE, RoadForm
from .run_control import RunControl, RunRequest, TransientRun
from .view import Playback

__all__ = ["TransientPanel"]

log = logging.getLogger(__name__)


class TransientPanel(RoadForm, RunControl, Presentation, Playback, Recorder, Panel):
    """The Transient tab (registered by :class:`~tyremodal.explorer.gui.app.ExplorerApp`).

    A finished run is kept on the panel (:attr:`run`) and presented at once: the time-series
    plots, a time scrubber with play/pause, and the tyre in the 3D view.
    """

    title = "Transient"
    icon = viser.Icon.ACTIVITY
    fast = False

    def __init__(self) -> None:
        self.app: PanelHost | None = None
        self.run: TransientRun | None = None  # the newest finished run (set on the worker)
        self.shown: TransientRun | None = None  # the run on screen
        self.presented: TransientRun | None = None  # ... once its display is complete
        self.error: str | None = None
        self.completed = 0
        self.cancelled = 0
        self.superseded = 0
        self.progress_fraction = 0.0
        self.shown_index = 0
        self.shown_positions: np.ndarray | None = None
        self.live_url: str | None = None  # None: rerun's default gRPC address (spawn / serve)
        self._request: RunRequest | None = None
        self._req_lock = threading.Lock()
        self._cancel = threading.Event()
        self._draw_lock = threading.RLock()
        self._rot_cache: tuple | None = None
        self._plot: TimeSeriesPlot | None = None
        self._plot_time = 0.0
        self._playing = False
        self._play_t = 0.0
        self._owner_frames = -1
        self._drawn_key = None
        self._player: threading.Thread | None = None
        self._patch = None
        self._road_line = None
        self._recorder: concurrent.futures.ThreadPoolExecutor | None = None
        self._presenter: concurrent.futures.ThreadPoolExecutor | None = None
        self._present_lock = threading.Lock()
        self._last_progress = 0.0

    # ------------------------------------------------------------------ GUI
    def build(self, app: PanelHost) -> None:
        self.app = app
        gui = app.server.gui
        self.intro = gui.add_markdown(INTRO)
        with gui.add_folder("Road and run"):
            self._build_road_form(gui, app)
            self._build_run_control(gui)
        self._build_playback(gui)
        self._build_recording(gui, app)
        self._sync_road_inputs()
        # the accepted values (what a run uses); a refused value leaves them unchanged
        self.values = {k: h.value for k, h in self._numbers().items()}
        self.values.update(road=self.road_dd.value, iso_class=self.iso_class.value)
        self.values["road_file"] = NO_FILE
        self._wire_road_form(app)
        self._wire_run_control(app)
        self._wire_playback(app)
        self._wire_recording(app)

    def _numbers(self) -> dict:
        """The numeric inputs, by :data:`~tyremodal.explorer.gui.state.TRANSIENT_FIELDS` name."""
        return {**self._road_numbers(), **self._playback_numbers()}

    # ------------------------------------------------------------------ input callbacks
    def _user(self, handle, fn) -> None:
        """Call ``fn(handle.value)`` for a client's input; a refused value is shown and undone."""
        app = self.app

        def cb(event):
            if app.is_muted():
                return
            try:
                fn(handle.value)
            except (InputError, UserFileError) as exc:
                self._refuse(str(exc))
            except Exception:  # a GUI callback must never take the server down
                log.exception("transient panel callback failed")

        handle.on_update(cb)

    def _accept(self, name, then=None):
        """An input callback that checks ``name``'s value and records it (then ``then``)."""

        def fn(value):
            self.values.update(validate({name: value}, TRANSIENT_FIELDS))
            if then is not None:
                then(self.values[name])

        return fn

    def _choice(self, name, options):
        """An input callback for a dropdown ``name`` whose entries are ``options()``."""

        def fn(value):
            if not isinstance(value, str) or value not in options():
                raise InputError(name, f"{name} = {value!r} refused: choose a listed entry")
            self.values[name] = value
            self._sync_road_inputs()

        return fn
