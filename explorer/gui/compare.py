"""Forward and backward waves side by side in the explorer's 3D view.

With the option on, the view shows two copies of the tyre: on the left the forward member of the
selected mode's pair (the wave travelling with the rotation), on the right the backward member
(against it), each labelled in the scene with its number, frequency and signed harmonic, each
with its own rotation and wave arrows. Both run on one clock, each at its own frequency slowed by
the same factor as the single animation (the selected mode at the *Rate* slider's rate), so the
faster wave visibly runs faster. The pair is the mode of the same n travelling the other way,
nearest in frequency (:func:`partner_index`); a standing or unpaired mode is shown alone, and
the description says why.

Presentation only: the shapes and frequencies are the model's complex modes at the current
operating point.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .scene import ViserTyreView, band_of_faces
from .scenes import PAIR_CAMERA
from .state import InputError

__all__ = ["SPACING", "SideBySide", "pair_indices", "partner_index", "show_mode_frame"]

SPACING = 1.3
"""Each copy's centre sits this many tread radii left / right of the axle."""
LABEL_COLOURS = {"forward": "#d62728", "backward": "#1f77b4"}


def partner_index(modes, index: int) -> int | None:
    """The mode of the same order n as ``index`` travelling the other way, nearest in
    frequency; None for a standing mode or when the model has no such mode."""
    j = min(int(index), modes.n.size - 1)
    other = {"forward": "backward", "backward": "forward"}.get(modes.direction[j])
    cand = [k for k in range(modes.n.size) if modes.n[k] == modes.n[j]]
    cand = [k for k in cand if modes.direction[k] == other]
    if not cand:
        return None
    return int(min(cand, key=lambda k: abs(modes.frequencies_hz[k] - modes.frequencies_hz[j])))


def pair_indices(modes, index: int) -> tuple[int, int] | None:
    """(forward, backward) mode indices of the pair of the mode ``index``, or None."""
    j = min(int(index), modes.n.size - 1)
    k = partner_index(modes, j)
    if k is None:
        return None
    return (j, k) if modes.direction[j] == "forward" else (k, j)


def show_mode_frame(
    view: ViserTyreView, bundle, shape: np.ndarray, phase: float, amp: float, colour_by: str
) -> tuple[np.ndarray, np.ndarray]:
    """Draw one frame of a mode on ``view``: the static state plus ``amp`` (m) times the real
    part of the peak-normalised complex ``shape`` (ns, 3) at ``phase`` (rad), coloured by the
    instantaneous displacement magnitude or the shape's amplitude (``colour_by``).

    Returns the vertex positions (V, 3) and the colour scalar per vertex (m).
    """
    u_mode = amp * np.real(shape * np.exp(1j * phase))
    u = bundle.static_u + u_mode
    surface = bundle.surface
    positions = surface.positions(u)
    if colour_by == "amplitude":
        mag = amp * np.linalg.norm(np.abs(shape), axis=1)
    else:
        mag = np.linalg.norm(u_mode, axis=1)
    scalar = mag[surface.node_of_vertex]
    bands = band_of_faces(surface.faces, scalar, max(amp, 1e-12), view.n_bands)
    view.show(positions, bands, surface.node_reference + u)
    return positions, scalar


def _unit_shape(bundle, modes, index: int) -> np.ndarray:
    shape = bundle.mode_shape(modes, index)
    peak = float(np.linalg.norm(np.abs(shape), axis=1).max()) or 1.0
    return shape / peak


