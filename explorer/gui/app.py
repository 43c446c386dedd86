"""The explorer: a viser web GUI over the solver, animating the loaded, rolling tyre's modes.

Threads (all state lives in one :class:`ExplorerApp` per server; GUI elements are the server's,
so every client sees and edits the same state):

* viser's callbacks record the new value (:class:`~tyremodal.explorer.gui.state.Params` or
  :class:`~tyremodal.explorer.gui.state.ViewState`) and return;
* one worker (:class:`~tyremodal.explorer.gui.state.Worker`) computes the newest request: the basis
  (if new), the complex modes at the requested speed and the mode table (the fast stage), then, once
  the sliders rest for :data:`SETTLE_SECONDS`, the slower panels (Campbell, FRF, dispersion); stale
  requests are dropped between stages;
* a renderer thread draws the slower panels' figures from the worker's data (:class:`Renderer`;
  presentation only, the newest data wins);
* the animation loop sends the tyre's vertex positions at a paced rate (:class:`AnimationLoop`).

The results panel is a list of :class:`~tyremodal.explorer.gui.panels.base.Panel` objects; a new
analysis adds a tab with ``app.add_panel(MyPanel())`` and gets its ``compute`` called on the worker
and ``show`` called with the result, like the built-in ones (the transient response:
:mod:`tyremodal.explorer.gui.panels.transient`). A panel that draws the tyre itself sets
``app.scene_owner`` to itself; the animation loop then waits.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Iterator

import numpy as np
import viser

from tyremodal.solver.presets import is_free_ring, load_preset
from tyremodal.solver.rolling.stability import UnstableSpeedError

from ..recording import LiveLogger, start_live
from . import describe, export
from .animation import AnimationLoop
from .engine import Engine, FastResult, mode_rows, split_summary
from .panels import (
    animation_folder,
    lecture,
    markers_folder,
    model_folder,
    operating_point,
    rerun_folder,
)
from .panels.base import Panel, resend
from .panels.campbell import CampbellPanel
from .panels.dispersion import DispersionPanel
from .panels.downloads import DownloadsPanel
from .panels.frf import FRFPanel
from .panels.modes import ModesPanel
from .panels.transient import TransientPanel
from .quiet import WhenQuiet
from .renderer import Renderer
from .scene import ViserTyreView
from .scenes import Scene
from .selection import track_mode
from .state import (
    PARAM_FIELDS,
    VIEW_FIELDS,
    Check,
    InputError,
    Params,
    RequestSlot,
    Superseded,
    ViewState,
    Worker,
    validate,
)
from .uploads import limit_uploads
from .userfiles import (
    DIR_PREFIX,
    MAX_UPLOAD_BYTES,
    SERVER_PREFIX,
    UPLOAD_PREFIX,
    Catalogue,
    UserDir,
    UserFileError,
)

__all__ = ["SETTLE_SECONDS", "AnimationLoop", "ExplorerApp", "Panel", "Renderer"]

log = logging.getLogger(__name__)

SETTLE_SECONDS = 0.12
"""The slower panels are computed once no newer request has come for this long (s)."""

SYNC_QUIET_SECONDS = 0.3
TYPING_REST_SECONDS = 1.5
"""A control a client changed less than this ago (s) is left alone by the sync: a push of the
value accepted a moment before would overwrite digits still being typed into its box (typing
2300 in the load box ended at 200 N when a result arrived between the keys)."""
"""Once no input has come for this long (s), the server's values are pushed to every client."""


# ---------------------------------------------------------------------------------------------
# the application


