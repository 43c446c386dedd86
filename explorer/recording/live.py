"""Live streaming: the rerun viewer process bound to one address (:func:`start_live`,
:func:`stop_viewers`) and the explorer's batched frame logger (:class:`LiveLogger`).
"""

from __future__ import annotations

import atexit
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .blueprints import live_blueprint
from .conventions import (
    APP_LIVE,
    DESCRIPTION_PATH,
    DISPLAY_TIMELINE,
    MODAL_PATH,
    TIMELINE,
    WORLD,
    new_recording,
    solver_version,
)
from .primitives import (
    log_mesh,
    log_run_properties,
    log_series,
    log_static_scene,
    log_vertex_positions,
    log_view_coordinates,
    modal_name,
    vertex_normals,
)

viewers: list[subprocess.Popen] = []
"""The viewer processes :func:`start_live` started (stopped by :func:`stop_viewers`)."""


def _listening(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=0.2):
            return True
    except OSError:
        return False


def rerun_executable() -> str:
    """Path of the ``rerun`` binary that comes with rerun-sdk (the one ``rerun_cli`` runs).

    Started directly, not through ``python -m rerun_cli`` (a wrapper whose child would outlive
    a terminated wrapper and keep listening).
    """
    import os

    import rerun_cli

    if "RERUN_CLI_PATH" in os.environ:
        return os.environ["RERUN_CLI_PATH"]
    here = Path(rerun_cli.__file__).parent
    bundled = here / "Rerun.app" / "Contents" / "MacOS" / "Rerun"
    exe = bundled if sys.platform == "darwin" and bundled.exists() else here / "rerun"
    exe = exe.with_suffix(".exe") if sys.platform.startswith("win") else exe
    if not exe.exists():
        raise RuntimeError(f"the rerun viewer binary is missing at {exe} (reinstall rerun-sdk)")
    return str(exe)


def stop_viewers() -> None:
    """Stop the viewer processes :func:`start_live` started (also run at interpreter exit)."""
    while viewers:
        proc = viewers.pop()
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)


atexit.register(stop_viewers)