class SideBySide:
    """The side-by-side option of one app: its checkbox, the second tyre view and its labels.

    Parameters
    ----------
    app : ExplorerApp
        Provides ``server``, ``tyre_view`` (the left copy), ``view`` (animation state),
        ``light``, ``legend``, ``muted``, ``is_muted``, ``user_input`` and ``refresh_texts``.
    mounted : callable
        ``mounted(preset)``: the tyre is drawn with its rim and foundation springs.
    legend : callable
        ``legend(colours, vmax_mm, colour_by)``: the colour legend's HTML (the single view's).

    Build it inside the Animation folder (the checkbox goes there).
    """

    def __init__(
        self, app: Any, *, mounted: Callable[[Any], bool], legend: Callable[..., str]
    ) -> None:
        self.app = app
        self.mounted = mounted
        self.legend = legend
        self.enabled = False
        self.active = False  # two copies on screen now
        self.pair: tuple[int, int] | None = None  # (forward, backward) drawn
        self.time = 0.0
        self.frames = 0
        self.twin = ViserTyreView(app.server, light=app.light, root="/backward_copy")
        self._labels: list = []
        self._key: tuple | None = None
        self._bundle = None
        self._shapes: tuple | None = None
        self._camera_before: tuple | None = None
        self.checkbox = app.server.gui.add_checkbox(
            "Forward | backward side by side",
            False,
            hint="two copies of the tyre: the selected n's forward wave left, backward right",
        )

        def apply(value) -> None:
            self.set_enabled(value, camera=True)

        def cb(event) -> None:
            if not app.is_muted():
                app.user_input(self.checkbox, apply, self.checkbox.value)

        self.checkbox.on_update(cb)

    # ------------------------------------------------------------------ input
    def set_enabled(self, value, *, camera: bool = False) -> None:
        """Switch the option (a GUI value: only True or False is accepted).

        With ``camera``, every client's camera (and the start camera) moves out to
        :data:`~tyremodal.explorer.gui.scenes.PAIR_CAMERA` when the option goes on and back to the
        camera before it when it goes off (a scene or a reset sets its own camera instead).

        Raises
        ------
        InputError
            For anything but a bool.
        """
        if not isinstance(value, bool):
            raise InputError(
                "side_by_side", f"Forward | backward side by side = {value!r} refused: on or off"
            )
        if camera and value != self.enabled:
            cam = self.app.server.initial_camera
            if value:
                self._camera_before = (tuple(cam.position), tuple(cam.look_at))
                self._set_camera(PAIR_CAMERA)
            elif self._camera_before is not None:
                self._set_camera(self._camera_before)
        self.enabled = value
        if self.checkbox.value != value:
            with self.app.muted():
                self.checkbox.value = value
        self.app.refresh_texts()

    def _set_camera(self, camera) -> None:
        position, look_at = camera
        cam = self.app.server.initial_camera
        cam.position, cam.look_at = position, look_at
        for client in self.app.server.get_clients().values():
            client.camera.position, client.camera.look_at = position, look_at

    # ------------------------------------------------------------------ the words
    def describe(self, fast) -> str:
        """The 3D view's description of the two copies ("" with the option off)."""
        if not self.enabled:
            return ""
        m = fast.modes
        pair = pair_indices(m, self.app.view.mode_index)
        if pair is None:
            j = min(self.app.view.mode_index, m.n.size - 1)
            return (
                f"**Side by side:** mode #{j + 1} ({m.direction[j]}, n = {int(m.n[j])}) has no "
                "partner travelling the other way, so it is shown alone."
            )
        f, b = pair
        return (
            f"**Side by side:** left the forward wave #{f + 1} "
            f"({m.frequencies_hz[f]:.2f} Hz, travels with the rotation), right the backward "
            f"wave #{b + 1} ({m.frequencies_hz[b]:.2f} Hz, against it), both n = {int(m.n[f])}; "
            "one clock, each at its own frequency slowed by the same factor."
        )

    # ------------------------------------------------------------------ the animation
    def suspend(self) -> None:
        """Back to the single view (a panel takes the 3D view, or the option is off)."""
        if not self.active:
            return
        self.active = False
        self.pair = None
        self._key = None
        self._bundle = None
        self.app.tyre_view.set_offset(0.0)
        self.twin.clear()
        for h in self._labels:
            h.remove()
        self._labels = []

    def step(self, loop, res, view, dt: float) -> bool:
        """One animation frame; False when the single view should draw instead (the option
        off, or no pair), after handing the view back to it (``loop.invalidate()``)."""
        pair = pair_indices(res.modes, view.mode_index) if self.enabled else None
        if pair is None:
            if self.active:
                self.suspend()
                loop.invalidate()
            return False
        app = self.app
        b = res.bundle
        left, right = app.tyre_view, self.twin
        if self.twin.light != app.light:
            self.twin.set_light(app.light)
        if not self.active or self._bundle is not b:
            static_nodes = b.surface.node_reference + b.static_u
            for tv in (left, right):
                tv.set_surface(
                    b.surface, b.contact, static_nodes, foundation=self.mounted(b.preset)
                )
            dx = SPACING * b.radius
            left.set_offset(-dx)
            right.set_offset(dx)
            loop.invalidate()  # the single view rebuilds its scene when it draws again
            self._bundle = b
            self._key = None
            self.active = True
        key = (id(res), pair, view.colour_by, view.amplitude_pct)
        changed = key != self._key
        m = res.modes
        if changed:
            self._shapes = tuple(_unit_shape(b, m, k) for k in pair)
            for tv, k in zip((left, right), pair, strict=True):
                wave = int(np.sign(m.harmonic[k]))
                tv.set_arrows(b.radius, b.surface.width, spin=res.speed, wave=wave)
            self._relabel(res, pair)
            vmax_mm = view.amplitude_pct / 100.0 * b.radius * 1e3
            app.legend.content = self.legend(left.colours, vmax_mm, view.colour_by)
            self._key = key
            self.pair = pair
        if view.playing:
            self.time += dt
        elif not changed:
            return True
        j = min(view.mode_index, m.n.size - 1)
        f_ref = float(m.frequencies_hz[j]) or 1.0
        amp = view.amplitude_pct / 100.0 * b.radius
        for tv, k, shape in zip((left, right), pair, self._shapes, strict=True):
            ratio = float(m.frequencies_hz[k]) / f_ref
            phase = (2 * np.pi * view.rate_hz * self.time * ratio) % (2 * np.pi)
            phase = phase if np.isfinite(phase) else 0.0
            show_mode_frame(tv, b, shape, phase, amp, view.colour_by)
        self.frames += 1
        return True

    def _relabel(self, res, pair: tuple[int, int]) -> None:
        scene = self.app.server.scene
        for h in self._labels:
            h.remove()
        self._labels = []
        m, r = res.modes, res.bundle.radius
        for side, k, x in (("forward", pair[0], -1.0), ("backward", pair[1], 1.0)):
            h = int(m.harmonic[k])
            text = (
                f"{side} wave · #{k + 1} · {m.frequencies_hz[k]:.2f} Hz · n = "
                + f"{h:+d}".replace("-", "−")
            )
            self._labels.append(
                scene.add_label(
                    f"/side_by_side/{side}",
                    text,
                    position=(x * SPACING * r, 1.38 * r, 0.0),
                    anchor="bottom-center",
                    font_screen_scale=1.15,
                )
            )
