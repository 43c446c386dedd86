"""The explorer: a viser web GUI over the solver, animating the loaded, rolling tyre's modes.

Threads (all state lives in one :class:`ExplorerApp` per server; GUI elements are the server's,
so every client sees and edits the same state):

* viser's callbacks record the new value (:class:`~explorer.gui.state.Params` or
  :class:`~explorer.gui.state.ViewState`) and return;
* one worker (:class:`~explorer.gui.state.Worker`) computes the newest request: the basis (if new),
  the complex modes at the requested speed and the mode table (the fast stage), then, once the
  sliders rest for :data:`SETTLE_SECONDS`, the slower panels (Campbell, FRF, dispersion); stale
  requests are dropped between stages;
* a renderer thread draws the slower panels' figures from the worker's data (:class:`Renderer`;
  presentation only, the newest data wins);
* the animation loop sends the tyre's vertex positions at a paced rate (:class:`AnimationLoop`).

The results panel is a list of :class:`~explorer.gui.panels.base.Panel` objects; a new analysis adds
a tab with ``app.add_panel(MyPanel())`` and gets its ``compute`` called on the worker and ``show``
called with the result, like the built-in ones (the transient response:
:mod:`explorer.gui.panels.transient`). A panel that draws the tyre itself sets ``app.scene_owner``
to itself; the animation loop then waits.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Iterator

import numpy as np
import viser

from solver.presets import load_preset
from solver.rolling.speed import kmh_from_omega
from solver.rolling.stability import UnstableSpeedError

from ..plots import gui_images as plots
from ..recording import APP_MODE, LiveLogger, mode_blueprint, record_mode, rrd_bytes, start_live
from .engine import (
    Engine,
    FastResult,
    follow_mode,
    instability_text,
    mode_rows,
    prestress_text,
    split_summary,
    split_text,
)
from .panels.base import Panel, resend
from .scene import ViserTyreView, band_of_faces
from .scenes import SCENES, Scene, bryan_split_hz, get_scene
from .state import (
    FRF_KINDS,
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
"""Once no input has come for this long (s), the server's values are pushed to every client."""

PARAM_FIELD = {f.name: f for f in PARAM_FIELDS}
VIEW_FIELD = {f.name: f for f in VIEW_FIELDS}

NO_SCENE = "— choose a demo —"
DEFAULT_CAMERA = ((0.46, 0.26, 0.80), (0.0, -0.05, 0.0))
"""Camera position and look-at point (m, y up) a client starts with."""

COLOUR_MODES = {"instantaneous |u(t)|": "instantaneous", "amplitude |shape|": "amplitude"}


# ---------------------------------------------------------------------------------------------
# panels of the results window


def _fmt_pct(ratio: float) -> str:
    """A ratio as a percentage with two decimals, never "-0.00" (ζ = 0 of an undamped mode
    comes out of the eigen-solver as ±1e-17)."""
    text = f"{100 * ratio:.2f}"
    return "0.00" if text == "-0.00" else text


def has_foundation(preset) -> bool:
    """The preset's ring sits on a foundation (spokes): a free ring has none, a torus none."""
    return getattr(preset, "kind", "") == "ring" and (
        getattr(preset, "foundation_radial", 0) > 0
        or getattr(preset, "foundation_tangential", 0) > 0
    )


def mounted(preset) -> bool:
    """The tyre sits on a rim: a torus (clamped at its beads) or a ring on a foundation."""
    return getattr(preset, "kind", "") != "ring" or has_foundation(preset)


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
                _fmt_pct(r["damping_ratio"]),
                mark,
            ]
            if r["index"] == sel:
                cells = [f"**{c}**" if not c.startswith("**") else c for c in cells]
                cells[0] = "▶ " + cells[0]
            lines.append("| " + " | ".join(cells) + " |")
        why = instability_text(fast)
        self.head.content = head + (f"  \n{why}" if why else "")
        self.table.content = "\n".join(lines)

    def clear(self, app, message):
        self.head.content = message
        self.table.content = ""


class _ImagePanel(Panel):
    placeholder = "computing…"
    shown_image: np.ndarray | None = None  # the figure on screen (exported as PNG)
    _shown: tuple | None = None  # (data object, options) of the figure on screen
    drawn = 0  # figures drawn (a reused result is not drawn again)

    def put(self, data, options: tuple, draw) -> None:
        """Show ``draw()`` unless the figure of this very ``data`` object with these
        ``options`` is on screen already (a result reused from the cache is not redrawn)."""
        if self._shown is not None and self._shown[0] is data and self._shown[1] == options:
            return
        image = draw()
        self.image.image = image
        self.shown_image = image
        self._shown = (data, options)
        self.drawn += 1

    def build(self, app):
        self.note = app.server.gui.add_markdown("")
        self.image = app.server.gui.add_image(plots.text_image(self.placeholder), format="png")

    def clear(self, app, message):
        self.note.content = message