def start_live(
    mode: str,
    *,
    host: str = "127.0.0.1",
    grpc_port: int | None = None,
    web_port: int | None = None,
    blueprint: rrb.Blueprint | None = None,
    timeout: float = 20.0,
):
    """A recording streaming live: ``"spawn"`` (native viewer) or ``"serve"`` (web viewer).

    The SDK's own ``spawn``/``serve_grpc`` listen on every interface (0.0.0.0) and take no bind
    address, so the viewer process (:func:`rerun_executable`) is started here with ``--bind HOST``
    (``--serve-web`` for ``"serve"``: its gRPC proxy and web viewer both listen on ``host``
    only) and the recording connects to it. ``grpc_port`` defaults to rerun's 9876 (where the
    transient panel's recordings go too; ``"spawn"`` reuses a viewer already listening there),
    ``web_port`` to 9090. Returns (recording, message for the user); the viewer process ends
    with :func:`stop_viewers` or at exit.
    """
    if mode not in ("spawn", "serve"):
        raise ValueError(f"rerun mode {mode!r} must be 'spawn' or 'serve'")
    rec = new_recording(APP_LIVE)
    bp = blueprint or live_blueprint()
    grpc_port = 9876 if grpc_port is None else int(grpc_port)
    url = f"rerun+http://{host}:{grpc_port}/proxy"
    reuse = mode == "spawn" and _listening(host, grpc_port)
    if mode == "serve" and _listening(host, grpc_port):
        raise RuntimeError(f"port {grpc_port} on {host} is in use: cannot serve rerun there")
    if not reuse:
        cmd = [rerun_executable(), "--bind", host, "--port", str(grpc_port)]
        if mode == "serve":
            cmd += ["--serve-web", "--web-viewer-port", str(web_port or 9090)]
        else:
            cmd += ["--expect-data-soon"]
        proc = subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
        )
        viewers.append(proc)
        deadline = time.monotonic() + timeout
        while not _listening(host, grpc_port):
            if proc.poll() is not None:
                err = proc.stderr.read().decode(errors="replace").strip() if proc.stderr else ""
                last = err.splitlines()[-1] if err else f"exit status {proc.returncode}"
                hint = " (no display? try --rerun serve)" if mode == "spawn" else ""
                raise RuntimeError(f"the rerun viewer ({' '.join(cmd[1:])}) exited{hint}: {last}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"the rerun viewer did not listen on {host}:{grpc_port}")
            time.sleep(0.1)
    rec.connect_grpc(url, default_blueprint=bp)
    if mode == "spawn":
        return rec, f"rerun viewer at {url}" + (" (already running)" if reuse else "")
    web = f"http://{host}:{web_port or 9090}/?url={url.replace('+', '%2B')}"
    return rec, f"rerun web viewer: {web} (gRPC {url})"


class LiveLogger:
    """Buffers animation frames and sends them to a live recording in batches (send_columns).

    ``push`` is called by the explorer's animation loop; a batch goes out every ``period`` s.
    Every frame carries two times: physical ``time`` (as given) and ``display_time`` (s since
    the logger started). Each model (surface) gets its own entity ``tyre/model_<k>`` with its
    topology, normals, rim, road and patch logged once; switching models clears the previous
    one at that moment instead of overwriting the topology under its earlier frames.
    """

    def __init__(self, rec, *, period: float = 0.5):
        self.rec = rec
        self.period = period
        self._lock = threading.Lock()
        self._frames: list = []
        self._surface_id = None
        self._root: str | None = None
        self._paths: list[str] = []
        self._models = 0
        self._t0 = time.monotonic()
        self._last = self._t0
        self._last_times = (0.0, 0.0)
        self.frames_sent = 0

    @property
    def mesh_path(self) -> str | None:
        """Entity path of the current model's surface mesh."""
        return None if self._root is None else f"{self._root}/surface"

    def push(
        self,
        t: float,
        surface,
        positions,
        colours,
        series: dict,
        *,
        basis=None,
        contact=None,
        description: str | None = None,
    ) -> None:
        """Queue one frame at physical time ``t`` (s).

        ``series`` maps entity paths to values (one row per frame); the modal amplitudes at
        :data:`MODAL_PATH` are named from ``basis`` (η_k, frequency, n). ``contact``
        (``scene.ContactGeometry``) adds the road and the static patch of a new model.
        """
        display = time.monotonic() - self._t0
        with self._lock:
            if self._surface_id != id(surface):
                self._flush_locked()
                self._new_model_locked(surface, positions, basis, contact, description)
            self._frames.append((t, display, np.asarray(positions, np.float32), colours, series))
            if time.monotonic() - self._last >= self.period:
                self._flush_locked()

    def _new_model_locked(self, surface, positions, basis, contact, description) -> None:
        rec = self.rec
        if self._root is not None:  # the previous model disappears now, its frames stay
            rec.set_time(TIMELINE, duration=self._last_times[0])
            rec.set_time(DISPLAY_TIMELINE, duration=self._last_times[1])
            for entity in self._paths:
                rec.log(entity, rr.Clear(recursive=False))
            rec.reset_time()
        else:
            log_view_coordinates(rec)
        self._models += 1
        self._root = f"{WORLD}/model_{self._models}"
        log_mesh(
            rec, self.mesh_path, surface.faces, normals=vertex_normals(positions, surface.faces)
        )
        self._paths = [self.mesh_path]
        self._paths += log_static_scene(
            rec,
            surface,
            root=self._root,
            road_y=None if contact is None else contact.road_y,
            patch=contact.patch_points if contact is not None and contact.loaded else None,
        )
        if basis is not None:
            names = [modal_name(basis, k) for k in range(basis.nmodes)]
            rec.log(MODAL_PATH, rr.SeriesLines(names=names), static=True)
            log_run_properties(
                rec,
                f"live explorer: {basis.model}",
                {
                    "kind": "live",
                    "preset": str(basis.model),
                    "load_n": float(basis.load),
                    "pressure_pa": float(basis.pressure),
                    "n_modes": int(basis.nmodes),
                    "model_number": int(self._models),
                    "solver_version": solver_version(),
                },
            )
        rec.log(
            DESCRIPTION_PATH,
            rr.TextDocument(
                description
                or "Live animation of the explorer's selected mode. Timelines: display_time "
                "(s since the stream started) and time (physical s). Axes: x along the road, "
                "y up, z along the axle.",
                media_type="text/markdown",
            ),
            static=True,
        )
        self._surface_id = id(surface)

    def flush(self) -> None:
        with self._lock:
            self._flush_locked()

    def _flush_locked(self) -> None:
        self._last = time.monotonic()
        if not self._frames:
            return
        frames, self._frames = self._frames, []
        t = np.array([f[0] for f in frames])
        display = rr.TimeColumn(DISPLAY_TIMELINE, duration=np.array([f[1] for f in frames]))
        self._last_times = (float(t[-1]), float(frames[-1][1]))
        nv = {f[2].shape[0] for f in frames}
        if len(nv) == 1:
            colours = None
            if all(f[3] is not None for f in frames):
                colours = np.stack([f[3] for f in frames])
            log_vertex_positions(
                self.rec,
                self.mesh_path,
                t,
                np.stack([f[2] for f in frames]),
                colours,
                extra_times=[display],
            )
        for key in frames[0][4]:
            vals = [f[4].get(key) for f in frames]
            if all(v is not None and np.shape(v) == np.shape(vals[0]) for v in vals):
                log_series(self.rec, key, t, np.array(vals), extra_times=[display])
        self.frames_sent += len(frames)
