"""Run control of the Transient tab: the Run and Cancel buttons, the run request, and the run on
the worker (``tyremodal.solver.transient.stepping.simulate`` at the current operating point).

A click records a :class:`RunRequest` and submits the current parameters to the worker, like a
slider does; the worker reaches the panel's ``compute`` once the sliders rest. ``simulate`` polls
``cancel``, which is True once Cancel was pressed or a newer request exists: a new Run or a slider
change stops a running transient at once, and the request, still pending, runs again at the
newest operating point; Cancel drops it.
"""

from __future__ import annotations

import concurrent.futures
import itertools
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import viser

from tyremodal.solver.rolling.rotating import rotating_model
from tyremodal.solver.rolling.speed import kmh_from_omega
from tyremodal.solver.transient.road_profiles import RoadProfile
from tyremodal.solver.transient.stepping import Cancelled, TransientResult, simulate

from ...state import Superseded

if TYPE_CHECKING:  # pragma: no cover
    from ...engine import FastResult
    from ...state import Check, Params
    from ..base import PanelHost

__all__ = [
    "MAX_FRAMES",
    "MAX_STEPS",
    "RunControl",
    "RunRequest",
    "TransientRun",
    "auto_exaggeration",
    "output_interval",
    "peak_dynamic",
]

log = logging.getLogger(__name__)

MAX_STEPS = 500_000
"""Largest number of time steps of one run (``simulate`` polls Cancel every 2 % of the run)."""

MAX_FRAMES = 10_001
"""Largest number of saved time steps (the output interval grows for longer runs)."""

DEFAULT_OUTPUT_INTERVAL = 1e-4
"""Saved-step interval (s) for short runs: ``simulate``'s 10 kHz output rate."""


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
    """The road as a ``parse_road`` spec (shown; a CSV file: ``csv:<catalogue name>``)."""
    duration: float
    dt: float
    make_road: Callable[[float], RoadProfile]
    """The road object of the request as a function of Ω (rad/s), built by the road form."""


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


def peak_dynamic(bundle, modal: np.ndarray, max_frames: int = 300) -> float:
    """Largest dynamic displacement |Φ η| of a surface node over (a sample of ``max_frames`` of)
    the saved steps ``modal`` (m)."""
    nt = modal.shape[1]
    idx = np.unique(np.linspace(0, nt - 1, min(max_frames, nt)).astype(int))
    u = np.einsum("ncm,mt->tnc", bundle.surface_shapes, modal[:, idx])
    return float(np.linalg.norm(u, axis=2).max())


def auto_exaggeration(radius: float, peak: float) -> float:
    """Scale so that the largest dynamic displacement shows as 3 % of the radius (1..1000)."""
    if peak <= 0:
        return 1.0
    s = float(np.clip(0.03 * radius / peak, 1.0, 1000.0))
    digits = 1 - math.floor(math.log10(s))
    return float(round(s, max(digits, 0) if s < 10 else digits))


def check_runnable(fast: FastResult, req: RunRequest) -> None:
    """Refuse a run the model cannot stand behind, before any work.

    Raises
    ------
    ValueError
        An unstable operating point (a transient would only grow), an unloaded tyre (the road
        acts through the contact patch), a duration or time step that is not > 0, or more than
        :data:`MAX_STEPS` steps.
    """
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


_RUN_NUMBERS = itertools.count(1)


class RunControl:
    """The run part of :class:`~tyremodal.explorer.gui.panels.transient.panel.TransientPanel`:
    requests, the worker's run, progress and errors."""

    def _build_run_control(self, gui) -> None:
        """The Run and Cancel buttons, progress bar and status (inside the current folder)."""
        self.run_button = gui.add_button("Run transient", icon=viser.Icon.PLAYER_PLAY)
        self.cancel_button = gui.add_button(
            "Cancel transient", color="red", icon=viser.Icon.X, visible=False
        )
        self.progress = gui.add_progress_bar(0.0, animated=False, visible=False)
        self.status = gui.add_markdown("*No transient run yet: choose a road and press Run.*")

    def _wire_run_control(self, app) -> None:
        @self.run_button.on_click
        def _(event):
            self.request_run()

        @self.cancel_button.on_click
        def _(event):
            self.cancel_run()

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
                make_road=self.road_maker(),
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
        check_runnable(fast, req)
        road = req.make_road(fast.speed)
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
        peak = peak_dynamic(b, res.modal)
        return TransientRun(
            request=req,
            params=fast.params,
            fast=fast,
            road=road,
            result=res,
            centre_row=int(rows[0]) if rows.size else 0,
            peak_dynamic=peak,
            exaggeration=auto_exaggeration(b.radius, peak),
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
