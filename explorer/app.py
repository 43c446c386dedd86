"""The explorer: a viser web GUI over the solver, animating the loaded, rolling tyre's modes.

Threads (all state lives in one :class:`ExplorerApp` per server; GUI elements are the server's,
so every client sees and edits the same state):

* viser's callbacks record the new value (:class:`~explorer.state.Params` or
  :class:`~explorer.state.ViewState`) and return;
* one worker (:class:`~explorer.state.Worker`) computes the newest request: the basis (if new), the
  complex modes at the requested speed and the mode table (the fast stage), then, once the sliders
  rest for :data:`SETTLE_SECONDS`, the slower panels (Campbell, FRF, dispersion); stale requests are
  dropped between stages;
* a renderer thread draws the slower panels' figures from the worker's data (:class:`Renderer`;
  presentation only, the newest data wins);
* the animation loop sends the tyre's vertex positions at a paced rate (:class:`AnimationLoop`).

The results panel is a list of :class:`~explorer.panel.Panel` objects; a new analysis adds a
tab with ``app.add_panel(MyPanel())`` and gets its ``compute`` called on the worker and ``show``
called with the result, like the built-in ones (the transient response:
:mod:`explorer.transient_panel`). A panel that draws the tyre itself sets ``app.scene_owner`` to
itself; the animation loop then waits.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Iterator

import numpy as np
import viser

from solver.presets import list_presets, load_preset

from . import plots
from .engine import Engine, FastResult, follow_mode, mode_rows, split_summary, split_text
from .panel import Panel
from .recording import APP_MODE, LiveLogger, mode_blueprint, record_mode, rrd_bytes, start_live
from .scene import ViserTyreView, band_of_faces
from .state import Check, Params, RequestSlot, Superseded, ViewState, Worker

__all__ = ["SETTLE_SECONDS", "AnimationLoop", "ExplorerApp", "Panel", "Renderer"]

log = logging.getLogger(__name__)

SETTLE_SECONDS = 0.12
"""The slower panels are computed once no newer request has come for this long (s)."""

FRF_KINDS = ("mobility", "receptance", "accelerance")
COLOUR_MODES = {"instantaneous |u(t)|": "instantaneous", "amplitude |shape|": "amplitude"}


# ---------------------------------------------------------------------------------------------
# panels of the results window


def _fmt_harmonic(h: int, direction: str) -> str:
    """Signed harmonic of a mode row: +n forward, −n backward, n standing (by the dominant
    part's direction, also for a mode labelled "mixed")."""
    return f"{h:d}" if direction == "standing" or h == 0 else f"{h:+d}".replace("-", "−")


class ModesPanel(Panel):
    """The complex modes at the current speed: f, n, travel direction, ζ, stability."""

    title = "Modes"
    icon = viser.Icon.TABLE
    fast = True

    def build(self, app):
        self.head = app.server.gui.add_markdown("*computing…*")
        self.table = app.server.gui.add_markdown("")

    def show(self, app, fast, data):
        rows = mode_rows(fast.modes)
        sel = app.view.mode_index
        unstable = sum(not r["stable"] for r in rows)
        p = fast.params
        head = (
            f"**{len(rows)} complex modes** at {p.speed_kmh:.0f} km/h "
            f"(Ω = {fast.speed:.2f} rad/s), ζ = {p.damping_pct:.1f} %"
            + (f", load {p.load_n:.0f} N" if p.load_n > 0 else ", unloaded")
            + (f" — **⚠ {unstable} unstable**" if unstable else " — all stable")
        )
        lines = [
            "| # | f (Hz) | n | wave | purity (%) | ζ (%) | stable |",
            "|--:|--:|:-:|:-:|--:|--:|:-:|",
        ]
        for r in rows:
            mark = "✓" if r["stable"] else "**⚠ unstable**"
            cells = [
                f"{r['index'] + 1}",
                f"{r['frequency_hz']:.2f}",
                _fmt_harmonic(r["harmonic"], r["direction"]),
                r["label"],
                f"{100 * r['purity']:.0f}",
                f"{100 * r['damping_ratio']:.2f}",
                mark,
            ]
            if r["index"] == sel:
                cells = [f"**{c}**" if not c.startswith("**") else c for c in cells]
                cells[0] = "▶ " + cells[0]
            lines.append("| " + " | ".join(cells) + " |")
        self.head.content = head
        self.table.content = "\n".join(lines)

    def clear(self, app, message):
        self.head.content = message
        self.table.content = ""


class _ImagePanel(Panel):
    placeholder = "computing…"

    def build(self, app):
        self.note = app.server.gui.add_markdown("")
        self.image = app.server.gui.add_image(plots.text_image(self.placeholder), format="png")

    def clear(self, app, message):
        self.note.content = message


class CampbellPanel(_ImagePanel):
    title = "Campbell"
    icon = viser.Icon.CHART_LINE

    def compute(self, app, fast, check):
        return app.engine.campbell(fast, check)

    def show(self, app, fast, data):
        self.image.image = plots.campbell_image(
            data, fast.params.speed_kmh, fast.bundle.radius, title=fast.bundle.preset.name
        )
        crit = data.critical_speed
        self.note.content = (
            "Branches tracked by MAC over 0–"
            f"{fast.params.max_speed_kmh:.0f} km/h; green line: current speed. "
            + (
                f"**⚠ unstable from {crit * fast.bundle.radius * 3.6:.0f} km/h.**"
                if crit is not None
                else "Stable over the whole range."
            )
        )


class FRFPanel(_ImagePanel):
    title = "FRF"
    icon = viser.Icon.WAVE_SINE

    def compute(self, app, fast, check):
        return app.engine.point_frf(fast), app.engine.markers(fast)

    def show(self, app, fast, data):
        res, markers = data
        self.image.image = plots.frf_image(res, markers, title=f"{fast.params.speed_kmh:.0f} km/h")
        self.note.content = (
            f"Tread impact v/λ = **{markers['tread_impact_hz']:.0f} Hz**, "
            f"cavity resonance c/(2π r) = **{markers['cavity_hz']:.0f} Hz** "
            f"(c = 343 m/s, r = {markers['cavity_radius_m'] * 1e3:.0f} mm)."
        )


class DispersionPanel(_ImagePanel):
    title = "Dispersion"
    icon = viser.Icon.GRID_DOTS

    def compute(self, app, fast, check):
        return app.engine.dispersion(fast)

    def show(self, app, fast, data):
        self.image.image = plots.dispersion_image(data, title=f"{fast.params.speed_kmh:.0f} km/h")
        self.note.content = (
            "Spatial Fourier transform of the tread's radial FRFs; circles: the Kim–Bolton "
            "pure-transport reference f_s + nΩ/2π (not the model)."
        )


# ---------------------------------------------------------------------------------------------
# the animation loop


def colour_legend(colours: np.ndarray, vmax_mm: float, colour_by: str) -> str:
    """HTML colour bar of the displacement-magnitude bands (0 .. the animation amplitude)."""
    stops = ", ".join(f"rgb({r},{g},{b})" for r, g, b in colours)
    what = "|u(t)|" if colour_by == "instantaneous" else "|shape| (amplitude)"
    return (
        '<div style="font-size:0.75rem;padding:0 0.75rem 0.25rem 0.75rem">'
        '<div style="height:0.6rem;border-radius:3px;'
        f'background:linear-gradient(to right, {stops})"></div>'
        '<div style="display:flex;justify-content:space-between;opacity:0.8">'
        f"<span>0</span><span>{what}, mm</span><span>{vmax_mm:.1f}</span></div></div>"
    )


class AnimationLoop(threading.Thread):
    """Sends the animated tyre to the clients at ``fps`` (vertex updates only, paced)."""

    def __init__(self, app: ExplorerApp, fps: float = 30.0):
        super().__init__(name="tyremodal-explorer-animation", daemon=True)
        self.app = app
        self.period = 1.0 / fps
        self.phase = 0.0
        self.time = 0.0
        self.frames = 0
        self.shown_generation = 0
        self.shown_at: dict[int, float] = {}
        self._halt = threading.Event()
        self._key = None
        self._bundle = None
        self._shape = None

    def stop(self) -> None:
        self._halt.set()

    def run(self) -> None:
        last = time.monotonic()
        while not self._halt.is_set():
            t0 = time.monotonic()
            try:
                self.step(t0 - last)
            except Exception:  # the loop must survive a bad frame
                log.exception("animation frame failed")
            last = t0
            self._halt.wait(max(0.0, self.period - (time.monotonic() - t0)))

    def step(self, dt: float) -> None:
        app = self.app
        res = app.result
        if res is None:
            return
        if app.scene_owner is not None:  # a panel draws the tyre (the transient playback)
            self._bundle = None  # redraw everything once it hands the view back
            return
        view = app.view.snapshot()
        b = res.bundle
        scene = app.tyre_view
        if self._bundle is not b:
            static_nodes = b.surface.node_reference + b.static_u
            scene.set_surface(b.surface, b.contact, static_nodes)
            self._bundle = b
            self._key = None
        nmodes = res.modes.eigenvalues.size
        index = min(max(int(view.mode_index), 0), nmodes - 1)
        key = (id(res), index, view.colour_by, view.amplitude_pct)
        changed = key != self._key
        if changed:
            shape = b.mode_shape(res.modes, index)
            peak = float(np.linalg.norm(np.abs(shape), axis=1).max()) or 1.0
            self._shape = shape / peak
            self._key = key
            app.legend.content = colour_legend(
                scene.colours, view.amplitude_pct / 100.0 * b.radius * 1e3, view.colour_by
            )
        if view.playing:
            self.phase = (self.phase + 2 * np.pi * view.rate_hz * dt) % (2 * np.pi)
            self.time += dt
        elif not changed:
            return
        amp = view.amplitude_pct / 100.0 * b.radius
        u_mode = amp * np.real(self._shape * np.exp(1j * self.phase))  # (ns, 3)
        u = b.static_u + u_mode
        positions = b.surface.positions(u)
        if view.colour_by == "amplitude":
            mag = amp * np.linalg.norm(np.abs(self._shape), axis=1)
        else:
            mag = np.linalg.norm(u_mode, axis=1)
        scalar = mag[b.surface.node_of_vertex]
        bands = band_of_faces(b.surface.faces, scalar, max(amp, 1e-12), scene.n_bands)
        scene.show(positions, bands, b.surface.node_reference + u)
        self.frames += 1
        if res.generation > self.shown_generation:
            self.shown_generation = res.generation
            self.shown_at[res.generation] = time.perf_counter()
        if app.live is not None:
            from .scene import vertex_colours

            z = res.modes.vectors[:, index]
            eta = np.real(z * np.exp(1j * self.phase)) * amp
            app.live.push(
                self.time,
                b.surface,
                positions,
                vertex_colours(scalar, max(amp, 1e-12)),
                {"series/modal_amplitudes": eta},
                basis=b.basis,
                contact=b.contact,
            )


class Renderer(threading.Thread):
    """Draws the slower panels' figures off the worker (presentation only, latest data wins).

    The worker hands over ``(panel, fast, data)``; a job whose result is older than the one on
    screen is dropped, so a fast slider drag never queues figures.
    """

    def __init__(self, app: ExplorerApp):
        super().__init__(name="tyremodal-explorer-renderer", daemon=True)
        self.app = app
        self._cond = threading.Condition()
        self._jobs: dict[int, tuple] = {}
        self._order: list[int] = []
        self._closed = False
        self._busy = False
        self.rendered = 0
        self.dropped = 0

    def submit(self, panel: Panel, fast: FastResult, data) -> None:
        with self._cond:
            key = id(panel)
            if key not in self._jobs:
                self._order.append(key)
            self._jobs[key] = (panel, fast, data)
            self._cond.notify_all()

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def idle(self) -> bool:
        with self._cond:
            return not self._jobs and not self._busy

    def run(self) -> None:
        while True:
            with self._cond:
                while not self._jobs and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                key = self._order.pop(0)
                panel, fast, data = self._jobs.pop(key)
                self._busy = True
            try:
                shown = self.app.result
                if shown is not None and fast.generation < shown.generation:
                    self.dropped += 1
                else:
                    panel.show(self.app, fast, data)
                    self.rendered += 1
            except Exception:
                log.exception("panel %s failed to draw", panel.title)
            finally:
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()


# ---------------------------------------------------------------------------------------------
# the application


class ExplorerApp:
    """The explorer server: GUI, worker, animation, optional live rerun stream.

    Parameters
    ----------
    model : str
        Preset name or TOML path to start on.
    host, port : str, int
        Where viser serves the page.
    light : bool
        Light render setting: no shadows, no environment map.
    rerun : {"off", "spawn", "serve"}
        Stream the animation live to rerun.
    n_modes : int
        Initial number of modes.
    fps : float
        Animation frame rate (30-60).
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
        speed_kmh: float = 60.0,
        start: bool = True,
    ) -> None:
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.light = light
        self.engine = Engine()
        self.slot = RequestSlot()
        self.cancel_event = threading.Event()
        self.view = ViewState()
        self._params_lock = threading.Lock()
        self.params = Params(model=model, n_modes=int(n_modes), speed_kmh=float(speed_kmh))
        self.result: FastResult | None = None
        self.error: str | None = None
        self.latencies: list[float] = []
        self._submitted_at: dict[int, float] = {}
        self._submit_lock = threading.Lock()
        self._mute = threading.local()
        self._mode_labels: dict[str, int] = {}
        self._custom_models: list[str] = []
        self.panels: list[Panel] = []
        self.scene_owner: Panel | None = None  # a panel drawing the tyre; the animation waits
        self.live: LiveLogger | None = None
        self.rerun_message = ""
        if rerun != "off":
            try:
                rec, self.rerun_message = start_live(rerun, host=host)
                self.live = LiveLogger(rec)
            except Exception as exc:  # a missing viewer must not stop the explorer
                self.rerun_message = f"rerun {rerun} failed: {exc}"
                log.warning(self.rerun_message)
        self._configure_scene()
        self._build_gui()
        self.tyre_view = ViserTyreView(self.server, light=light)
        from .transient_panel import TransientPanel  # viser GUI elements, built on demand

        for panel in (
            ModesPanel(),
            CampbellPanel(),
            FRFPanel(),
            DispersionPanel(),
            TransientPanel(),
        ):
            self.add_panel(panel)
        self.worker = Worker(
            self.slot, self._compute, on_error=self._on_error, cancel_event=self.cancel_event
        )
        self.animation = AnimationLoop(self, fps=fps)
        self.renderer = Renderer(self)
        if start:
            self.start()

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
        self.submit(self.params)

    def stop(self) -> None:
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
        """Record new physics inputs and queue them (what every GUI callback does)."""
        with self._params_lock:
            self.params = self.params.replace(**changes)
            p = self.params
        return self.submit(p)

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

    # ------------------------------------------------------------------ scene and GUI
    def _configure_scene(self) -> None:
        scene = self.server.scene
        scene.set_up_direction("+y")
        self._configure_rendering(self.light)
        cam = self.server.initial_camera
        cam.position = (0.46, 0.26, 0.80)
        cam.look_at = (0.0, -0.05, 0.0)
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
        presets = list_presets()
        model = self.params.model
        options = presets if model in presets else [*presets, model]
        if model not in presets:
            self._custom_models.append(model)
        with gui.add_folder("Model"):
            self.model_dd = gui.add_dropdown("Preset", options, initial_value=model)
            self.toml_text = gui.add_text("TOML path", "", hint="a preset file (.toml)")
            self.toml_button = gui.add_button("Load TOML", icon=viser.Icon.FILE_UPLOAD)
            self.model_note = gui.add_markdown("")
            self.progress = gui.add_progress_bar(0.0, animated=True, visible=False)
            self.cancel_button = gui.add_button(
                "Cancel computation", color="red", icon=viser.Icon.X, visible=False
            )
        with gui.add_folder("Operating point"):
            self.speed = gui.add_slider(
                "Speed (km/h)", 0.0, 200.0, 1.0, float(self.params.speed_kmh)
            )
            self.speed_note = gui.add_markdown("")
            self.load = gui.add_slider("Load (N)", 0.0, 6000.0, 100.0, 0.0)
            self.load_note = gui.add_markdown("")
            self.pressure = gui.add_slider("Pressure (kPa)", 0.0, 400.0, 5.0, 200.0)
            self.damping = gui.add_slider("Damping ζ (%)", 0.0, 10.0, 0.1, 2.0)
            self.n_modes = gui.add_slider("Modes", 12, 120, 2, int(self.params.n_modes))
        with gui.add_folder("Animation"):
            self.mode_dd = gui.add_dropdown("Mode", ["—"], initial_value="—")
            self.play_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            self.amplitude = gui.add_slider("Amplitude (% of R)", 0.0, 15.0, 0.5, 4.0)
            self.rate = gui.add_slider("Rate (cycles/s)", 0.1, 2.0, 0.05, 0.5)
            self.colour_dd = gui.add_dropdown(
                "Colour by", list(COLOUR_MODES), initial_value=next(iter(COLOUR_MODES))
            )
            self.legend = gui.add_html("")
            self.light_box = gui.add_checkbox(
                "Light rendering", self.light, hint="no shadows, no environment map"
            )
        with gui.add_folder("FRF markers", expand_by_default=False):
            self.block = gui.add_number("Block length λ (m)", 0.03, min=0.002, max=0.5, step=0.001)
            self.cavity = gui.add_number(
                "Cavity mean radius (m)",
                0.24,
                min=0.01,
                max=5.0,
                step=0.005,
                hint="l_cav = 2π r; a ring preset has no cavity: 0.8 R by default",
            )
            self.frf_kind = gui.add_dropdown("FRF kind", FRF_KINDS, initial_value="mobility")
        with gui.add_folder("Recording (rerun)", expand_by_default=False):
            self.cycles = gui.add_slider("Cycles", 1, 10, 1, 3)
            self.download = gui.add_button("Download .rrd", icon=viser.Icon.DOWNLOAD)
            self.rerun_note = gui.add_markdown(
                self.rerun_message
                or "Records the selected mode in physical time: mesh, modal amplitudes, "
                "contact-node displacement."
            )
        self.results = gui.add_panel()
        self._wire_callbacks()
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

    def _wire_callbacks(self) -> None:
        def on(handle, fn):
            def cb(event):
                if self.is_muted():
                    return
                fn(handle.value)

            handle.on_update(cb)

        on(
            self.model_dd,
            lambda v: self.set_params(model=v, pressure_kpa=None, cavity_radius_m=None),
        )
        on(self.speed, lambda v: self.set_params(speed_kmh=float(v)))
        on(self.load, lambda v: self.set_params(load_n=float(v)))
        on(self.pressure, lambda v: self.set_params(pressure_kpa=float(v)))
        on(self.damping, lambda v: self.set_params(damping_pct=float(v)))
        on(self.n_modes, lambda v: self.set_params(n_modes=int(v)))
        on(self.block, lambda v: self.set_params(block_length_m=float(v)))
        on(self.cavity, lambda v: self.set_params(cavity_radius_m=float(v)))
        on(self.frf_kind, lambda v: self.set_params(frf_kind=str(v)))
        on(self.mode_dd, lambda v: self.view.update(mode_index=self._mode_labels.get(v, 0)))
        on(self.amplitude, lambda v: self.view.update(amplitude_pct=float(v)))
        on(self.rate, lambda v: self.view.update(rate_hz=float(v)))
        on(self.light_box, self.set_light)
        on(
            self.colour_dd,
            lambda v: self.view.update(colour_by=COLOUR_MODES.get(v, "instantaneous")),
        )

        @self.toml_button.on_click
        def _(event):
            path = self.toml_text.value.strip()
            if not path:
                self._show_error("enter the path of a .toml preset first")
                return
            self.set_params(model=path, pressure_kpa=None, cavity_radius_m=None)

        @self.play_button.on_click
        def _(event):
            playing = not self.view.playing
            self.view.update(playing=playing)
            self.play_button.label = "Pause" if playing else "Play"
            self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY

        @self.cancel_button.on_click
        def _(event):
            self.cancel_event.set()

        @self.download.on_click
        def _(event):
            data = self.recording_bytes()
            if data is None:
                return
            name = f"tyre-modal-{self.result.bundle.preset.name}.rrd"
            if event.client is not None:
                event.client.send_file_download(name, data)
            else:
                self.server.send_file_download(name, data)

    # ------------------------------------------------------------------ worker stages
    def _progress(self, fraction, text) -> None:
        self.progress.visible = True
        self.progress.animated = fraction is None
        self.progress.value = 100.0 if fraction is None else float(100 * fraction)
        self.cancel_button.visible = True
        self.model_note.content = f"⏳ {text}"

    def _end_progress(self) -> None:
        if self.progress.visible:
            self.progress.visible = False
            self.cancel_button.visible = False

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
        self._publish(fast)
        for panel in self.panels:
            if panel.fast:
                panel.show(self, fast, panel.compute(self, fast, check))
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
            data = panel.compute(self, fast, check)
            check()
            self.renderer.submit(panel, fast, data)

    def _admissible(self, params: Params) -> Params:
        """A free ring carries no road load: drop the load (and show it) instead of failing."""
        if params.load_n <= 0:
            return params
        preset = self.engine.preset(params)
        if preset.kind == "ring" and not (
            preset.foundation_radial > 0 or preset.foundation_tangential > 0
        ):
            with self._params_lock:
                if self.params.load_n == params.load_n:
                    self.params = self.params.replace(load_n=0.0)
            with self.muted():
                self.load.value = 0.0
            return params.replace(load_n=0.0)
        return params

    def _publish(self, fast: FastResult) -> None:
        """Push a new fast result: labels, mode selector, model-dependent controls."""
        prev = self.result
        b = fast.bundle
        p = fast.params
        index = self._track_mode(prev, fast)
        self.result = fast
        self.view.update(mode_index=index)
        self.error = None
        with self.muted():
            if prev is None or prev.bundle is not b:
                self._sync_model_controls(fast)
            labels = {}
            for r in mode_rows(fast.modes):
                flag = "" if r["stable"] else "  ⚠ unstable"
                lab = (
                    f"#{r['index'] + 1}  {r['frequency_hz']:.2f} Hz  "
                    f"n={_fmt_harmonic(r['harmonic'], r['direction'])}  "
                    f"{r['label']} {100 * r['purity']:.0f} %{flag}"
                )
                labels[lab] = r["index"]
            self._mode_labels = labels
            names = list(labels)
            self.mode_dd.options = names
            self.mode_dd.value = names[index]
        self.speed_note.content = (
            f"Ω = v/R = **{fast.speed:.2f} rad/s** (R = {b.radius * 1e3:.1f} mm, "
            f"v = {fast.speed_ms:.2f} m/s)"
        )
        if p.load_n > 0:
            npatch = (
                int((b.basis.road_springs > 0).sum()) if b.basis.road_springs is not None else 0
            )
            self.load_note.content = (
                f"deflection **{b.deflection_mm:.2f} mm** at {b.basis.load:.0f} N, "
                f"{npatch} contact nodes"
                + ("" if b.static_exact else " (static shape drawn approximately)")
            )
        else:
            self.load_note.content = "unloaded (inflated only): no road contact"
        self.status.content = self._status_text(fast)
        self.model_note.content = self._model_text(fast)

    def _status_text(self, fast: FastResult) -> str:
        b = fast.bundle
        rows = mode_rows(fast.modes)
        unstable = sum(not r["stable"] for r in rows)
        split = split_summary(fast, 2)
        sel = rows[min(self.view.mode_index, len(rows) - 1)]
        p = fast.params
        lines = [
            f"**{b.preset.name}** · {b.preset.kind} · {b.info.get('dof', 0)} DOF · "
            f"{b.basis.nmodes} modes",
            f"v = **{p.speed_kmh:.0f} km/h** · "
            + (
                f"F = **{p.load_n:.0f} N** ({b.deflection_mm:.1f} mm)"
                if p.load_n > 0
                else "unloaded"
            )
            + f" · ζ = {p.damping_pct:.1f} %",
            f"Animating #{sel['index'] + 1}: **{sel['frequency_hz']:.2f} Hz**, "
            f"n = {_fmt_harmonic(sel['harmonic'], sel['direction'])}, "
            f"{sel['label']} ({100 * sel['purity']:.0f} %), ζ = {100 * sel['damping_ratio']:.2f} %"
            + ("" if sel["stable"] else " **⚠ unstable**"),
        ]
        lines.append(split_text(split))
        lines.append(f"**⚠ {unstable} unstable mode(s)**" if unstable else "all modes stable")
        return "  \n".join(lines)

    def _model_text(self, fast: FastResult) -> str:
        b = fast.bundle
        src = "cache" if b.info.get("cache_hit") else "computed"
        pr = b.preset
        text = f"{pr.description or pr.name}  \nbasis from {src}"
        if b.has_pressure:
            text += f", p = {pr.pressure / 1e3:.0f} kPa"
        return text

    def _sync_model_controls(self, fast: FastResult) -> None:
        """Controls that depend on the model (called muted, when the basis changes)."""
        b = fast.bundle
        pr = b.preset
        model = fast.params.model
        if model not in self.model_dd.options:
            self._custom_models.append(model)
            self.model_dd.options = [*self.model_dd.options, model]
        self.model_dd.value = model
        self.pressure.visible = b.has_pressure
        if b.has_pressure:
            kpa = pr.pressure / 1e3
            self.pressure.max = max(400.0, 2 * kpa)
            self.pressure.value = kpa
        free_ring = pr.kind == "ring" and not (
            pr.foundation_radial > 0 or pr.foundation_tangential > 0
        )
        self.load.disabled = free_ring
        self.load.hint = "a free ring cannot carry a road load" if free_ring else None
        if fast.params.cavity_radius_m is None:
            self.cavity.value = round(b.cavity_radius, 4)

    def _track_mode(self, prev: FastResult | None, fast: FastResult) -> int:
        """Keep the selected mode across results: on the same basis the mode of largest MAC
        (:func:`follow_mode`); on another basis the same n and travel direction, nearest f."""
        m = fast.modes
        if prev is None:
            n2 = [j for j in range(m.n.size) if m.n[j] == 2]
            return n2[0] if n2 else 0
        old = min(self.view.mode_index, prev.modes.n.size - 1)
        if prev.bundle is fast.bundle:  # same basis: follow the shape, not the label
            return follow_mode(prev.modes, m, old)
        n_old, d_old = int(prev.modes.n[old]), prev.modes.direction[old]
        f_old = float(prev.modes.frequencies_hz[old])
        same = [j for j in range(m.n.size) if m.n[j] == n_old and m.direction[j] == d_old]
        if not same:
            same = [j for j in range(m.n.size) if m.n[j] == n_old]
        if same:
            return int(min(same, key=lambda j: abs(m.frequencies_hz[j] - f_old)))
        return min(old, m.n.size - 1)

    # ------------------------------------------------------------------ errors
    def _show_error(self, message: str) -> None:
        self.error = message
        self.model_note.content = f"**⚠ Error:** {message}"

    def _on_error(self, params: Params, exc: BaseException) -> None:
        self._end_progress()
        text = str(exc) or type(exc).__name__
        self._revert_to_shown(None)
        self._show_error(text)

    def _revert_to_shown(self, note: str | None) -> None:
        """Return the basis-defining inputs to those of the result on screen."""
        shown = self.result
        if shown is None:
            if note:
                self.model_note.content = note
            return
        sp = shown.params
        with self._params_lock:
            self.params = self.params.replace(
                model=sp.model, n_modes=sp.n_modes, load_n=sp.load_n, pressure_kpa=sp.pressure_kpa
            )
        with self.muted():
            self.model_dd.value = sp.model
            self.n_modes.value = int(sp.n_modes)
            self.load.value = float(sp.load_n)
            if shown.bundle.has_pressure:
                self.pressure.value = shown.bundle.preset.pressure / 1e3
        if note:
            self.model_note.content = note

    # ------------------------------------------------------------------ recording
    def recording_bytes(self) -> bytes | None:
        """An ``.rrd`` of the selected mode (physical time), or None before the first result."""
        fast = self.result
        if fast is None:
            return None
        view = self.view.snapshot()
        index = min(view.mode_index, fast.modes.eigenvalues.size - 1)
        return rrd_bytes(
            lambda rec: record_mode(
                rec,
                fast,
                index,
                amplitude_fraction=max(view.amplitude_pct, 0.5) / 100.0,
                cycles=float(self.cycles.value),
            ),
            blueprint=mode_blueprint(
                radius=fast.bundle.radius, frequency_hz=float(fast.modes.frequencies_hz[index])
            ),
            application_id=APP_MODE,
        )


def check_model(model: str) -> None:
    """Raise PresetError early for a CLI model that does not load."""
    load_preset(model)
