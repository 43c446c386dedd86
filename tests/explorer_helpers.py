"""Helpers shared by the explorer tests: the CLI in a subprocess, a free loopback port, polling
with a deadline, a running explorer app and a minimal websocket client."""

from __future__ import annotations

import contextlib
import socket
import subprocess
import sys
import time
from collections.abc import Iterator


def run_cli(
    *args: str, env: dict | None = None, cwd=None, timeout: float = 300.0
) -> subprocess.CompletedProcess:
    """``python -m tyremodal.explorer.cli *args`` in a subprocess, stdout and stderr captured as
    text."""
    return subprocess.run(
        [sys.executable, "-m", "tyremodal.explorer.cli", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def running_explorer(*, n_modes: int, timeout: float = 120.0, old_start: bool = True) -> Iterator:
    """A running ``ExplorerApp`` on tyre-ring, its first result in and the worker idle
    (asserted); the app is stopped on exit.

    ``old_start``: unloaded at 60 km/h, which most explorer tests build on; else the explorer's
    own start (90 km/h, 3000 N), as a user meets it.
    """
    from tyremodal.explorer.gui.app import ExplorerApp

    start = {"speed_kmh": 60.0, "load_n": 0.0} if old_start else {}
    a = ExplorerApp("tyre-ring", port=free_port(), n_modes=n_modes, light=True, **start)
    try:
        assert wait_for(lambda: a.result is not None or a.error, timeout), "no first result"
        assert a.error is None, a.error
        assert a.wait_idle(timeout)
        yield a
    finally:
        a.stop()


def settle(app, timeout: float = 60.0) -> None:
    """Until the explorer's worker is idle (fails the test after ``timeout`` seconds)."""
    assert app.wait_idle(timeout)


def wait_for(pred, timeout: float = 30.0, step: float = 0.005) -> bool:
    """Poll ``pred()`` until it is true or ``timeout`` seconds pass; returns the outcome."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(step)
    return False


class WsClient:
    """A minimal viser websocket client: what a browser page sends and what it then shows.

    ``values[uuid]`` is the value the page's control shows: the last value it sent itself, or
    the last one the server sent it (creation messages and ``GuiUpdateMessage``), like the
    viser web client. ``send`` writes a control's value exactly as a page does (any value,
    NaN included: the server must not trust it).
    """

    def __init__(self, url: str, *, latency: float = 0.0) -> None:
        import queue
        import threading

        import viser
        from websockets.sync.client import connect

        self.ws = connect(
            url.replace("http://", "ws://"),
            subprotocols=[f"viser-v{viser.__version__}"],
            max_size=None,
        )
        self.values: dict = {}
        self.received = 0
        self.latency = float(latency)  # s before a received frame reaches the page (a slow link)
        self._lock = threading.Lock()
        self._frames: queue.Queue = queue.Queue()
        self._thread = threading.Thread(target=self._recv_loop, daemon=True)
        self._thread.start()
        self._applier = threading.Thread(target=self._apply_loop, daemon=True)
        self._applier.start()
        # viser counts a connection as a client from its first camera message, as a page sends
        from viser._messages import ViewerCameraMessage

        self._send(
            ViewerCameraMessage(
                wxyz=(1.0, 0.0, 0.0, 0.0),
                position=(0.5, 0.3, 0.8),
                fov=1.0,
                near=0.01,
                far=100.0,
                image_height=600,
                image_width=800,
                look_at=(0.0, 0.0, 0.0),
                up_direction=(0.0, 1.0, 0.0),
            )
        )

    def _send(self, msg) -> None:
        import msgspec

        self.ws.send(msgspec.msgpack.encode(msg.as_serializable_dict()))

    def _recv_loop(self) -> None:
        from websockets.exceptions import ConnectionClosed

        while True:
            try:
                data = self.ws.recv()
            except (ConnectionClosed, OSError):
                self._frames.put(None)
                return
            self._frames.put((time.monotonic() + self.latency, data))

    def _apply_loop(self) -> None:
        import msgspec
        import zstandard

        dz = zstandard.ZstdDecompressor()
        while True:
            item = self._frames.get()
            if item is None:
                return
            due, data = item
            time.sleep(max(0.0, due - time.monotonic()))
            n = int.from_bytes(data[:8], "little")
            nc = int.from_bytes(data[8:16], "little")
            inner = msgspec.msgpack.decode(dz.decompress(data[16 : 16 + nc], max_output_size=n))
            with self._lock:
                for m in inner["messages"]:
                    t = m.get("type", "")
                    if t == "GuiUpdateMessage" and "value" in m["updates"]:
                        self.values[m["uuid"]] = m["updates"]["value"]
                    elif t.startswith("Gui") and "value" in m and "uuid" in m:
                        self.values[m["uuid"]] = m["value"]
                self.received += 1

    def shows(self, handle):
        with self._lock:
            return self.values.get(handle._impl.uuid)

    def send(self, handle, value) -> None:
        """Set a control to ``value`` as the page does (it shows what it sent)."""
        from viser._messages import GuiUpdateMessage

        uuid = handle._impl.uuid
        with self._lock:
            self.values[uuid] = value
        self._send(GuiUpdateMessage(uuid, {"value": value}))

    def upload(self, handle, name: str, content: bytes, *, declared: int | None = None) -> None:
        """Upload a file through an upload button as a page does (``declared``: the size the
        page claims, default the true one)."""
        import uuid as uuid_

        from viser._messages import FileTransferPart, FileTransferStartUpload

        part = 500_000
        parts = [content[i : i + part] for i in range(0, len(content), part)]
        transfer = str(uuid_.uuid4())
        src = handle._impl.uuid
        self._send(
            FileTransferStartUpload(
                source_component_uuid=src,
                transfer_uuid=transfer,
                filename=name,
                mime_type="text/plain",
                part_count=len(parts),
                size_bytes=len(content) if declared is None else int(declared),
            )
        )
        for i, c in enumerate(parts):
            self._send(FileTransferPart(src, transfer, i, c))

    def close(self) -> None:
        self.ws.close()
