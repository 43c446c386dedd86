"""The recording part of the Transient tab: every run is logged to rerun
(``tyremodal.explorer.recording.record_transient``) on a background thread, an ``.rrd`` for the
download button and, when the explorer streams live (``--rerun spawn|serve``), a recording of its
own sent to the same viewer.
"""

from __future__ import annotations

import concurrent.futures
import logging

import viser

from ....recording import (
    APP_TRANSIENT,
    new_recording,
    record_transient,
    rrd_bytes,
    transient_blueprint,
)
from .run_control import TransientRun

__all__ = ["Recorder"]

log = logging.getLogger(__name__)


class Recorder:
    """The rerun part of :class:`~tyremodal.explorer.gui.panels.transient.panel.TransientPanel`."""

    def _build_recording(self, gui, app) -> None:
        """The Recording folder: the download button and a note on what is logged."""
        with gui.add_folder("Recording (rerun)"):
            self.download = gui.add_button(
                "Download transient .rrd", icon=viser.Icon.DOWNLOAD, disabled=True
            )
            self.rec_note = gui.add_markdown(
                "Every run is logged: contact, hub and patch series, modal coordinates, the "
                "centre node's displacement, the tyre mesh per frame and the contact patch."
                + (" Streamed live to the rerun viewer too." if app.live is not None else "")
            )

    def _wire_recording(self, app) -> None:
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