class ExplorerApp:
    """The explorer server: GUI, worker, animation, optional live rerun stream.

    Parameters
    ----------
    model : str
        Model to start on: a shipped preset, ``dir: NAME`` of ``user_dir``, or a ``.toml`` path
        named by whoever starts the server (read once; clients only ever choose by name).
    host, port : str, int
        Where viser serves the page.
    light : bool
        Light render setting: no shadows, no environment map.
    rerun : {"off", "spawn", "serve"}
        Stream the animation live to rerun.
    n_modes : int
        Initial number of modes.
    speed_kmh, load_n : float
        The operating point to start on (default 90 km/h, 3000 N: the physics shows; a free
        ring drops the load).
    fps : float
        Animation frame rate (30-60).
    memory_limit_bytes : int, optional
        Largest estimated peak memory of a model (``tyremodal.solver.memory.check_fits``; default:
        its share of the physical memory); a bigger one is refused before it is built.
    user_dir : path, optional
        A directory of the server's whose ``.toml`` presets and ``.csv`` roads clients may
        choose by name (``--user-dir``); clients never name a path.
    start : bool
        Start the worker and the animation loop (tests may start them later).
    """

    def __init__(
        self,
        model: str = "tyre-ring",
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        light: bool = False,
        rerun: str = "off",
        n_modes: int = 40,
        fps: float = 30.0,
        speed_kmh: float = 90.0,
        load_n: float = 3000.0,
        user_dir=None,
        memory_limit_bytes: int | None = None,
        start: bool = True,
    ) -> None:
        self.catalogue = Catalogue(user_dir=UserDir(user_dir) if user_dir is not None else None)
        if _is_operator_file(model):
            model = self.catalogue.add_server_preset(model)  # the operator's file, read once
        self.catalogue.preset(model)  # a model the catalogue does not know ends here
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.light = light
        self.engine = Engine(catalogue=self.catalogue, memory_limit_bytes=memory_limit_bytes)
        self.engine.spin_jobs.on_change = self._spin_states_changed
        self.slot = RequestSlot()
        self.cancel_event = threading.Event()
        self.view = ViewState()
        self._params_lock = threading.Lock()
        self.defaults = Params(
            model=model, n_modes=int(n_modes), speed_kmh=float(speed_kmh), load_n=float(load_n)
        )
        self.params = self.defaults
        self.result: FastResult | None = None
        self.error: str | None = None
        self.latencies: list[float] = []
        self._submitted_at: dict[int, float] = {}
        self._submit_lock = threading.Lock()
        self._mute = threading.local()
        self._mode_labels: dict[str, int] = {}
        self.refused = 0  # GUI values refused (out of range, not finite, unknown)
        self.syncs = 0  # pushes of the server's values to every client
        self._typed_at: dict[int, float] = {}  # id(control) -> when a client last changed it
        self.syncer = WhenQuiet(
            self.sync_clients, SYNC_QUIET_SECONDS, name="tyremodal-explorer-sync"
        )
        self.panels: list[Panel] = []
        self.extra_controls: list[tuple] = []  # (panel control, Params field) pairs
        self._scene_owner: Panel | None = None  # a panel drawing the tyre; the animation waits
        self._split: tuple | None = None  # (result, its split_summary)
        self.pending_mode = None  # (n, direction) a scene asks to animate on its next result
        self.current_scene: Scene | None = None
        self.live, self.rerun_message = _live_logger(rerun, host)
        self._configure_scene()
        limit_uploads(self.server, MAX_UPLOAD_BYTES, self._upload_refused)
        self._build_gui()
        self.tyre_view = ViserTyreView(self.server, light=light)
        figures = (CampbellPanel(), FRFPanel(), DispersionPanel())
        for panel in (ModesPanel(), *figures, TransientPanel(), DownloadsPanel()):
            self.add_panel(panel)
        self.worker = Worker(
            self.slot, self._compute, on_error=self._on_error, cancel_event=self.cancel_event
        )
        self.animation = AnimationLoop(self, fps=fps)
        self.renderer = Renderer(self)
        if start:
            self.start()

    # ------------------------------------------------------------------ what is shown
    @property
    def scene_owner(self) -> Panel | None:
        """The panel drawing the 3D view (the transient playback), or None: the mode animation."""
        return self._scene_owner

    @scene_owner.setter
    def scene_owner(self, panel: Panel | None) -> None:
        changed = panel is not self._scene_owner
        self._scene_owner = panel
        if changed:
            res = self.result
            if panel is not None and res is not None:  # no wave arrow over another picture
                b = res.bundle
                self.tyre_view.set_arrows(b.radius, b.surface.width, spin=res.speed, wave=0)
                self.animation.redraw_arrows()  # when the view comes back
            self.refresh_texts()

    def hand_back_view(self) -> None:
        """The panel drawing the 3D view (if any) hands it back to the mode animation."""
        owner = self._scene_owner
        release = getattr(owner, "release_view", None)
        if release is not None:
            release()

    def refresh_texts(self) -> None:
        """Every text that describes what is shown, from the current result and view: the
        status lines, the mode table's ▶ marker, the play button, the 3D view's description.
        Called whenever the selection, the playing state or the owner of the 3D view changes."""
        fast = self.result
        owner = self._scene_owner
        playing = self.view.playing
        self.play_button.label = "Pause" if playing else "Play"
        self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY
        self.play_button.disabled = owner is not None
        if fast is None:
            return
        self.status.content = self._status_text(fast)
        self.view_note.content = self._view_text(fast)
        for panel in self.panels:
            if panel.fast:
                panel.show(self, fast, None)
            elif getattr(panel, "follows_selection", False) and panel.shown_data is not None:
                self.renderer.submit(panel, fast, panel.shown_data)  # redraw its highlight

    def _owner_title(self) -> str | None:
        owner = self._scene_owner
        return None if owner is None else owner.title

    def _status_text(self, fast: FastResult) -> str:
        cached = self._split
        if cached is not None and cached[0] is fast:
            split = cached[1]
        else:
            split = split_summary(fast, 2)
            self._split = (fast, split)
        return describe.status_text(
            fast,
            mode_index=self.view.mode_index,
            playing=self.view.playing,
            owner_title=self._owner_title(),
            split=split,
        )

    def _spin_states_changed(self, ready: bool) -> None:
        """A torus's background spinning states (:mod:`tyremodal.explorer.gui.spin_states`):
        ready, recompute the shown request with them; else refresh the status line's progress."""
        if ready:
            self.submit(self.params)
        elif self.result is not None:
            self.status.content = self._status_text(self.result)

    def _view_text(self, fast: FastResult) -> str:
        text = describe.view_text(
            fast, mode_index=self.view.mode_index, owner_title=self._owner_title()
        )
        both = self.side_by_side.describe(fast)  # forward | backward copies, when shown
        return f"{text} {both}" if both else text

    # ------------------------------------------------------------------ life cycle
    @property
    def url(self) -> str:
        host = self.server.get_host()
        host = "127.0.0.1" if host in ("0.0.0.0", "") else host
        return f"http://{host}:{self.server.get_port()}"

    def start(self) -> None:
        self.worker.start()
        self.animation.start()
        self.renderer.start()
        self.syncer.start()
        self.submit(self.params)

    def stop(self) -> None:
        self.engine.spin_jobs.cancel()  # no background child outlives the server
        self.syncer.stop()
        self.animation.stop()
        self.worker.stop()
        self.renderer.close()
        self.cancel_event.set()
        if self.live is not None:
            with contextlib.suppress(Exception):
                self.live.flush()
        self.server.stop()

    def wait_idle(self, timeout: float = 60.0) -> bool:
        """Until the worker and the renderer have nothing left to do (tests, scripts)."""
        deadline = time.monotonic() + timeout
        if not self.worker.wait_idle(timeout):
            return False
        while time.monotonic() < deadline:
            if self.renderer.idle() and self.worker.wait_idle(0.01):
                return True
            time.sleep(0.01)
        return False

    # ------------------------------------------------------------------ requests
    def submit(self, params: Params) -> int:
        with self._submit_lock:
            t = time.perf_counter()
            gen = self.slot.submit(params)
            self._submitted_at[gen] = t
        return gen

    def set_params(self, **changes) -> int:
        """Record new physics inputs and queue them (what every GUI callback does).

        Every value is checked against :data:`~tyremodal.explorer.gui.state.PARAM_FIELDS` (and the
        model against the catalogue) first; a refused request changes nothing.

        Raises
        ------
        InputError
            A value outside its control's range (the message names the control and range).
        """
        changes = dict(changes)
        model = changes.pop("model", None)
        checked = validate(changes, PARAM_FIELDS)
        if model is not None:
            checked["model"] = self._check_model(model)
        with self._params_lock:
            self.params = self.params.replace(**checked)
            p = self.params
        self.schedule_sync()
        return self.submit(p)

    def bind_param(self, handle, name: str) -> None:
        """Make a panel's control ``handle`` set the physics input ``name`` (checked like every
        input; a refused value is undone on every client) and sync it with the server's value."""

        def apply(value):
            if isinstance(value, int | float) and not isinstance(value, bool):
                value = float(value)
            self.set_params(**{name: value})

        def cb(event):
            if not self.is_muted():
                self.user_input(handle, apply, handle.value)

        handle.on_update(cb)
        self.extra_controls.append((handle, name))

    def _check_model(self, model) -> str:
        names = self.catalogue.model_names()
        if not isinstance(model, str) or model not in names:
            raise InputError(
                "model", f"Preset = {model!r} refused: must be one of the listed models"
            )
        return model

    def set_view(self, **changes) -> None:
        """Record new animation inputs, checked against
        :data:`~tyremodal.explorer.gui.state.VIEW_FIELDS`; a new selection or playing state updates
        every text that describes it at once."""
        checked = validate(changes, VIEW_FIELDS)
        res = self.result
        if "mode_index" in checked and res is not None:
            if checked["mode_index"] >= res.modes.eigenvalues.size:
                raise InputError(
                    "mode_index",
                    f"Mode = #{checked['mode_index'] + 1} refused: must be in "
                    f"[1, {res.modes.eigenvalues.size}]",
                )
        self.view.update(**checked)
        if {"mode_index", "playing"} & set(checked):
            if "mode_index" in checked:
                label = next(
                    (k for k, i in self._mode_labels.items() if i == checked["mode_index"]), None
                )
                if label is not None and self.mode_dd.value != label:
                    with self.muted():
                        self.mode_dd.value = label
            self.refresh_texts()
        self.schedule_sync()

    def step_mode(self, step: int) -> int:
        """Select the next (``step`` = +1) or previous (−1) mode of the table (wrapping)."""
        res = self.result
        if res is None:
            return self.view.mode_index
        index = animation_folder.step_index(res.modes.eigenvalues.size, self.view.mode_index, step)
        self.set_view(mode_index=index)
        return index

    def partner_mode(self) -> int:
        """Switch between the forward and backward wave of the selected mode's order n: the
        mode of the same n travelling the other way, nearest in frequency (unchanged if none)."""
        res = self.result
        if res is None:
            return self.view.mode_index
        k = animation_folder.partner_index(res.modes, self.view.mode_index)
        if k != min(self.view.mode_index, res.modes.n.size - 1):
            self.set_view(mode_index=k)
        return k

    def reset(self) -> int:
        """Every input back to its start value: the model and operating point the server was
        started on, the animation settings, the 3D view handed back to the mode animation."""
        self.hand_back_view()
        d = ViewState()
        self.view.update(
            amplitude_pct=d.amplitude_pct,
            rate_hz=d.rate_hz,
            colour_by=d.colour_by,
            playing=d.playing,
            cycles=d.cycles,
        )
        self.pending_mode = (2, None)  # the start's mode: the lowest n = 2 mode
        self.current_scene = None
        self.side_by_side.set_enabled(False)
        self.scene_note.content = ""
        with self.muted():
            self.scene_dd.value = lecture.NO_SCENE
        lecture.set_camera(self, *lecture.DEFAULT_CAMERA)
        with self._params_lock:
            self.params = self.defaults
        self.refresh_texts()
        self.sync_clients()
        self.schedule_sync()
        return self.submit(self.defaults)

    # ------------------------------------------------------------------ exports
    def table_csv(self) -> str:
        """The mode table on screen as CSV (one row per complex mode)."""
        return export.table_csv(self.result)

    def plots_zip(self) -> bytes:
        """The mode table (CSV) and every plot on screen (PNG) in one .zip."""
        return export.plots_zip(self.result, self.panels)

    def screenshot_png(self, client, *, width: int = 1280, height: int = 800) -> bytes:
        """A PNG of the 3D view as ``client`` renders it (viser's ``get_render``)."""
        img = client.get_render(height=height, width=width, transport_format="png", timeout=20.0)
        return export.png_bytes(np.asarray(img))

    def user_input(self, handle, apply, value) -> bool:
        """Apply one client's value; refuse it (nothing changes) when it is out of range.

        A refused value resets every client's control to the server's value and shows one
        message naming the control and its range. Returns whether it was accepted.
        """
        try:
            apply(value)
        except (InputError, UserFileError) as exc:
            self._typed_at.pop(id(handle), None)  # a refused value is reset at once
            self.refused += 1
            self.show_error(str(exc))
            self.sync_clients()
            self.schedule_sync()  # and once more when the input rests (crossing echoes)
            return False
        self._typed_at[id(handle)] = time.monotonic()
        return True

    # ------------------------------------------------------------------ every client converges
    def schedule_sync(self) -> None:
        """Push the server's values to every client once input has rested."""
        self.syncer.schedule()

    @property
    def _sync_due(self) -> float | None:
        """When the next push is due (None: none scheduled); the tests wait for it."""
        return self.syncer.due

    def control_values(self) -> list[tuple]:
        """(control, value) pairs every client should show: the server's accepted state."""
        with self._params_lock:
            p = self.params
        v = self.view.snapshot()
        colour = next(k for k, c in animation_folder.COLOUR_MODES.items() if c == v.colour_by)
        out = [
            (self.model_dd, p.model),
            (self.speed, float(p.speed_kmh)),
            (self.load, float(p.load_n)),
            (self.damping, float(p.damping_pct)),
            (self.n_modes, int(p.n_modes)),
            (self.block, float(p.block_length_m)),
            (self.frf_kind, p.frf_kind),
            (self.centrifugal_box, bool(p.centrifugal)),
            (self.amplitude, float(v.amplitude_pct)),
            (self.rate, float(v.rate_hz)),
            (self.cycles, int(v.cycles)),
            (self.light_box, bool(self.light)),
            (self.side_by_side.checkbox, bool(self.side_by_side.enabled)),
            (self.colour_dd, colour),
        ]
        out += [(h, getattr(p, name)) for h, name in self.extra_controls]
        res = self.result
        if res is not None:
            if p.pressure_kpa is not None:
                out.append((self.pressure, float(p.pressure_kpa)))
            elif res.bundle.inflatable:
                out.append((self.pressure, res.bundle.preset.pressure / 1e3))
            cav = p.cavity_radius_m if p.cavity_radius_m is not None else res.bundle.cavity_radius
            out.append((self.cavity, round(float(cav), 4)))
            label = next((k for k, i in self._mode_labels.items() if i == v.mode_index), None)
            if label is not None:
                out.append((self.mode_dd, label))
        return out

    def sync_clients(self) -> None:
        """Set every control of every client to the server's value (muted: no new request).

        viser sends a value only when the server's copy changes; a client whose last echo
        crossed another client's input would keep showing a stale value, so the value is sent
        again even when the server's copy holds it already.
        """
        values = self.control_values()
        now, typing = time.monotonic(), False
        with self.muted():
            for handle, value in values:
                if now - self._typed_at.get(id(handle), -np.inf) < TYPING_REST_SECONDS:
                    typing = True  # still being edited: pushed once it rests
                    continue
                with contextlib.suppress(ValueError, TypeError):
                    handle.value = value
                resend(handle)
        self.syncs += 1
        if typing:
            self.schedule_sync()

    @contextlib.contextmanager
    def muted(self) -> Iterator[None]:
        """GUI values set by the server in this block do not count as user input."""
        old = getattr(self._mute, "on", False)
        self._mute.on = True
        try:
            yield
        finally:
            self._mute.on = old

    def is_muted(self) -> bool:
        """Whether the calling thread is inside :meth:`muted`."""
        return getattr(self._mute, "on", False)

    def _upload_refused(self, size: int) -> None:
        self.refused += 1
        self.show_error(f"upload refused: {size:,} bytes, the limit is {MAX_UPLOAD_BYTES:,} bytes")

    # ------------------------------------------------------------------ scene and GUI
    def _configure_scene(self) -> None:
        scene = self.server.scene
        scene.set_up_direction("+y")
        self._configure_rendering(self.light)
        cam = self.server.initial_camera
        cam.position, cam.look_at = lecture.DEFAULT_CAMERA
        with contextlib.suppress(Exception):
            cam.up = (0.0, 1.0, 0.0)

    def _configure_rendering(self, light: bool) -> None:
        scene = self.server.scene
        if light:
            scene.configure_environment_map(None)
            scene.configure_default_lights(enabled=True, cast_shadow=False)
        else:
            scene.configure_environment_map("studio", environment_intensity=0.55)
            scene.configure_default_lights(enabled=True, cast_shadow=True)

    def set_light(self, light: bool) -> None:
        """Switch the light render setting (no shadows, no environment map) for every client."""
        self.light = bool(light)
        self._configure_rendering(self.light)
        if hasattr(self, "tyre_view"):
            self.tyre_view.set_light(self.light)

    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(
            control_width="large", show_share_button=False, brand_color=(32, 86, 160)
        )
        gui.set_panel_label("tyre-modal explorer")
        self.status = gui.add_markdown("*starting…*")
        folders = (
            lecture,
            model_folder,
            operating_point,
            animation_folder,
            markers_folder,
            rerun_folder,
        )
        for folder in folders:
            folder.build(self)
        self.results = gui.add_panel()
        for folder in folders:
            folder.wire(self)
        with contextlib.suppress(Exception):
            gui.main_panel.dock_left()
            gui.main_panel.set_width(380)
            self.results.dock_right()
            self.results.set_width(600)

    def add_panel(self, panel: Panel) -> Panel:
        """Add a tab to the results window (its ``build`` runs inside the tab)."""
        with self.results.add_tab(panel.title, panel.icon):
            panel.build(self)
        self.panels.append(panel)
        return panel

    # ------------------------------------------------------------------ worker stages
    def _progress(self, fraction, text) -> None:
        model_folder.show_progress(self, fraction, text)

    def _end_progress(self) -> None:
        model_folder.end_progress(self)

    def _compute(self, params: Params, check: Check) -> None:
        params = self._admissible(params)
        try:
            fast = self.engine.fast(params, check.generation, check, progress=self._progress)
        except Superseded:
            if check.cancelled():
                self._revert_to_shown("computation cancelled")
            raise
        finally:
            self._end_progress()
        check()
        self._publish(fast, check)
        with self._submit_lock:
            t_sub = self._submitted_at.pop(check.generation, None)
            for g in [g for g in self._submitted_at if g < check.generation]:
                del self._submitted_at[g]
        if t_sub is not None:
            self.latencies.append(time.perf_counter() - t_sub)
        if self.slot.wait_newer(check.generation, SETTLE_SECONDS):
            raise Superseded()
        for panel in self.panels:
            if panel.fast:
                continue
            check()
            try:
                data = panel.compute(self, fast, check)
            except UnstableSpeedError as exc:
                # this panel's analysis refuses an unstable speed (the FRF of a growing mode
                # does not exist); the others still run, and the panel says why in words
                panel.clear(self, f"**⚠ Not computed:** {exc}")
                continue
            check()
            self.renderer.submit(panel, fast, data)

    def _admissible(self, params: Params) -> Params:
        """A free ring carries no road load: drop the load (and show it) instead of failing."""
        if params.load_n <= 0:
            return params
        preset = self.engine.preset(params)
        if is_free_ring(preset):
            with self._params_lock:
                if self.params.load_n == params.load_n:
                    self.params = self.params.replace(load_n=0.0)
            with self.muted():
                self.load.value = 0.0
            return params.replace(load_n=0.0)
        return params

    def _publish(self, fast: FastResult, check: Check) -> None:
        """Push a new fast result: labels, mode selector, model-dependent controls, the fast
        panels; ``self.result`` is set last, once every text describes it."""
        prev = self.result
        b = fast.bundle
        index = self._track_mode(prev, fast)
        self.view.update(mode_index=index)
        self.error = None
        with self.muted():
            if prev is None or prev.bundle is not b:
                operating_point.sync_model_controls(self, fast)
            labels = {describe.mode_label(r): r["index"] for r in mode_rows(fast.modes)}
            self._mode_labels = labels
            names = list(labels)
            self.mode_dd.options = names
            self.mode_dd.value = names[index]
        self.speed_note.content = describe.speed_note(fast)
        self.load_note.content = describe.load_note(fast)
        self.reduced_view.show(fast)
        self.status.content = self._status_text(fast)
        self.view_note.content = self._view_text(fast)
        self.model_note.content = describe.model_text(fast)
        for panel in self.panels:
            if panel.fast:
                panel.show(self, fast, panel.compute(self, fast, check))
        self.result = fast
        self.schedule_sync()  # once input rests, every client shows these accepted values

    def _track_mode(self, prev: FastResult | None, fast: FastResult) -> int:
        wanted, self.pending_mode = self.pending_mode, None
        return track_mode(prev, fast, selected=self.view.mode_index, wanted=wanted)

    # ------------------------------------------------------------------ errors
    def show_error(self, message: str) -> None:
        """Show ``message`` as the explorer's error (under the Preset control)."""
        self.error = message
        self.model_note.content = f"**⚠ Error:** {message}"

    def _on_error(self, params: Params, exc: BaseException) -> None:
        """A request the solver refused (e.g. a loaded state it cannot stand behind): show the
        message and keep the result on screen, with every input back at its values."""
        self._end_progress()
        text = str(exc) or type(exc).__name__
        self._revert_to_shown(None, failed=params)
        self.show_error(text)

    def _revert_to_shown(self, note: str | None, *, failed: Params | None = None) -> None:
        """Return every physics input to the result on screen (the whole request is undone).

        With ``failed`` given, only if no newer input has been accepted since that request
        (the newer one is computed next and reverted in turn if it fails too).
        """
        shown = self.result
        if shown is None:
            if note:
                self.model_note.content = note
            return
        with self._params_lock:
            if failed is None or self.params == failed:
                self.params = shown.params
        self._typed_at.clear()  # a reverted request is shown at once, even in a box just typed in
        self.sync_clients()
        if note:
            self.model_note.content = note

    # ------------------------------------------------------------------ user input
    def select_mode(self, label) -> None:
        """The Mode dropdown's choice (raises InputError for an unlisted label)."""
        if label not in self._mode_labels:
            raise InputError("mode_index", f"Mode = {label!r} refused: choose a listed mode")
        self.set_view(mode_index=self._mode_labels[label])

    def load_scene(self, name: str) -> int:
        """Load the scene ``name`` (:func:`tyremodal.explorer.gui.panels.lecture.load_scene`)."""
        return lecture.load_scene(self, name)

    def add_preset_upload(self, upload: tuple[str, bytes]) -> str:
        """An uploaded preset
        (:func:`tyremodal.explorer.gui.panels.model_folder.add_preset_upload`)."""
        return model_folder.add_preset_upload(self, upload)

    # ------------------------------------------------------------------ recording
    def recording_bytes(self) -> bytes | None:
        """An ``.rrd`` of the selected mode (physical time), or None before the first result."""
        return rerun_folder.mode_recording(self.result, self.view)


def _live_logger(rerun: str, host: str) -> tuple[LiveLogger | None, str]:
    """The live rerun logger for ``rerun`` ("off", "spawn", "serve") and a message about it."""
    if rerun == "off":
        return None, ""
    try:
        rec, message = start_live(rerun, host=host)
        return LiveLogger(rec), message
    except Exception as exc:  # a missing viewer must not stop the explorer
        message = f"rerun {rerun} failed: {exc}"
        log.warning(message)
        return None, message


def _is_operator_file(model: str) -> bool:
    """A ``.toml`` path given on the server's command line (not a catalogue name)."""
    return str(model).endswith(".toml") and not str(model).startswith(
        (DIR_PREFIX, UPLOAD_PREFIX, SERVER_PREFIX)
    )


def check_model(model: str, *, user_dir=None) -> None:
    """Raise PresetError / UserFileError early for a CLI model that does not load: a shipped
    preset, ``dir: NAME`` of the user directory, or a ``.toml`` file named by the operator."""
    cat = Catalogue(user_dir=UserDir(user_dir) if user_dir is not None else None)
    if _is_operator_file(model):
        load_preset(model)
    else:
        cat.preset(model)
