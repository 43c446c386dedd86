"""The presentation of a finished transient run: the time-series figure (total contact force,
hub force F_y, contact-centre vertical displacement, the scrubber time marked), the hub-force
spectrum with its peaks named by the nearest complex mode, and the run's summary.
"""

from __future__ import annotations

import concurrent.futures
import logging
import math
from typing import TYPE_CHECKING

import numpy as np

from ....plots import gui_images as plots
from .run_control import TransientRun

if TYPE_CHECKING:  # pragma: no cover
    from ...engine import FastResult
    from ..base import PanelHost

__all__ = ["INTRO", "Presentation", "TimeSeriesPlot"]

log = logging.getLogger(__name__)

INTRO = (
    "The rolling tyre on a road at the current operating point (speed, load, damping, modes), "
    "with the nonlinear road contact."
)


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


class Presentation:
    """The part of :class:`~tyremodal.explorer.gui.panels.transient.panel.TransientPanel` that
    presents a finished run (on the renderer, or at once on a thread of its own)."""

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
