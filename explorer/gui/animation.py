"""The mode animation: a thread that sends the animated tyre's vertex positions to the clients
at a paced rate (vertex updates only; the surface is sent again only for a new basis)."""

from __future__ import annotations

import logging
import threading
import time
from typing import TYPE_CHECKING

import numpy as np

from tyremodal.solver.presets import is_mounted

from .describe import colour_legend
from .scene import band_of_faces, vertex_colours

if TYPE_CHECKING:  # pragma: no cover
    from .panels.base import PanelHost

__all__ = ["AnimationLoop"]

log = logging.getLogger(__name__)


class AnimationLoop(threading.Thread):
    """Sends the animated tyre to the clients at ``fps`` (vertex updates only, paced)."""

    def __init__(self, app: PanelHost, fps: float = 30.0):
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

    def invalidate(self) -> None:
        """Rebuild the scene at the next frame (another drawer used the tyre view)."""
        self._bundle = None

    def redraw_arrows(self) -> None:
        """Draw the spin and wave arrows again at the next frame (another picture hid them)."""
        self._arrow_key = None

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
            app.side_by_side.suspend()
            return
        view = app.view.snapshot()
        if app.side_by_side.step(self, res, view, dt):  # forward and backward copies drawn
            return
        b = res.bundle
        scene = app.tyre_view
        if self._bundle is not b:
            static_nodes = b.surface.node_reference + b.static_u
            scene.set_surface(b.surface, b.contact, static_nodes, foundation=is_mounted(b.preset))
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