def _param_control(app: ExplorerApp, handle, name: str) -> None:
    """Wire a panel's control to the physics input ``name`` (checked like every input)."""

    def apply(value):
        if isinstance(value, int | float) and not isinstance(value, bool):
            value = float(value)
        app.set_params(**{name: value})

    def cb(event):
        if not app.is_muted():
            app.user_input(handle, apply, handle.value)

    handle.on_update(cb)
    app.extra_controls.append((handle, name))


class CampbellPanel(_ImagePanel):
    title = "Campbell"
    icon = viser.Icon.CHART_LINE
    follows_selection = True  # the animated mode's branch is highlighted

    def build(self, app):
        super().build(app)
        gui = app.server.gui
        fs, ff = PARAM_FIELD["max_speed_kmh"], PARAM_FIELD["campbell_fmax_hz"]
        p = app.params
        self.top_speed = gui.add_slider(fs.label, fs.lo, fs.hi, 10.0, p.max_speed_kmh)
        self.top_freq = gui.add_number(
            ff.label,
            p.campbell_fmax_hz,
            min=ff.lo,
            max=ff.hi,
            step=1.0,
            hint="e.g. 30 Hz for the free ring's n = 2 pair; 0: 1.25 × the top standing mode",
        )
        _param_control(app, self.top_speed, "max_speed_kmh")
        _param_control(app, self.top_freq, "campbell_fmax_hz")

    def compute(self, app, fast, check):
        return app.engine.campbell(fast, check)

    def show(self, app, fast, data):
        m = fast.modes
        selected = float(m.frequencies_hz[min(app.view.mode_index, m.n.size - 1)])
        self.put(
            data,
            (fast.params.speed_kmh, selected, fast.params.campbell_fmax_hz),
            lambda: plots.campbell_image(
                data,
                fast.params.speed_kmh,
                fast.bundle.rolling_radius,
                title=fast.bundle.preset.name,
                selected_hz=selected,
                fmax_hz=fast.params.campbell_fmax_hz or None,
            ),
        )
        crit = data.critical_speed
        self.note.content = (
            "Branches tracked by MAC over 0–"
            f"{fast.params.max_speed_kmh:.0f} km/h, labelled n and F(orward) / B(ackward) / "
            "S(tanding) at the right; green line: current speed; yellow band and dot: "
            "the animated mode. "
            + (
                f"**⚠ unstable from "
                f"{kmh_from_omega(crit, radius_m=fast.bundle.rolling_radius):.0f} km/h.**"
                if crit is not None
                else "Stable over the whole range."
            )
        )


