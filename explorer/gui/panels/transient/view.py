"""The view of the Transient tab: the run's tyre in the 3D view (static shape plus the
exaggerated dynamic displacement Φ η(t), the contact patch and the road profile) and the
playback (time scrubber, play / pause, rate, exaggeration).

While the panel shows a run in 3D it owns the scene (``app.scene_owner``) and the mode
animation waits; choosing a mode or playing the mode animation hands the view back.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time

import numpy as np
import viser

from tyremodal.solver.static.road_contact import patch_points

from ....plots import gui_images as plots
from ...scene import ContactGeometry, band_of_faces
from ...state import TRANSIENT_FIELDS, validate
from .run_control import TransientRun

__all__ = ["PLAYER_FPS", "PLOT_PERIOD_PLAYING", "Playback"]

log = logging.getLogger(__name__)

PLAYER_FPS = 30.0
PLOT_PERIOD_PLAYING = 0.25
"""While playing, the plots' time marker is redrawn at most this often (s)."""


class Playback:
    """The 3D view and playback part of
    :class:`~tyremodal.explorer.gui.panels.transient.panel.TransientPanel`."""

    def _build_playback(self, gui) -> None:
        """The Playback folder: scrubber, play button, readout, plots, 3D switch, rate, scale."""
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

    def _playback_numbers(self) -> dict:
        """The playback's numeric inputs, by :data:`~tyremodal.explorer.gui.state.TRANSIENT_FIELDS`
        name."""
        return {"rate": self.rate, "exaggeration": self.exaggeration}

    def _wire_playback(self, app) -> None:
        user, accept = self._user, self._accept
        user(self.rate, accept("rate"))
        user(
            self.time_slider,
            lambda v: self._on_scrub(validate({"time_ms": v}, TRANSIENT_FIELDS)["time_ms"]),
        )
        user(self.show3d, lambda v: self.take_view() if v else self.release_view())
        user(self.exaggeration, accept("exaggeration", lambda v: self._redraw()))
        # choosing a mode or playing the mode animation returns the 3D view to the modes
        user(app.mode_dd, lambda v: self.release_view())

        @self.play_button.on_click
        def _(event):
            self.set_playing(not self._playing)

        @app.play_button.on_click
        def _(event):
            self.release_view()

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
        legend = transient_legend(view.colours, vmax * 1e3)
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
                p = patch_points(p, road_height=road_y + scale * h, width=surf.width, dim=basis.dim)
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


def transient_legend(colours: np.ndarray, vmax_mm: float) -> str:
    """HTML colour bar of the dynamic displacement's bands (0 .. ``vmax_mm``, true size)."""
    stops = ", ".join(f"rgb({r},{g},{b})" for r, g, b in colours)
    return (
        '<div style="font-size:0.75rem;padding:0 0.75rem 0.25rem 0.75rem">'
        '<div style="height:0.6rem;border-radius:3px;'
        f'background:linear-gradient(to right, {stops})"></div>'
        '<div style="display:flex;justify-content:space-between;opacity:0.8">'
        f"<span>0</span><span>transient: dynamic |Φη|, mm (true size)</span>"
        f"<span>{vmax_mm:.3g}</span></div></div>"
    )
