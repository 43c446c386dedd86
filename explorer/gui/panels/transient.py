"""The explorer's Transient panel: the loaded, rolling tyre on a road, in the time domain.

The panel (a tab of the results window, :class:`explorer.gui.panels.base.Panel`) holds the road and
run inputs and a Run button. A click records a :class:`RunRequest` and submits the current
:class:`~explorer.gui.state.Params` to the worker, like a slider does; the worker reaches the
panel's ``compute`` once the sliders rest and runs ``solver.transient.stepping.simulate`` on the
current operating point (rotating model *without* road springs: the transient adds the nonlinear
road itself). ``simulate`` polls ``cancel``, which returns True when the Cancel button was pressed
or a newer request exists: a new Run or a slider change stops a running transient at once, and the
request, still pending, is run again at the newest operating point; Cancel drops it. Errors (a bad
road spec, an unloaded tyre) are shown in the panel; the worker lives on.

A finished run is kept on the panel (:attr:`TransientPanel.run`) and presented at once: the
time-series plots (total contact force, hub force F_y, contact-centre vertical displacement, the
scrubber time marked), a time scrubber with play/pause, and the tyre in the 3D view, drawn as the
static deformed shape plus the (exaggerated) dynamic displacement Φ η(t) with the contact patch
(candidate nodes whose contact force is > 0) and the road profile. While the panel shows a run in
3D it owns the scene (``app.scene_owner``) and the mode animation waits.

Every run is logged to rerun (``explorer.recording.record_transient``) on a background thread:
an ``.rrd`` for the download button and, when the explorer streams live (``--rerun spawn|serve``),
a recording of its own sent to the same viewer.

Nothing here computes physics: the response comes from ``simulate``, the road from
``solver.transient.road_profiles.parse_road``; this module maps both onto the display.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import itertools
import logging
import math
import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import viser

from solver.rolling.rotating import rotating_model
from solver.rolling.speed import kmh_from_omega
from solver.transient.road_profiles import ISO8608_CLASSES, RoadProfile, parse_road
from solver.transient.stepping import Cancelled, TransientResult, simulate

from ...plots import gui_images as plots
from ...recording import (
    APP_TRANSIENT,
    new_recording,
    record_transient,
    rrd_bytes,
    transient_blueprint,
)
from ..scene import ContactGeometry, band_of_faces
from ..state import TRANSIENT_FIELDS, InputError, Superseded, validate
from ..userfiles import UserFileError
from .base import Panel, PanelHost, resend

if TYPE_CHECKING:  # pragma: no cover
    from ..engine import FastResult
    from ..state import Check, Params

__all__ = [
    "MAX_FRAMES",
    "MAX_STEPS",
    "ROAD_KINDS",
    "RunRequest",
    "TimeSeriesPlot",
    "TransientPanel",
    "TransientRun",
    "road_spec",
]

log = logging.getLogger(__name__)

ROAD_KINDS = (
    "flat",
    "sine",
    "cleat",
    "ISO 8608 random",
    "thesis example",
    "custom spec",
    "CSV file",
)
"""The road choices of the GUI (each but "CSV file" becomes a
``solver.transient.road_profiles.parse_road`` spec; a CSV file is one the client uploaded or one of
the server's ``--user-dir``, by name)."""

NO_FILE = "—"

MAX_STEPS = 500_000
"""Largest number of time steps of one run (``simulate`` polls Cancel every 2 % of the run)."""

MAX_FRAMES = 10_001
"""Largest number of saved time steps (the output interval grows for longer runs)."""

DEFAULT_OUTPUT_INTERVAL = 1e-4
"""Saved-step interval (s) for short runs: ``simulate``'s 10 kHz output rate."""

PLAYER_FPS = 30.0
INTRO = (
    "The rolling tyre on a road at the current operating point (speed, load, damping, modes), "
    "with the nonlinear road contact."
)
PLOT_PERIOD_PLAYING = 0.25
"""While playing, the plots' time marker is redrawn at most this often (s)."""

_RUN_NUMBERS = itertools.count(1)


def road_spec(kind: str, **v) -> str:
    """The ``parse_road`` spec of a GUI road choice (GUI units: mm for heights and lengths).

    >>> road_spec("sine", amplitude_mm=1.0, wavelength_m=0.2)
    'sine:amp=0.001,wavelength=0.2'
    """
    if kind == "flat":
        return "flat"
    if kind == "sine":
        return f"sine:amp={v['amplitude_mm'] * 1e-3!r},wavelength={float(v['wavelength_m'])!r}"
    if kind == "cleat":
        return f"cleat:height={v['height_mm'] * 1e-3!r},length={v['length_mm'] * 1e-3!r}"
    if kind == "ISO 8608 random":
        return f"iso8608:class={v['road_class']},seed={int(v['seed'])}"
    if kind == "thesis example":
        return "thesis"
    if kind == "custom spec":
        spec = str(v["spec"]).strip()
        if spec.partition(":")[0].strip().lower() == "csv":
            raise ValueError(
                "Road spec: csv:PATH names a file on the server and is not accepted here; "
                "upload the CSV (Road = CSV file, Upload road CSV) instead"
            )
        return spec
    if kind == "CSV file":
        if v.get("file", NO_FILE) == NO_FILE:
            raise ValueError("Road = CSV file: upload a road CSV or choose a Road file")
        return f"csv:{v['file']}"
    raise ValueError(f"road choice {kind!r} must be one of {', '.join(ROAD_KINDS)}")


def output_interval(duration: float, dt: float) -> int:
    """``save_every`` for a run: 10 kHz output, coarser so that at most MAX_FRAMES are saved."""
    nsteps = math.ceil(duration / dt - 1e-9)
    every = max(1, round(DEFAULT_OUTPUT_INTERVAL / dt))
    return max(every, math.ceil(nsteps / (MAX_FRAMES - 1)))


@dataclass(frozen=True, eq=False)
class RunRequest:
    """What the Run button asked for (SI units)."""

    number: int
    road: str
    duration: float
    dt: float
    profile: RoadProfile | None = None  # a CSV file's profile, parsed when Run was pressed


@dataclass(eq=False)
class TransientRun:
    """A finished transient with what its display needs.

    Attributes
    ----------
    request : RunRequest
    params : Params
        The operating point it was computed at.
    fast : FastResult
        Its basis bundle (surface, static shape, contact geometry) and speed.
    road : RoadProfile
    result : TransientResult
    centre_row : int
        Row of the contact-patch centre node in ``result.displacement``.
    peak_dynamic : float
        Largest dynamic displacement of a surface node over (a sample of) the saved steps (m).
    exaggeration : float
        Default display scale of the dynamic displacement.
    seconds : float
        Wall time of the run (s).
    recording : Future
        Bytes of the run's ``.rrd`` (written on a background thread).
    """

    request: RunRequest
    params: Params
    fast: FastResult
    road: RoadProfile
    result: TransientResult
    centre_row: int
    peak_dynamic: float
    exaggeration: float
    seconds: float
    recording: concurrent.futures.Future | None = None
    live_note: str = ""
    info: dict = field(default_factory=dict)

    @property
    def number(self) -> int:
        return self.request.number

    @property
    def nframes(self) -> int:
        return int(self.result.time.size)

    def frame_of(self, t: float) -> int:
        """Index of the saved step nearest to time ``t`` (s)."""
        time_ = self.result.time
        return int(np.clip(np.rint(t / max(self.output_dt, 1e-300)), 0, time_.size - 1))

    @property
    def output_dt(self) -> float:
        t = self.result.time
        return float(t[1] - t[0]) if t.size > 1 else float(self.result.dt)

    def dynamic(self, index: int) -> np.ndarray:
        """Dynamic displacement Φ η of the surface nodes at a saved step, (ns, 3) (m)."""
        shapes = self.fast.bundle.surface_shapes  # (ns, 3, m)
        return np.einsum("ncm,m->nc", shapes, self.result.modal[:, index])

    def centre_uy(self) -> np.ndarray:
        """Vertical dynamic displacement of the contact-patch centre node (m)."""
        return np.asarray(self.result.displacement[self.centre_row, 1])


def _peak_dynamic(bundle, modal: np.ndarray, max_frames: int = 300) -> float:
    nt = modal.shape[1]
    idx = np.unique(np.linspace(0, nt - 1, min(max_frames, nt)).astype(int))
    u = np.einsum("ncm,mt->tnc", bundle.surface_shapes, modal[:, idx])
    return float(np.linalg.norm(u, axis=2).max())


def _auto_exaggeration(radius: float, peak: float) -> float:
    """Scale so that the largest dynamic displacement shows as 3 % of the radius (1..1000)."""
    if peak <= 0:
        return 1.0
    s = float(np.clip(0.03 * radius / peak, 1.0, 1000.0))
    digits = 1 - math.floor(math.log10(s))
    return float(round(s, max(digits, 0) if s < 10 else digits))


# ---------------------------------------------------------------------------------------------
# the time-series figure (drawn once per run; the time marker is painted into the pixels)


class TimeSeriesPlot:
    """Total contact force, hub force F_y and the contact-centre vertical displacement over time.

    The figure is drawn once; :meth:`image` paints the vertical time marker into a copy of its
    pixels (cheap enough to follow the scrubber).
    """

    MARKER = np.array([214, 39, 40], dtype=np.uint8)

    def __init__(self, run: TransientRun):
        import matplotlib

        res = run.result
        t_ms = res.time * 1e3
        with matplotlib.rc_context(plots._STYLE):
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            fig = Figure(figsize=(5.6, 4.6), dpi=plots.DPI, layout="constrained")
            FigureCanvasAgg(fig)
            axes = fig.subplots(3, 1, sharex=True)
        load = float(run.fast.bundle.basis.load)
        rows = (
            (res.total_contact_force, "contact force (N)", "#1f3b73", load, "static load"),
            (res.hub_force[1], "hub force F_y (N)", "#2b7a3d", load, "static load"),
            (run.centre_uy() * 1e3, "centre u_y (mm)", "#8c4a00", 0.0, "static"),
        )
        for ax, (y, label, colour, ref, ref_label) in zip(axes, rows, strict=True):
            ax.plot(t_ms, y, color=colour, lw=1.0)
            ax.axhline(ref, color="#888888", lw=0.8, ls="--", label=ref_label)
            ax.set_ylabel(label)
            ax.grid(True, color="#dddddd", linewidth=0.6)
            for s in ("top", "right"):
                ax.spines[s].set_visible(False)
        axes[-1].set_xlabel("time (ms)")
        axes[0].set_xlim(t_ms[0], t_ms[-1] if t_ms[-1] > t_ms[0] else t_ms[0] + 1.0)
        p = run.params
        axes[0].set_title(
            f"Run {run.number}: {res.road}\n{run.fast.bundle.preset.name}, "
            f"{p.speed_kmh:.0f} km/h, {load:.0f} N, ζ = {p.damping_pct:.1f} %; "
            "dashed: the static value",
            loc="left",
            fontsize=8.5,
        )
        self.base = plots.render(fig)
        h = self.base.shape[0]
        self._axes = []
        for ax in axes:
            bb = ax.get_window_extent()
            x0, x1 = ax.get_xlim()
            self._axes.append(
                (bb.x0, bb.x1, round(h - bb.y1), round(h - bb.y0), float(x0), float(x1))
            )

    def image(self, t: float | None) -> np.ndarray:
        """The figure with a vertical marker at time ``t`` (s); None: no marker."""
        img = self.base.copy()
        if t is None:
            return img
        w = img.shape[1]
        for px0, px1, r0, r1, x0, x1 in self._axes:
            frac = (1e3 * t - x0) / (x1 - x0) if x1 > x0 else 0.0
            col = round(px0 + float(np.clip(frac, 0.0, 1.0)) * (px1 - px0))
            c0, c1 = max(col - 1, 0), min(col + 1, w)
            img[max(r0, 0) : max(r1, 0), c0:c1] = self.MARKER
        return img


# ---------------------------------------------------------------------------------------------
# the panel


class TransientPanel(Panel):
    """The Transient tab (registered by :class:`~explorer.gui.app.ExplorerApp`)."""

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
            self.road_dd = gui.add_dropdown("Road", ROAD_KINDS, initial_value="sine")
            self.sine_amp = gui.add_number(
                "Amplitude (mm)", 1.0, min=0.0, max=50.0, step=0.05, hint="r = A sin(2π ξ/λ)"
            )
            self.sine_wl = gui.add_number(
                "Wavelength (m)", 0.2, min=0.005, max=20.0, step=0.005, hint="λ"
            )
            self.cleat_h = gui.add_number("Cleat height (mm)", 10.0, min=0.0, max=50.0, step=0.5)
            self.cleat_l = gui.add_number("Cleat length (mm)", 20.0, min=1.0, max=500.0, step=1.0)
            self.iso_class = gui.add_dropdown(
                "ISO 8608 class", tuple(ISO8608_CLASSES), initial_value="C"
            )
            self.iso_seed = gui.add_number("Seed", 1, min=0, max=1_000_000, step=1)
            self.custom = gui.add_text(
                "Road spec",
                "sine:amp=0.001,wavelength=0.1",
                hint="flat | sine:amp=M,wavelength=M | cleat:height=M,length=M | "
                "iso8608:class=C,seed=1 | thesis (SI units); a CSV road: Road = CSV file",
            )
            self.road_file = gui.add_dropdown(
                "Road file",
                self._road_names(app),
                initial_value=NO_FILE,
                hint="an uploaded road CSV, or a CSV of the server's --user-dir",
            )
            self.road_upload = gui.add_upload_button(
                "Upload road CSV",
                icon=viser.Icon.FILE_UPLOAD,
                mime_type=".csv",
                hint="rows of x (m), h (m), x increasing; parsed on the server in memory "
                "(at most 1 MB)",
            )
            self.duration = gui.add_number(
                "Duration (s)", 0.2, min=0.001, max=10.0, step=0.01, hint="simulated time"
            )
            self.dt_ms = gui.add_number(
                "Time step (ms)",
                0.1,
                min=0.001,
                max=2.0,
                step=0.001,
                hint="default 0.1 ms; the linear part is exact at any step, the contact "
                "(nodes entering and leaving the patch) is second order",
            )
            self.spec_note = gui.add_markdown("")
            self.run_button = gui.add_button("Run transient", icon=viser.Icon.PLAYER_PLAY)
            self.cancel_button = gui.add_button(
                "Cancel transient", color="red", icon=viser.Icon.X, visible=False
            )
            self.progress = gui.add_progress_bar(0.0, animated=False, visible=False)
            self.status = gui.add_markdown("*No transient run yet: choose a road and press Run.*")
        with gui.add_folder("Playback"):
            self.time_slider = gui.add_slider("Time (ms)", 0.0, 1.0, 0.1, 0.0, disabled=True)
            self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, disabled=True)
            self.readout = gui.add_markdown("")
            self.plot = gui.add_image(
                plots.text_image("time series appear after a run"), format="png", visible=False
            )
            self.spectrum_note = gui.add_markdown("")
            self.spectrum = gui.add_image(
                plots.text_image("the hub force spectrum appears after a run"),
                format="png",
                visible=False,
            )
            self.show3d = gui.add_checkbox(
                "Show in 3D",
                False,
                disabled=True,
                hint="draw the run's tyre in the 3D view instead of the mode animation",
            )
            self.rate = gui.add_slider(
                "Rate (× real time)",
                0.01,
                1.0,
                0.01,
                0.05,
                hint="playback: simulated seconds per wall-clock second",
            )
            self.exaggeration = gui.add_number(
                "Exaggeration ×",
                1.0,
                min=1.0,
                max=10_000.0,
                step=0.1,
                hint="the static shape is drawn true to scale; the dynamic displacement Φη "
                "(and the road profile) is multiplied by this factor",
            )
        with gui.add_folder("Recording (rerun)"):
            self.download = gui.add_button(
                "Download transient .rrd", icon=viser.Icon.DOWNLOAD, disabled=True
            )
            self.rec_note = gui.add_markdown(
                "Every run is logged: contact, hub and patch series, modal coordinates, the "
                "centre node's displacement, the tyre mesh per frame and the contact patch."
                + (" Streamed live to the rerun viewer too." if app.live is not None else "")
            )
        self._sync_road_inputs()
        self._wire(app)

    def _numbers(self) -> dict:
        """The numeric inputs, by :data:`~explorer.gui.state.TRANSIENT_FIELDS` name."""
        return {
            "sine_amp": self.sine_amp,
            "sine_wl": self.sine_wl,
            "cleat_h": self.cleat_h,
            "cleat_l": self.cleat_l,
            "iso_seed": self.iso_seed,
            "duration": self.duration,
            "dt_ms": self.dt_ms,
            "rate": self.rate,
            "exaggeration": self.exaggeration,
        }

    def _road_names(self, app: PanelHost) -> list[str]:
        return [NO_FILE, *app.catalogue.road_names()]

    def _wire(self, app: PanelHost) -> None:
        # the accepted values (what a run uses); a refused value leaves them unchanged
        self.values = {k: h.value for k, h in self._numbers().items()}
        self.values.update(road=self.road_dd.value, iso_class=self.iso_class.value)
        self.values["road_file"] = NO_FILE

        def user(handle, fn):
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

        def accept(name, then=None):
            def fn(value):
                self.values.update(validate({name: value}, TRANSIENT_FIELDS))
                if then is not None:
                    then(self.values[name])

            return fn

        def choice(name, options):
            def fn(value):
                if not isinstance(value, str) or value not in options():
                    raise InputError(name, f"{name} = {value!r} refused: choose a listed entry")
                self.values[name] = value
                self._sync_road_inputs()

            return fn

        user(self.road_dd, choice("road", lambda: ROAD_KINDS))
        user(self.iso_class, choice("iso_class", lambda: tuple(ISO8608_CLASSES)))
        user(self.road_file, choice("road_file", lambda: self._road_names(app)))
        for name in ("sine_amp", "sine_wl", "cleat_h", "cleat_l", "iso_seed"):
            user(self._numbers()[name], accept(name, lambda v: self._sync_road_inputs()))
        user(self.duration, accept("duration"))
        user(self.dt_ms, accept("dt_ms"))
        user(self.rate, accept("rate"))
        user(self.custom, lambda v: self._sync_road_inputs())
        user(
            self.time_slider,
            lambda v: self._on_scrub(validate({"time_ms": v}, TRANSIENT_FIELDS)["time_ms"]),
        )
        user(self.show3d, lambda v: self.take_view() if v else self.release_view())
        user(self.exaggeration, accept("exaggeration", lambda v: self._redraw()))
        # choosing a mode or playing the mode animation returns the 3D view to the modes
        user(app.mode_dd, lambda v: self.release_view())

        @self.road_upload.on_upload
        def _(event):
            f = self.road_upload.value
            try:
                self.add_road_upload(f.name, f.content)
            except ValueError as exc:  # UserFileError, a malformed CSV: the file's problem
                self._refuse(str(exc))

        @self.run_button.on_click
        def _(event):
            self.request_run()

        @self.cancel_button.on_click
        def _(event):
            self.cancel_run()

        @self.play_button.on_click
        def _(event):
            self.set_playing(not self._playing)

        @app.play_button.on_click
        def _(event):
            self.release_view()

        @self.download.on_click
        def _(event):
            run = self.shown
            if run is None:
                return
            try:
                data = self.recording_bytes(run)
            except Exception as exc:
                self.rec_note.content = f"**⚠ recording failed:** {exc}"
                return
            name = f"tyre-modal-transient-{run.fast.bundle.preset.name}-run{run.number}.rrd"
            target = event.client if event.client is not None else app.server
            target.send_file_download(name, data)

    def _sync_road_inputs(self) -> None:
        kind = self.values["road"] if hasattr(self, "values") else self.road_dd.value
        for h, kinds in (
            (self.road_file, ("CSV file",)),
            (self.road_upload, ("CSV file",)),
            (self.sine_amp, ("sine",)),
            (self.sine_wl, ("sine",)),
            (self.cleat_h, ("cleat",)),
            (self.cleat_l, ("cleat",)),
            (self.iso_class, ("ISO 8608 random",)),
            (self.iso_seed, ("ISO 8608 random",)),
            (self.custom, ("custom spec",)),
        ):
            h.visible = kind in kinds
        if not hasattr(self, "values"):
            return
        try:
            spec = self.road_spec()
        except ValueError as exc:
            self.spec_note.content = f"**⚠** {exc}"
            return
        extra = (
            " — the thesis's `y_con_func.m`: the road rises 5 cm in 0.1 s, then a travelling sine"
            if kind == "thesis example"
            else ""
        )
        self.spec_note.content = f"road spec `{spec}`{extra}"

    def road_spec(self) -> str:
        """The road spec of the accepted inputs (a CSV file: ``csv:<catalogue name>``)."""
        v = self.values
        return road_spec(
            v["road"],
            amplitude_mm=float(v["sine_amp"]),
            wavelength_m=float(v["sine_wl"]),
            height_mm=float(v["cleat_h"]),
            length_mm=float(v["cleat_l"]),
            road_class=v["iso_class"],
            seed=int(v["iso_seed"]),
            spec=self.custom.value,
            file=v["road_file"],
        )

    def road_profile(self) -> RoadProfile | None:
        """The chosen CSV file's profile (Road = CSV file), None for the other roads."""
        if self.values["road"] != "CSV file":
            return None
        if self.values["road_file"] == NO_FILE:
            raise UserFileError("Road = CSV file: upload a road CSV or choose a Road file first")
        return self.app.catalogue.road(self.values["road_file"])

    def add_road_upload(self, filename: str, content: bytes) -> str:
        """An uploaded road CSV: parsed in memory, listed under Road file and chosen."""
        name = self.app.catalogue.add_road_upload(filename, content)
        with self.app.muted():
            self.road_file.options = self._road_names(self.app)
            self.road_file.value = name
            self.road_dd.value = "CSV file"
        self.values.update(road_file=name, road="CSV file")
        self._sync_road_inputs()
        return name

    def _refuse(self, message: str) -> None:
        """A refused input: every client's controls back to the accepted values, and why."""
        self.app.refused += 1
        self.sync_controls()
        self.spec_note.content = f"**⚠** {message}"

    def sync_controls(self) -> None:
        """Set the panel's controls of every client to the accepted values (muted)."""
        handles = {**self._numbers(), "road": self.road_dd, "iso_class": self.iso_class}
        handles["road_file"] = self.road_file
        with self.app.muted():
            for name, h in handles.items():
                with contextlib.suppress(ValueError, TypeError):
                    h.value = self.values[name]
                resend(h)

    # ------------------------------------------------------------------ requests
    def request_run(self) -> int | None:
        """What the Run button does: record the request, queue the current operating point.

        Returns the worker generation (None when the inputs are refused at once).
        """
        app = self.app
        try:
            spec = self.road_spec()
            req = RunRequest(
                number=next(_RUN_NUMBERS),
                road=spec,
                duration=float(self.values["duration"]),
                dt=float(self.values["dt_ms"]) * 1e-3,
                profile=self.road_profile(),
            )
        except ValueError as exc:  # a bad road spec or file: shown, nothing queued
            self._fail(str(exc))
            return None
        with self._req_lock:
            replaced = self._request is not None
            self._request = req
            self._cancel.clear()
        self.error = None
        self.progress_fraction = 0.0
        self.progress.value = 0.0
        self.progress.visible = True
        self.cancel_button.visible = True
        self.status.content = f"⏳ run {req.number} queued" + (
            " (replaces the pending run)" if replaced else ""
        )
        return app.set_params()

    def configure_run(self, values: dict, *, run: bool = False) -> int | None:
        """Set the road and run inputs (``road`` one of the road kinds, numbers by
        :data:`~explorer.gui.state.TRANSIENT_FIELDS` name), checked like the GUI's; with ``run``
        press Run. Returns the worker generation of the run (None if none was queued).

        Raises
        ------
        InputError
            A value outside its control's range (nothing is changed then).
        """
        values = dict(values)
        road = values.pop("road", self.values["road"])
        if road not in ROAD_KINDS:
            raise InputError("road", f"Road = {road!r} refused: one of {', '.join(ROAD_KINDS)}")
        checked = validate(values, TRANSIENT_FIELDS)
        self.values.update(checked, road=road)
        handles = {**self._numbers(), "road": self.road_dd}
        with self.app.muted():
            for name, value in {**checked, "road": road}.items():
                handles[name].value = value
        self._sync_road_inputs()
        return self.request_run() if run else None

    def cancel_run(self) -> None:
        """What the Cancel button does: drop the pending run and stop a running one."""
        with self._req_lock:
            req, self._request = self._request, None
            self._cancel.set()
        self._end_progress()
        if req is not None:
            self.status.content = f"Run {req.number} cancelled."

    def _take_done(self, req: RunRequest) -> None:
        with self._req_lock:
            if self._request is req:
                self._request = None

    @property
    def pending(self) -> RunRequest | None:
        return self._request

    # ------------------------------------------------------------------ worker
    def compute(self, app: PanelHost, fast: FastResult, check: Check):
        """On the worker: run the pending request (if any); returns the newest finished run."""
        with self._req_lock:
            req = self._request
        if req is None:
            return self.run
        try:
            run = self._simulate(app, fast, check, req)
        except Superseded:
            self.superseded += 1
            if self._request is not None:
                self.status.content = f"⏳ run {req.number}: restarting at the newest settings"
            raise
        except Cancelled as exc:
            self._take_done(req)
            self.cancelled += 1
            self.status.content = f"Run {req.number} cancelled ({exc})."
            self._end_progress()
            return self.run
        except Exception as exc:  # shown in the panel; the worker and the server live on
            self._take_done(req)
            text = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
            self._fail(f"run {req.number}: {text}")
            log.info("transient run failed: %s", exc, exc_info=log.isEnabledFor(10))
            return self.run
        self._take_done(req)
        self.run = run
        self.completed += 1
        self._end_progress()
        run.recording = self._record(run)
        # presented at once on a thread of its own (the renderer would draw the other panels'
        # figures first); ``show`` presents it too if that has not happened yet
        self._present_soon(run)
        return run

    def _model(self, app: PanelHost, fast: FastResult):
        """The rotating model without road springs (cached: its linear system is reused)."""
        p = fast.params
        key = (id(fast.bundle), float(fast.speed), float(p.damping_pct), bool(p.centrifugal))
        if self._rot_cache is not None and self._rot_cache[0] == key:
            return self._rot_cache[1]
        rot = rotating_model(
            fast.bundle.basis,
            fast.speed,
            damping=app.engine.damping(p),
            centrifugal=bool(p.centrifugal),
        )
        self._rot_cache = (key, rot, fast.bundle)  # keep the bundle alive with its key
        return rot

    def _simulate(self, app, fast: FastResult, check: Check, req: RunRequest) -> TransientRun:
        b = fast.bundle
        lam = np.asarray(fast.modes.eigenvalues)
        if np.any(lam.real > 0):
            j = int(np.argmax(lam.real))
            kmh = kmh_from_omega(fast.speed, radius_m=b.rolling_radius)
            raise ValueError(
                f"refused at {kmh:.0f} km/h: the rotating model has "
                f"{int((lam.real > 0).sum())} unstable mode(s) there (the fastest, "
                f"{fast.modes.frequencies_hz[j]:.1f} Hz, n = {int(fast.modes.n[j])}, grows at "
                f"Re λ = {lam.real[j]:.3g} 1/s), so a transient would only grow without bound; "
                "lower the speed"
                + ("" if fast.params.centrifugal else " or switch Centrifugal prestress on")
            )
        if not (b.basis.load > 0):
            raise ValueError(
                "the tyre is unloaded (load 0 N): the road acts through the contact patch. "
                "Set Load (N) > 0 under Operating point and press Run again"
            )
        road = (
            req.profile if req.profile is not None else parse_road(req.road, speed_rad_s=fast.speed)
        )
        if not (math.isfinite(req.duration) and req.duration > 0):
            raise ValueError(f"duration = {req.duration!r} s must be > 0")
        if not (math.isfinite(req.dt) and req.dt > 0):
            raise ValueError(f"time step = {req.dt * 1e3!r} ms must be > 0")
        nsteps = math.ceil(req.duration / req.dt - 1e-9)
        if nsteps > MAX_STEPS:
            raise ValueError(
                f"{nsteps} time steps: at most {MAX_STEPS} per run here "
                "(raise the time step or shorten the duration; the CLI `tyremodal simulate` "
                "has no such limit)"
            )
        t0 = time.perf_counter()
        self._last_progress = 0.0
        self.progress_fraction = 0.0
        self.status.content = f"⏳ run {req.number}: preparing the rotating model"
        rot = self._model(app, fast)

        def progress(fraction: float) -> None:
            self.progress_fraction = float(fraction)
            now = time.perf_counter()
            if now - self._last_progress < 0.1 and fraction < 1.0:
                return
            self._last_progress = now
            self.progress.value = float(100 * fraction)
            el = now - t0
            eta = el * (1 - fraction) / fraction if fraction > 0 else float("nan")
            self.status.content = (
                f"⏳ run {req.number}: {100 * fraction:.0f} % "
                f"(t = {fraction * req.duration:.3g} of {req.duration:g} s), "
                f"{el:.1f} s elapsed, ~{eta:.0f} s left"
            )

        def cancel() -> bool:
            return self._cancel.is_set() or check.stale()

        try:
            res = simulate(
                rot,
                duration=req.duration,
                dt=req.dt,
                road=road,
                save_every=output_interval(req.duration, req.dt),
                progress=progress,
                cancel=cancel,
            )
        except Cancelled:
            if not self._cancel.is_set() and check.stale():
                raise Superseded() from None
            raise
        # a finished run is kept even if a newer request came meanwhile: it is valid for the
        # operating point it names (the note says so when the sliders have moved since)
        self.status.content = f"⏳ run {req.number}: done, drawing"
        centre = int(res.info.get("centre_node", res.output_nodes[0]))
        rows = np.flatnonzero(np.asarray(res.output_nodes) == centre)
        peak = _peak_dynamic(b, res.modal)
        return TransientRun(
            request=req,
            params=fast.params,
            fast=fast,
            road=road,
            result=res,
            centre_row=int(rows[0]) if rows.size else 0,
            peak_dynamic=peak,
            exaggeration=_auto_exaggeration(b.radius, peak),
            seconds=time.perf_counter() - t0,
        )

    def _fail(self, message: str) -> None:
        self.error = message
        self.status.content = f"**⚠ Error:** {message}"
        self._end_progress()

    def _end_progress(self) -> None:
        if self._request is None:
            self.progress.visible = False
            self.cancel_button.visible = False

    # ------------------------------------------------------------------ recording
    def _record(self, run: TransientRun) -> concurrent.futures.Future:
        """Log the run to rerun on a background thread: ``.rrd`` bytes (and the live viewer)."""
        if self._recorder is None:
            self._recorder = concurrent.futures.ThreadPoolExecutor(
                max_workers=1, thread_name_prefix="tyremodal-transient-rrd"
            )
        live = self.app is not None and self.app.live is not None
        future = self._recorder.submit(self._write_recording, run, live)
        future.add_done_callback(lambda f: self._recorded(run, f))
        return future

    def _recorded(self, run: TransientRun, future: concurrent.futures.Future) -> None:
        exc = future.exception()
        if exc is not None:
            log.warning("transient recording failed: %s", exc)
            self.rec_note.content = f"**⚠ Recording of run {run.number} failed:** {exc}"
            return
        size = len(future.result()) / 1e6
        self.rec_note.content = (
            f"Run {run.number} logged ({size:.1f} MB .rrd): contact, hub and patch series, modal "
            "coordinates, the centre node's displacement, the tyre mesh per frame (static shape "
            f"+ dynamic × {run.exaggeration:g}) and the contact patch."
            + (f" Live: {run.live_note}." if run.live_note else "")
        )

    def _log_into(self, run: TransientRun):
        b = run.fast.bundle

        def build(rec):
            record_transient(
                run.result,
                b.basis,
                rec=rec,
                surface=b.surface,
                static_u=b.static_u,
                road_y=b.contact.road_y,
                exaggeration=run.exaggeration,
                damping=run.fast.params.damping_pct / 100.0,
            )

        return build

    def _write_recording(self, run: TransientRun, live: bool) -> bytes:
        bp = transient_blueprint(
            radius=run.fast.bundle.radius, duration=float(run.result.time[-1] - run.result.time[0])
        )
        data = rrd_bytes(self._log_into(run), blueprint=bp, application_id=APP_TRANSIENT)
        if live:
            try:
                rec = new_recording(APP_TRANSIENT, recording_id=f"transient-run-{run.number}")
                rec.connect_grpc(self.live_url, default_blueprint=bp)
                self._log_into(run)(rec)
                rec.flush()
                rec.disconnect()
                run.live_note = "streamed to the rerun viewer"
            except Exception as exc:  # a missing viewer must not fail the run
                run.live_note = f"live stream failed: {exc}"
                log.warning("transient live stream failed: %s", exc)
        return data

    def recording_bytes(self, run: TransientRun | None = None, timeout: float = 60.0) -> bytes:
        """The ``.rrd`` of a run (default: the one on screen), waiting for its writer."""
        run = run or self.shown or self.run
        if run is None:
            raise ValueError("no transient run yet")
        if run.recording is None:
            run.recording = self._record(run)
        return run.recording.result(timeout=timeout)

    # ------------------------------------------------------------------ presentation
    def show(self, app: PanelHost, fast: FastResult, data) -> None:
        """On the renderer: present a newly finished run; note whether the settings changed."""
        if data is not None and data is not self.shown:
            self._present_newest(data)
        shown = self.shown
        if self.owns_view and shown is not None and shown.fast.bundle is not fast.bundle:
            self.release_view()  # another basis (model, load, modes): show its modes again
        self._note_settings(fast)

    def _present_soon(self, run: TransientRun) -> None:
        if self._presenter is None:
            self._presenter = concurrent.futures.ThreadPoolExecutor(
                max_workers=1, thread_name_prefix="tyremodal-transient-present"
            )
        self._presenter.submit(self._present_newest, run)

    def _present_newest(self, run: TransientRun) -> None:
        """Present ``run`` unless it is on screen already or a newer run has finished."""
        with self._present_lock:
            if run is self.shown or run is not self.run:
                return
            try:
                self._present(run)
            except Exception as exc:  # presentation only: say so, keep serving
                log.exception("transient presentation failed")
                self.status.content = f"**⚠ Error** drawing run {run.number}: {exc}"

    def clear(self, app, message: str) -> None:
        self.status.content = message

    def _note_settings(self, fast: FastResult) -> None:
        head = INTRO
        if fast.params.load_n <= 0:
            head += (
                "  \n**⚠ The tyre is unloaded:** set Load (N) > 0 under Operating point — the "
                "road acts through the contact patch."
            )
        run = self.shown
        if run is not None:
            keys = ("model", "speed_kmh", "load_n", "pressure_kpa", "damping_pct", "n_modes")
            if any(getattr(run.params, k) != getattr(fast.params, k) for k in keys):
                head += (
                    f"  \n*Run {run.number} was computed at {run.params.speed_kmh:.0f} km/h, "
                    f"{run.params.load_n:.0f} N, ζ = {run.params.damping_pct:.1f} %, "
                    f"{run.params.n_modes} modes ({run.params.model}); the operating point "
                    "has changed since — press Run to recompute.*"
                )
        self.intro.content = head

    def _present(self, run: TransientRun) -> None:
        """Plots, scrubber, summary and the 3D view of a finished run (sets ``presented``)."""
        res = run.result
        plot = TimeSeriesPlot(run)
        step_ms = run.output_dt * 1e3
        end_ms = float(res.time[-1] * 1e3)
        decimals = max(0, -math.floor(math.log10(step_ms)) + (0 if step_ms >= 1 else 1))
        s = res.summary()
        p = run.params
        fc = res.total_contact_force
        with self._draw_lock:  # scrubbing waits until the new run is set up
            self.set_playing(False)
            self._plot = plot
            self.shown = run
            self.shown_index = 0
            self._play_t = 0.0
            self._drawn_key = None
            with self.app.muted():
                self.time_slider.min = 0.0
                self.time_slider.max = max(end_ms, step_ms)
                self.time_slider.step = step_ms
                self.time_slider.precision = min(decimals, 6)
                self.time_slider.value = 0.0
                self.time_slider.disabled = False
                self.play_button.disabled = False
                self.exaggeration.value = run.exaggeration
                self.values["exaggeration"] = float(run.exaggeration)
                self.show3d.disabled = False
                self.download.disabled = False
                self.plot.visible = True
            self.status.content = (
                f"**Run {run.number}** ✓ `{res.road}` · {s['duration_s']:.3g} s, {res.steps} "
                f"steps of {res.dt * 1e3:.3g} ms, **{run.nframes} frames** "
                f"(every {step_ms:.3g} ms)  \n"
                f"{run.fast.bundle.preset.name} at {p.speed_kmh:.0f} km/h "
                f"(belt {res.belt_speed:.2f} m/s), {run.fast.bundle.basis.load:.0f} N, "
                f"ζ = {p.damping_pct:.1f} %, {s['modes']} modes · computed in "
                f"{run.seconds:.2f} s  \n"
                f"contact force mean **{s['mean_contact_force_n']:.0f} N**, "
                f"{fc.min():.0f}–{s['max_contact_force_n']:.0f} N · hub F_y RMS "
                f"{s['rms_hub_force_n']:.0f} N · peak dynamic displacement "
                f"{run.peak_dynamic * 1e3:.3g} mm"
            )
            self._show_spectrum(run)
            self.take_view()
            self.set_frame(0)
            self.presented = run

    def _show_spectrum(self, run: TransientRun) -> None:
        """The hub force's spectrum, its largest peaks named by the nearest complex mode of the
        operating point (frequency, signed order)."""
        res = run.result
        if res.time.size < 4:
            self.spectrum_note.content = "*too few samples for a spectrum*"
            return
        freq, amp = plots.hub_spectrum(res.time, res.hub_force[1])
        m = run.fast.modes
        fm = m.frequencies_hz
        fmax = min(float(freq[-1]), float(fm.max()) * 1.1)
        peaks, words = [], []
        for i in plots.spectrum_peaks(freq[freq <= fmax], amp[freq <= fmax]):
            j = int(np.argmin(np.abs(fm - freq[i])))
            label = f"#{j + 1} n = {int(m.n[j])} {m.direction[j]}"
            peaks.append((float(freq[i]), label))
            words.append(f"**{freq[i]:.0f} Hz** (nearest mode {label}, {fm[j]:.1f} Hz)")
        self.spectrum.image = plots.hub_spectrum_image(freq, amp, peaks, fmax=fmax)
        self.shown_image = self.spectrum.image  # exported with the other plots
        self.spectrum.visible = True
        df = float(freq[1] - freq[0])
        self.spectrum_note.content = (
            f"Hub force spectrum (resolution {df:.1f} Hz = 1/duration): largest peaks "
            + ", ".join(words)
            + "."
        )

    # ------------------------------------------------------------------ 3D view and playback
    def take_view(self) -> None:
        """Draw the shown run in the 3D view (the mode animation waits)."""
        app = self.app
        if self.shown is None:
            return
        with self._draw_lock:
            app.scene_owner = self
            self._owner_frames = -1  # set the scene up on the next draw
            with app.muted():
                self.show3d.value = True
            self._draw(self.shown_index, force=True)
        if self._player is None or not self._player.is_alive():
            self._player = threading.Thread(
                target=self._play_loop, name="tyremodal-transient-player", daemon=True
            )
            self._player.start()

    def release_view(self) -> None:
        """Give the 3D view back to the mode animation."""
        app = self.app
        with self._draw_lock:
            self.set_playing(False)
            if app.scene_owner is self:
                app.scene_owner = None
            for h in (self._patch, self._road_line):
                if h is not None:
                    with contextlib.suppress(Exception):
                        h.remove()
            self._patch = self._road_line = None
            with app.muted():
                self.show3d.value = False

    @property
    def owns_view(self) -> bool:
        return self.app is not None and self.app.scene_owner is self

    def set_playing(self, playing: bool) -> None:
        self._playing = bool(playing) and self.shown is not None
        if self._playing:
            run = self.shown
            self._play_t = float(run.result.time[min(self.shown_index, run.nframes - 1)])
            if self._play_t >= float(run.result.time[-1]):
                self._play_t = 0.0
            if not self.owns_view:
                self.take_view()
        self.play_button.label = "Pause" if self._playing else "Play"
        self.play_button.icon = viser.Icon.PLAYER_PAUSE if self._playing else viser.Icon.PLAYER_PLAY

    def _on_scrub(self, value) -> None:
        """The user moved the time slider: pause and show that step."""
        if self.shown is None:
            return
        if self._playing:
            self.set_playing(False)
        self.set_frame(self.shown.frame_of(float(value) * 1e-3), from_slider=True)

    def set_frame(self, index: int, *, from_slider: bool = False) -> None:
        """Show the saved step ``index``: 3D view (if owned), scrubber, readout, plot marker."""
        run = self.shown
        if run is None:
            return
        index = int(np.clip(index, 0, run.nframes - 1))
        with self._draw_lock:
            self.shown_index = index
            if not from_slider:
                with self.app.muted():
                    self.time_slider.value = float(run.result.time[index] * 1e3)
            self._draw(index)
            self._update_readout(run, index)

    def _redraw(self) -> None:
        with self._draw_lock:
            self._draw(self.shown_index, force=True)

    def _update_readout(self, run: TransientRun, index: int, *, playing: bool = False) -> None:
        res = run.result
        t = float(res.time[index])
        self.readout.content = (
            f"**t = {t * 1e3:.2f} ms** (frame {index + 1} of {run.nframes}) · contact "
            f"**{res.total_contact_force[index]:.0f} N** · hub F_y {res.hub_force[1, index]:.0f} N"
            f" · centre u_y {run.centre_uy()[index] * 1e3:+.3f} mm · patch "
            f"{res.patch_length[index] * 1e3:.0f} mm"
        )
        now = time.monotonic()
        if self._plot is not None and (not playing or now - self._plot_time > PLOT_PERIOD_PLAYING):
            self._plot_time = now
            self.plot.image = self._plot.image(t)

    def _draw(self, index: int, *, force: bool = False) -> None:
        """Send one frame of the shown run to the 3D view (only while the panel owns it)."""
        app = self.app
        run = self.shown
        if run is None or app.scene_owner is not self:
            return
        view = app.tyre_view
        b = run.fast.bundle
        scale = float(self.values["exaggeration"])
        key = (id(run), index, scale)
        if not force and key == self._drawn_key and view.frames == self._owner_frames:
            return
        if view.frames != self._owner_frames or view.surface is not b.surface:
            # (re)build the scene: after the mode animation drew, or for another surface
            static_nodes = b.surface.node_reference + b.static_u
            no_patch = ContactGeometry(
                road_y=b.contact.road_y, loaded=False, patch_points=np.zeros((0, 3))
            )
            view.set_surface(b.surface, no_patch, static_nodes)
            self._make_overlays(run)
        u_dyn = run.dynamic(index)
        u = b.static_u + scale * u_dyn
        positions = b.surface.positions(u)
        mag = np.linalg.norm(u_dyn, axis=1)[b.surface.node_of_vertex]
        vmax = max(run.peak_dynamic, 1e-15)
        bands = band_of_faces(b.surface.faces, mag, vmax, view.n_bands)
        view.show(positions, bands, b.surface.node_reference + u)
        self._draw_overlays(run, index, scale)
        self._owner_frames = view.frames
        self._drawn_key = key
        self.shown_positions = positions
        self.shown_index = index
        legend = _legend(view.colours, vmax * 1e3)
        if app.legend.content != legend:
            app.legend.content = legend

    def _make_overlays(self, run: TransientRun) -> None:
        scene = self.app.server.scene
        for h in (self._patch, self._road_line):
            if h is not None:
                with contextlib.suppress(Exception):
                    h.remove()
        self._patch = scene.add_point_cloud(
            "/transient/contact_patch",
            np.zeros((1, 3), dtype=np.float32),
            colors=(235, 40, 40),
            point_size=0.006,
            point_shape="circle",
        )
        self._road_line = scene.add_line_segments(
            "/transient/road_profile",
            np.zeros((1, 2, 3), dtype=np.float32),
            colors=(230, 140, 20),
            thickness=2.5,
            thickness_units="screen",
        )

    def _draw_overlays(self, run: TransientRun, index: int, scale: float) -> None:
        """Contact patch (candidate nodes with force > 0) and the road profile under the tyre."""
        res = run.result
        b = run.fast.bundle
        basis = b.basis
        t = float(res.time[index])
        road_y = b.contact.road_y
        surf = b.surface
        nodes = np.asarray(res.contact_nodes, dtype=int)
        on = np.asarray(res.contact_force[:, index]) > 0 if nodes.size else np.zeros(0, bool)
        if self._patch is not None:
            if on.any():
                sel = nodes[on]
                p = np.zeros((sel.size, 3))
                p[:, : basis.dim] = basis.coords[sel]
                dyn = (basis.shapes.reshape(-1, basis.dim, basis.nmodes)[sel]) @ res.modal[:, index]
                p[:, : basis.dim] += scale * dyn
                idx = np.searchsorted(surf.nodes, sel)
                idx_c = np.minimum(idx, surf.nodes.size - 1)
                ok = surf.nodes[idx_c] == sel
                p[ok] += b.static_u[idx_c[ok]]
                h = run.road.height(p[:, 0], t, res.belt_speed)
                p[:, 1] = np.maximum(p[:, 1], road_y + scale * h) + 1e-4
                if basis.dim == 2:
                    zs = np.linspace(-0.45, 0.45, 7) * surf.width
                    p = np.concatenate([p + np.array([0.0, 0.0, z]) for z in zs])
                f = np.asarray(res.contact_force[on, index])
                w = np.clip(f / max(float(f.max()), 1e-12), 0.0, 1.0)
                w = np.tile(w, p.shape[0] // w.size)
                colours = np.column_stack(
                    [235 - 60 * w, 120 * (1 - w) + 20, 120 * (1 - w) + 20]
                ).astype(np.uint8)
                self._patch.points = p.astype(np.float32)
                self._patch.colors = colours
                self._patch.visible = True
            else:
                self._patch.visible = False
        if self._road_line is not None:
            # along the front and back edges of the road slab (ViserTyreView's box: 2.2 R long,
            # max(2.2 width, R/2) deep), where a dip below the slab's top stays visible
            r = surf.radius
            x = np.linspace(-1.1 * r, 1.1 * r, 161)
            y = road_y + scale * np.asarray(run.road.height(x, t, res.belt_speed), float)
            half_depth = 0.5 * max(2.2 * surf.width, 0.5 * r) + 0.002
            segs = []
            for z in (-half_depth, half_depth):
                pts = np.column_stack([x, y, np.full_like(x, z)])
                segs.append(np.stack([pts[:-1], pts[1:]], axis=1))
            self._road_line.points = np.concatenate(segs).astype(np.float32)

    def _play_loop(self) -> None:
        """While the panel owns the 3D view: advance when playing, redraw after others drew."""
        app = self.app
        period = 1.0 / PLAYER_FPS
        last = time.monotonic()
        while app.scene_owner is self:
            if app.worker.ident is not None and not app.worker.is_alive():
                return  # the explorer stopped
            t0 = time.monotonic()
            try:
                run = self.shown
                if run is not None and self._playing:
                    self._play_t += float(self.values["rate"]) * (t0 - last)
                    end = float(run.result.time[-1])
                    if self._play_t > end:
                        self._play_t = 0.0 if end <= 0 else self._play_t % end
                    index = run.frame_of(self._play_t)
                    with self._draw_lock:
                        if self.shown is run and self._playing:
                            self.shown_index = index
                            with app.muted():
                                self.time_slider.value = float(run.result.time[index] * 1e3)
                            self._draw(index)
                            self._update_readout(run, index, playing=True)
                elif run is not None:
                    with self._draw_lock:
                        self._draw(self.shown_index)
            except Exception:  # a bad frame must not end the playback
                log.exception("transient frame failed")
            last = t0
            time.sleep(max(0.0, period - (time.monotonic() - t0)))


def _legend(colours: np.ndarray, vmax_mm: float) -> str:
    stops = ", ".join(f"rgb({r},{g},{b})" for r, g, b in colours)
    return (
        '<div style="font-size:0.75rem;padding:0 0.75rem 0.25rem 0.75rem">'
        '<div style="height:0.6rem;border-radius:3px;'
        f'background:linear-gradient(to right, {stops})"></div>'
        '<div style="display:flex;justify-content:space-between;opacity:0.8">'
        f"<span>0</span><span>transient: dynamic |Φη|, mm (true size)</span>"
        f"<span>{vmax_mm:.3g}</span></div></div>"
    )