class FRFPanel(_ImagePanel):
    title = "FRF"
    icon = viser.Icon.WAVE_SINE

    def build(self, app):
        super().build(app)
        gui = app.server.gui
        p = app.params
        fd, fr, fx = (
            PARAM_FIELD[k] for k in ("frf_drive_deg", "frf_response_deg", "frf_direction")
        )
        self.drive = gui.add_slider(fd.label, fd.lo, fd.hi, 5.0, p.frf_drive_deg)
        self.response = gui.add_slider(fr.label, fr.lo, fr.hi, 5.0, p.frf_response_deg)
        self.direction = gui.add_dropdown(fx.label, fx.choices, initial_value=p.frf_direction)
        self.live_note = gui.add_markdown(
            "**Interactive:** hover for values, drag to zoom, double-click to reset."
        )
        x0 = np.array([1.0, 2.0])
        self.magnitude = gui.add_uplot(
            (x0, np.array([1.0, 1.0])),
            ({"label": "f (Hz)"}, {"label": "|H|", "stroke": "#1f3b73", "width": 1.5}),
            scales={"x": {"time": False}, "y": {"distr": 3}},
            aspect=1.9,
        )
        self.phase = gui.add_uplot(
            (x0, np.array([0.0, 0.0])),
            ({"label": "f (Hz)"}, {"label": "phase (°)", "stroke": "#8c4a00", "width": 1.2}),
            scales={"x": {"time": False}, "y": {"range": [-180.0, 180.0]}},
            aspect=3.2,
        )
        _param_control(app, self.drive, "frf_drive_deg")
        _param_control(app, self.response, "frf_response_deg")
        _param_control(app, self.direction, "frf_direction")

    def compute(self, app, fast, check):
        p = fast.params
        res = app.engine.point_frf(
            fast,
            drive_beta=float(np.radians(p.frf_drive_deg)),
            response_beta=float(np.radians(p.frf_response_deg)),
            direction=p.frf_direction,
        )
        return res, app.engine.markers(fast)

    def show(self, app, fast, data):
        res, markers = data
        p = fast.params
        title = f"{p.speed_kmh:.0f} km/h"
        kind = "Point" if p.frf_drive_deg == p.frf_response_deg else "Transfer"
        where = (
            f"{kind} {res.kind}, {p.frf_direction}, drive β = {p.frf_drive_deg:.0f}°"
            + (f" → β = {p.frf_response_deg:.0f}°" if kind == "Transfer" else "")
        ).replace("-", "−")

        def draw():
            f = np.asarray(res.frequencies_hz, dtype=float)
            h = res.frf[0, 0]
            unit = plots.FRF_UNITS.get(res.kind, "")
            mag = np.abs(h)
            self.magnitude.data = (f, np.where(mag > 0, mag, np.nan))
            self.magnitude.series = (
                {"label": "f (Hz)"},
                {"label": f"|H| ({unit})", "stroke": "#1f3b73", "width": 1.5},
            )
            self.magnitude.title = where
            self.phase.data = (f, np.degrees(np.angle(h)))
            return plots.frf_image(res, markers, title=title, where=where)

        self.put(res, (tuple(sorted(markers.items())), title, where), draw)
        self.note.content = (
            "β is the angle about the axle, −90° the contact patch. "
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
        title = f"{fast.params.speed_kmh:.0f} km/h"
        self.put(data, (title,), lambda: plots.dispersion_image(data, title=title))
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
        self._arrow_key = None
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
            scene.set_surface(b.surface, b.contact, static_nodes, foundation=mounted(b.preset))
            self._bundle = b
            self._key = None
            self._arrow_key = None
        nmodes = res.modes.eigenvalues.size
        index = min(max(int(view.mode_index), 0), nmodes - 1)
        key = (id(res), index, view.colour_by, view.amplitude_pct)
        changed = key != self._key
        standing = res.modes.direction[index] == "standing"
        wave = 0 if standing else int(np.sign(res.modes.harmonic[index]))
        arrow_key = (id(b), float(np.sign(res.speed)), wave)
        if arrow_key != self._arrow_key:
            scene.set_arrows(b.radius, b.surface.width, spin=res.speed, wave=wave)
            self._arrow_key = arrow_key
        if changed:
            shape = b.mode_shape(res.modes, index)
            peak = float(np.linalg.norm(np.abs(shape), axis=1).max()) or 1.0
            self._shape = shape / peak
            self._key = key
            app.legend.content = colour_legend(
                scene.colours, view.amplitude_pct / 100.0 * b.radius * 1e3, view.colour_by
            )
        if view.playing:
            phase = (self.phase + 2 * np.pi * view.rate_hz * dt) % (2 * np.pi)
            self.phase = phase if np.isfinite(phase) else 0.0  # never stuck at NaN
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
        Largest estimated peak memory of a model (``solver.memory.check_fits``; default: its
        share of the physical memory); a bigger one is refused before it is built.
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
        self._sync_cond = threading.Condition()
        self._sync_due: float | None = None
        self._stopping = False
        self.panels: list[Panel] = []
        self.extra_controls: list[tuple] = []  # (panel control, Params field) pairs
        self._scene_owner: Panel | None = None  # a panel drawing the tyre; the animation waits
        self._split: tuple | None = None  # (result, its split_summary)
        self.pending_mode = None  # (n, direction) a scene asks to animate on its next result
        self.current_scene: Scene | None = None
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
        self._limit_uploads(MAX_UPLOAD_BYTES)
        self._build_gui()
        self.tyre_view = ViserTyreView(self.server, light=light)
        from .panels.transient import TransientPanel  # viser GUI elements, built on demand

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
        self.syncer = threading.Thread(
            target=self._sync_loop, name="tyremodal-explorer-sync", daemon=True
        )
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
                self.animation._arrow_key = None  # redrawn when the view comes back
            self.refresh_texts()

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
            elif getattr(panel, "follows_selection", False) and panel._shown is not None:
                self.renderer.submit(panel, fast, panel._shown[0])  # redraw its highlight

    def _view_text(self, fast: FastResult) -> str:
        """What the 3D view shows, in words."""
        if self._scene_owner is not None:
            return (
                f"**The 3D view shows the {self._scene_owner.title.lower()} playback** (see its "
                "tab; untick *Show in 3D* there to return to the mode animation)."
            )
        m = fast.modes
        j = min(self.view.mode_index, m.n.size - 1)
        d = m.direction[j]
        travel = {
            "forward": "travels **with** the rotation (forward wave)",
            "backward": "travels **against** the rotation (backward wave)",
        }.get(d, "does not travel (standing wave)")
        b = fast.bundle
        parts = [
            "**What am I looking at.** The axle-fixed (Eulerian) frame: the axle stays put, the "
            "material flows round at Ω (grey arrow: direction of rotation)"
            + (", the road stays still under it" if b.contact.loaded else "")
            + f". The animated mode (n = {int(m.n[j])}) {travel}"
            + ("; black arrow: its travel." if d != "standing" else ".")
            + " Colours: displacement magnitude of the mode, blue = 0 to red = the largest "
            "(scale below); the shape is exaggerated to the *Amplitude* slider.",
        ]
        if b.contact.loaded:
            parts.append("Magenta dots and outline: the contact patch on the road.")
        if has_foundation(b.preset):
            parts.append("Grey spokes: the ring's elastic foundation (sidewall springs).")
        elif b.preset.kind == "ring":
            parts.append("A free ring: no foundation, no road; inflated only.")
        return " ".join(parts)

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
        with self._sync_cond:
            self._stopping = True
            self._sync_cond.notify_all()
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

        Every value is checked against :data:`~explorer.gui.state.PARAM_FIELDS` (and the model
        against the catalogue) first; a refused request changes nothing.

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
        self._schedule_sync()
        return self.submit(p)

    def _check_model(self, model) -> str:
        names = self.catalogue.model_names()
        if not isinstance(model, str) or model not in names:
            raise InputError(
                "model", f"Preset = {model!r} refused: must be one of the listed models"
            )
        return model

    def set_view(self, **changes) -> None:
        """Record new animation inputs, checked against :data:`~explorer.gui.state.VIEW_FIELDS`;
        a new selection or playing state updates every text that describes it at once."""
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
        self._schedule_sync()

    def step_mode(self, step: int) -> int:
        """Select the next (``step`` = +1) or previous (−1) mode of the table (wrapping)."""
        res = self.result
        if res is None:
            return self.view.mode_index
        count = res.modes.eigenvalues.size
        index = (self.view.mode_index + int(step)) % count
        self.set_view(mode_index=index)
        return index

    def partner_mode(self) -> int:
        """Switch between the forward and backward wave of the selected mode's order n: the
        mode of the same n travelling the other way, nearest in frequency (unchanged if none)."""
        res = self.result
        if res is None:
            return self.view.mode_index
        m = res.modes
        j = min(self.view.mode_index, m.n.size - 1)
        other = {"forward": "backward", "backward": "forward"}.get(m.direction[j])
        cand = [k for k in range(m.n.size) if m.n[k] == m.n[j] and m.direction[k] == other]
        if not cand:
            return j
        k = int(min(cand, key=lambda k: abs(m.frequencies_hz[k] - m.frequencies_hz[j])))
        self.set_view(mode_index=k)
        return k

    def reset(self) -> int:
        """Every input back to its start value: the model and operating point the server was
        started on, the animation settings, the 3D view handed back to the mode animation."""
        for panel in self.panels:
            release = getattr(panel, "release_view", None)
            if release is not None and self._scene_owner is panel:
                release()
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
        self.scene_note.content = ""
        with self.muted():
            self.scene_dd.value = NO_SCENE
        cam = self.server.initial_camera
        cam.position, cam.look_at = DEFAULT_CAMERA
        for client in self.server.get_clients().values():
            client.camera.position, client.camera.look_at = DEFAULT_CAMERA
        with self._params_lock:
            self.params = self.defaults
        self.refresh_texts()
        self.sync_clients()
        self._schedule_sync()
        return self.submit(self.defaults)

    # ------------------------------------------------------------------ exports
    def table_csv(self) -> str:
        """The mode table on screen as CSV (one row per complex mode)."""
        import csv
        import io

        fast = self.result
        if fast is None:
            raise ValueError("no result yet: nothing to export")
        out = io.StringIO()
        w = csv.writer(out)
        p = fast.params
        w.writerow(
            [
                f"# {fast.bundle.preset.name}",
                f"v = {p.speed_kmh:g} km/h",
                f"F = {p.load_n:g} N",
                f"zeta = {p.damping_pct:g} %",
                f"centrifugal = {p.centrifugal}",
            ]
        )
        w.writerow(
            [
                "index",
                "frequency_hz",
                "n",
                "harmonic",
                "direction",
                "label",
                "purity",
                "damping_ratio_pct",
                "stable",
            ]
        )
        for r in mode_rows(fast.modes):
            w.writerow(
                [
                    r["index"] + 1,
                    f"{r['frequency_hz']:.6g}",
                    r["n"],
                    r["harmonic"],
                    r["direction"],
                    r["label"],
                    f"{r['purity']:.4f}",
                    _fmt_pct(r["damping_ratio"]),
                    r["stable"],
                ]
            )
        return out.getvalue()

    def plots_zip(self) -> bytes:
        """The mode table (CSV) and every plot on screen (PNG) in one .zip."""
        import io
        import zipfile

        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modes.csv", self.table_csv())
            for panel in self.panels:
                image = getattr(panel, "shown_image", None)
                if image is not None:
                    z.writestr(f"{panel.title.lower()}.png", _png(image))
        return buf.getvalue()

    def screenshot_png(self, client, *, width: int = 1280, height: int = 800) -> bytes:
        """A PNG of the 3D view as ``client`` renders it (viser's ``get_render``)."""
        img = client.get_render(height=height, width=width, transport_format="png", timeout=20.0)
        return _png(np.asarray(img))

    def user_input(self, handle, apply, value) -> bool:
        """Apply one client's value; refuse it (nothing changes) when it is out of range.

        A refused value resets every client's control to the server's value and shows one
        message naming the control and its range. Returns whether it was accepted.
        """
        try:
            apply(value)
        except (InputError, UserFileError) as exc:
            self.refused += 1
            self._show_error(str(exc))
            self.sync_clients()
            self._schedule_sync()  # and once more when the input rests (crossing echoes)
            return False
        return True

    # ------------------------------------------------------------------ every client converges
    def _schedule_sync(self) -> None:
        with self._sync_cond:
            self._sync_due = time.monotonic() + SYNC_QUIET_SECONDS
            self._sync_cond.notify_all()

    def _sync_loop(self) -> None:
        """Push the server's values once input has been quiet for SYNC_QUIET_SECONDS."""
        while True:
            with self._sync_cond:
                while not self._stopping and (
                    self._sync_due is None or time.monotonic() < self._sync_due
                ):
                    wait = None if self._sync_due is None else self._sync_due - time.monotonic()
                    self._sync_cond.wait(wait if wait is None else max(wait, 0.0))
                if self._stopping:
                    return
                self._sync_due = None
            try:
                self.sync_clients()
            except Exception:  # a failed push must not end the loop (the next one retries)
                log.exception("pushing the server's values to the clients failed")

    def control_values(self) -> list[tuple]:
        """(control, value) pairs every client should show: the server's accepted state."""
        with self._params_lock:
            p = self.params
        v = self.view.snapshot()
        colour = next(k for k, c in COLOUR_MODES.items() if c == v.colour_by)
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
        with self.muted():
            for handle, value in values:
                with contextlib.suppress(ValueError, TypeError):
                    handle.value = value
                resend(handle)
        self.syncs += 1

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

    def _limit_uploads(self, limit: int) -> None:
        """Drop an upload as soon as its declared or received size exceeds ``limit`` bytes.

        viser buffers every part of an upload in memory until the last one arrives; the upload
        callbacks check the size too, but that comes too late to protect the server's memory.
        (viser has no public hook for this: the handlers sit beside its own.)
        """
        from viser import _messages as msgs

        gui = self.server.gui
        states = gui._current_file_upload_states

        def refuse(uuid: str, size: int) -> None:
            if states.pop(uuid, None) is not None:
                self.refused += 1
                self._show_error(f"upload refused: {size:,} bytes, the limit is {limit:,} bytes")

        def on_start(client_id, message) -> None:
            if message.size_bytes > limit:
                refuse(message.transfer_uuid, int(message.size_bytes))

        def on_part(client_id, message) -> None:
            state = states.get(message.transfer_uuid)
            if state is not None and state["transferred_bytes"] > limit:
                refuse(message.transfer_uuid, int(state["transferred_bytes"]))

        gui._websock_interface.register_handler(msgs.FileTransferStartUpload, on_start)
        gui._websock_interface.register_handler(msgs.FileTransferPart, on_part)

    # ------------------------------------------------------------------ scene and GUI
    def _configure_scene(self) -> None:
        scene = self.server.scene
        scene.set_up_direction("+y")
        self._configure_rendering(self.light)
        cam = self.server.initial_camera
        cam.position, cam.look_at = DEFAULT_CAMERA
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
        with gui.add_folder("Lecture"):
            self.scene_dd = gui.add_dropdown(
                "Scene",
                [NO_SCENE, *(s.title for s in SCENES)],
                initial_value=NO_SCENE,
                hint="a ready-made demo: model, operating point, mode, camera and a few words",
            )
            self.scene_note = gui.add_markdown("")
            self.reset_button = gui.add_button(
                "Reset to defaults", icon=viser.Icon.REFRESH, hint="model, operating point, view"
            )
            self.screenshot_button = gui.add_button(
                "Screenshot (PNG)", icon=viser.Icon.CAMERA, hint="the 3D view as you see it"
            )
            self.export_button = gui.add_button(
                "Export table + plots (.zip)",
                icon=viser.Icon.DOWNLOAD,
                hint="modes.csv and the Campbell, FRF and dispersion PNGs",
            )
        model = self.params.model
        F = PARAM_FIELD
        with gui.add_folder("Model"):
            self.model_dd = gui.add_dropdown(
                "Preset", self.catalogue.model_names(), initial_value=model
            )
            self.upload_preset = gui.add_upload_button(
                "Upload preset (.toml)",
                icon=viser.Icon.FILE_UPLOAD,
                mime_type=".toml",
                hint="a preset file from your computer, parsed on the server in memory "
                "(at most 1 MB); it joins the Preset list",
            )
            self.model_note = gui.add_markdown("")
            self.progress = gui.add_progress_bar(0.0, animated=True, visible=False)
            self.cancel_button = gui.add_button(
                "Cancel computation", color="red", icon=viser.Icon.X, visible=False
            )
        with gui.add_folder("Operating point"):

            def slider(name, step, initial):
                f = F[name]
                return gui.add_slider(f.label, f.lo, f.hi, step, initial)

            self.speed = slider("speed_kmh", 1.0, float(self.params.speed_kmh))
            self.speed_note = gui.add_markdown("")
            self.load = slider("load_n", 100.0, float(self.params.load_n))
            self.load_note = gui.add_markdown("")
            self.pressure = slider("pressure_kpa", 5.0, 200.0)
            self.damping = slider("damping_pct", 0.1, 2.0)
            self.n_modes = slider("n_modes", 2, int(self.params.n_modes))
            self.centrifugal_box = gui.add_checkbox(
                F["centrifugal"].label,
                bool(self.params.centrifugal),
                hint="the hoop stress of a spinning tyre (centrifugal prestress stiffness); "
                "off = the thesis's spin-softening model, which makes the free ring unstable "
                "near 45 km/h",
            )
        with gui.add_folder("Animation"):
            self.mode_dd = gui.add_dropdown("Mode", ["—"], initial_value="—")
            self.play_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            self.prev_button = gui.add_button("Previous mode", icon=viser.Icon.CHEVRON_LEFT)
            self.next_button = gui.add_button("Next mode", icon=viser.Icon.CHEVRON_RIGHT)
            self.partner_button = gui.add_button(
                "Forward ⇄ backward",
                icon=viser.Icon.ARROWS_LEFT_RIGHT,
                hint="the same n travelling the other way",
            )
            self.view_note = gui.add_markdown("")
            va, vr = VIEW_FIELD["amplitude_pct"], VIEW_FIELD["rate_hz"]
            self.amplitude = gui.add_slider(va.label, va.lo, va.hi, 0.5, 4.0)
            self.rate = gui.add_slider(vr.label, vr.lo, vr.hi, 0.05, 0.5)
            self.colour_dd = gui.add_dropdown(
                "Colour by", list(COLOUR_MODES), initial_value=next(iter(COLOUR_MODES))
            )
            self.legend = gui.add_html("")
            self.light_box = gui.add_checkbox(
                "Light rendering", self.light, hint="no shadows, no environment map"
            )
        with gui.add_folder("FRF markers", expand_by_default=False):
            fb, fc = F["block_length_m"], F["cavity_radius_m"]
            self.block = gui.add_number(fb.label, 0.03, min=fb.lo, max=fb.hi, step=0.001)
            self.cavity = gui.add_number(
                fc.label,
                0.24,
                min=fc.lo,
                max=fc.hi,
                step=0.005,
                hint="l_cav = 2π r; a ring preset has no cavity: 0.8 R by default",
            )
            self.frf_kind = gui.add_dropdown(
                F["frf_kind"].label, FRF_KINDS, initial_value="mobility"
            )
        with gui.add_folder("Recording (rerun)", expand_by_default=False):
            fy = VIEW_FIELD["cycles"]
            self.cycles = gui.add_slider(fy.label, fy.lo, fy.hi, 1, 3)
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
                self.user_input(handle, fn, handle.value)

            handle.on_update(cb)

        def number(v):
            """A GUI number as float (a bool or a string is refused by the field check)."""
            return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else v

        on(
            self.model_dd,
            lambda v: self.set_params(model=v, pressure_kpa=None, cavity_radius_m=None),
        )
        on(self.speed, lambda v: self.set_params(speed_kmh=number(v)))
        on(self.load, lambda v: self.set_params(load_n=number(v)))
        on(self.pressure, lambda v: self.set_params(pressure_kpa=number(v)))
        on(self.damping, lambda v: self.set_params(damping_pct=number(v)))
        on(self.n_modes, lambda v: self.set_params(n_modes=v))
        on(self.centrifugal_box, lambda v: self.set_params(centrifugal=v))
        on(self.block, lambda v: self.set_params(block_length_m=number(v)))
        on(self.cavity, lambda v: self.set_params(cavity_radius_m=number(v)))
        on(self.frf_kind, lambda v: self.set_params(frf_kind=v))
        on(self.mode_dd, self._select_mode)
        on(self.amplitude, lambda v: self.set_view(amplitude_pct=number(v)))
        on(self.rate, lambda v: self.set_view(rate_hz=number(v)))
        on(self.cycles, lambda v: self.set_view(cycles=v))
        on(self.light_box, self._set_light_checked)
        on(self.colour_dd, self._select_colour)

        @self.upload_preset.on_upload
        def _(event):
            f = self.upload_preset.value
            self.user_input(self.upload_preset, self.add_preset_upload, (f.name, f.content))

        @self.play_button.on_click
        def _(event):
            self.set_view(playing=not self.view.playing)

        @self.prev_button.on_click
        def _(event):
            self.step_mode(-1)

        @self.next_button.on_click
        def _(event):
            self.step_mode(+1)

        @self.partner_button.on_click
        def _(event):
            self.partner_mode()

        on(self.scene_dd, self._select_scene)

        @self.reset_button.on_click
        def _(event):
            self.reset()

        def download(event, name: str, make) -> None:
            try:
                data = make(event.client)
            except (ValueError, TimeoutError) as exc:
                self._show_error(f"export failed: {exc}")
                return
            target = event.client if event.client is not None else self.server
            target.send_file_download(name, data, save_immediately=True)

        @self.screenshot_button.on_click
        def _(event):
            if event.client is None:
                return
            download(event, "tyre-modal-view.png", self.screenshot_png)

        @self.export_button.on_click
        def _(event):
            download(event, "tyre-modal-export.zip", lambda client: self.plots_zip())

        @self.cancel_button.on_click
        def _(event):
            self.cancel_event.set()

        @self.download.on_click
        def _(event):
            data = self.recording_bytes()
            if data is None:
                return
            name = f"tyre-modal-{self.result.bundle.preset.name}.rrd"
            target = event.client if event.client is not None else self.server
            target.send_file_download(name, data, save_immediately=True)  # one click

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

    def _publish(self, fast: FastResult, check: Check) -> None:
        """Push a new fast result: labels, mode selector, model-dependent controls, the fast
        panels; ``self.result`` is set last, once every text describes it."""
        prev = self.result
        b = fast.bundle
        p = fast.params
        index = self._track_mode(prev, fast)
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
            f"Ω = v/R_e = **{fast.speed:.2f} rad/s** (R_e = R − δ/3 = "
            f"{b.rolling_radius * 1e3:.1f} mm, v = {fast.speed_ms:.2f} m/s)"
        )
        if p.load_n > 0:
            npatch = int((b.basis.road.springs > 0).sum()) if b.basis.road is not None else 0
            self.load_note.content = (
                f"deflection **{b.deflection_mm:.2f} mm** at {b.basis.load:.0f} N, "
                f"{npatch} contact nodes"
                + ("" if b.static_exact else " (static shape drawn approximately)")
            )
        else:
            self.load_note.content = (
                "a free ring: no road, no foundation"
                if b.preset.kind == "ring" and not has_foundation(b.preset)
                else "unloaded: no road contact"
            ) + (", inflated" if b.has_pressure else ", not inflated")
        self.status.content = self._status_text(fast)
        self.view_note.content = self._view_text(fast)
        self.model_note.content = self._model_text(fast)
        for panel in self.panels:
            if panel.fast:
                panel.show(self, fast, panel.compute(self, fast, check))
        self.result = fast
        self._schedule_sync()  # once input rests, every client shows these accepted values

    def _status_text(self, fast: FastResult) -> str:
        b = fast.bundle
        rows = mode_rows(fast.modes)
        unstable = sum(not r["stable"] for r in rows)
        cached = self._split
        if cached is not None and cached[0] is fast:
            split = cached[1]
        else:
            split = split_summary(fast, 2)
            self._split = (fast, split)
        sel = rows[min(self.view.mode_index, len(rows) - 1)]
        owner = self._scene_owner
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
            (
                f"3D view: **{owner.title.lower()} playback**; the mode animation waits "
                f"(selected #{sel['index'] + 1}): "
                if owner is not None
                else f"Animating #{sel['index'] + 1}"
                + ("" if self.view.playing else " (paused)")
                + ": "
            )
            + f"**{sel['frequency_hz']:.2f} Hz**, "
            f"n = {_fmt_harmonic(sel['harmonic'], sel['direction'])}, "
            f"{sel['label']} ({100 * sel['purity']:.0f} %), ζ = {_fmt_pct(sel['damping_ratio'])} %"
            + ("" if sel["stable"] else " **⚠ unstable**"),
        ]
        lines.append(split_text(split))
        lines.append(prestress_text(fast))
        if split["tracked"] and b.preset.kind == "ring" and not has_foundation(b.preset):
            lines.append(
                f"Bryan (thin ring, first order in Ω): Δ = 2nΩ(n²−1)/((n²+1)2π) = "
                f"{bryan_split_hz(2, fast.speed):.2f} Hz"
            )
        lines.append(f"**⚠ {unstable} unstable mode(s)**" if unstable else "all modes stable")
        return "  \n".join(lines)

    def _model_text(self, fast: FastResult) -> str:
        b = fast.bundle
        src = "read from the cache" if b.info.get("cache_hit") else "computed for this model"
        pr = b.preset
        text = f"{pr.description or pr.name}  \nmodal basis {src}"
        if b.has_pressure:
            text += f", p = {pr.pressure / 1e3:.0f} kPa"
        return text

    def _sync_model_controls(self, fast: FastResult) -> None:
        """Controls that depend on the model (called muted, when the basis changes)."""
        b = fast.bundle
        pr = b.preset
        names = self.catalogue.model_names()
        if list(self.model_dd.options) != names:
            self.model_dd.options = names
        self.model_dd.value = fast.params.model
        # the model's own preset decides: a pressure set to 0 keeps its control
        self.pressure.visible = b.inflatable
        if b.inflatable:
            self.pressure.value = pr.pressure / 1e3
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
        wanted, self.pending_mode = self.pending_mode, None
        if wanted is not None:  # a scene's mode: order n, travel direction, nearest frequency
            n_w, d_w = wanted
            same = [j for j in range(m.n.size) if m.n[j] == n_w and d_w in (None, m.direction[j])]
            same = same or [j for j in range(m.n.size) if m.n[j] == n_w]
            if same:
                return int(min(same, key=lambda j: m.frequencies_hz[j]))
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
        """A request the solver refused (e.g. a loaded state it cannot stand behind): show the
        message and keep the result on screen, with every input back at its values."""
        self._end_progress()
        text = str(exc) or type(exc).__name__
        self._revert_to_shown(None, failed=params)
        self._show_error(text)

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
        self.sync_clients()
        if note:
            self.model_note.content = note

    # ------------------------------------------------------------------ user input
    def _select_mode(self, label) -> None:
        if label not in self._mode_labels:
            raise InputError("mode_index", f"Mode = {label!r} refused: choose a listed mode")
        self.set_view(mode_index=self._mode_labels[label])

    def _select_scene(self, label) -> None:
        if label == NO_SCENE:
            return
        scene = next((s for s in SCENES if s.title == label), None)
        if scene is None:
            raise InputError("scene", f"Scene = {label!r} refused: choose a listed scene")
        self.load_scene(scene.name)

    def load_scene(self, name: str) -> int:
        """Load the scene ``name`` (:mod:`explorer.gui.scenes`): its model and operating point
        (validated like any input), the mode to animate, the camera and its text."""
        scene: Scene = get_scene(name)
        for panel in self.panels:
            release = getattr(panel, "release_view", None)
            if release is not None and self._scene_owner is panel:
                release()
        self.pending_mode = (scene.n, scene.direction)
        self.current_scene = scene
        with self.muted():
            self.scene_dd.value = scene.title
        self.scene_note.content = f"**{scene.title}.** {scene.text}"
        cam = self.server.initial_camera
        cam.position, cam.look_at = scene.camera_position, scene.camera_look_at
        for client in self.server.get_clients().values():
            client.camera.position = scene.camera_position
            client.camera.look_at = scene.camera_look_at
        gen = self.set_params(
            model=scene.model,
            speed_kmh=scene.speed_kmh,
            load_n=scene.load_n,
            centrifugal=scene.centrifugal,
            campbell_fmax_hz=scene.campbell_fmax_hz,
            pressure_kpa=None,
            cavity_radius_m=None,
        )
        if scene.transient is not None:
            for panel in self.panels:
                configure = getattr(panel, "configure_run", None)
                if configure is not None:
                    gen = configure(scene.transient, run=True) or gen
        return gen

    def _select_colour(self, label) -> None:
        if label not in COLOUR_MODES:
            raise InputError(
                "colour_by", f"Colour by = {label!r} refused: one of {', '.join(COLOUR_MODES)}"
            )
        self.set_view(colour_by=COLOUR_MODES[label])

    def _set_light_checked(self, value) -> None:
        if not isinstance(value, bool):
            raise InputError("light", f"Light rendering = {value!r} refused: on or off")
        self.set_light(value)
        self._schedule_sync()

    def add_preset_upload(self, upload: tuple[str, bytes]) -> str:
        """An uploaded preset (file name, bytes): parsed in memory, added to the Preset list
        and chosen. Raises UserFileError / PresetError (shown; nothing changes)."""
        name, content = upload
        try:
            key = self.catalogue.add_preset_upload(name, content)
        except ValueError as exc:  # PresetError, UserFileError: the file's own problem
            raise UserFileError(str(exc)) from None
        with self.muted():
            self.model_dd.options = self.catalogue.model_names()
        self.set_params(model=key, pressure_kpa=None, cavity_radius_m=None)
        return key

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
                cycles=float(view.cycles),
            ),
            blueprint=mode_blueprint(
                radius=fast.bundle.radius, frequency_hz=float(fast.modes.frequencies_hz[index])
            ),
            application_id=APP_MODE,
        )


def _png(image: np.ndarray) -> bytes:
    """PNG bytes of an RGB(A) uint8 image."""
    import io

    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(np.asarray(image)).save(out, format="PNG")
    return out.getvalue()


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
