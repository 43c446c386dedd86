"""Recordings in rerun's own viewer, as a reviewer opens them, and the live stream's sockets.

* ``simulate --rrd`` opened in rerun's web viewer (the ``rerun`` binary of rerun-sdk, served on
  127.0.0.1) in headless Debian Chromium: the page is not blank and the 3D view shows the tyre
  upright on the road (the ring's coloured pixels are about as tall as wide, the road's grey
  reaches below them). The screenshot goes to ``artifacts/rerun-transient.png``.
* ``explore --rerun serve``'s stream (:func:`tyremodal.explorer.recording.start_live`): the viewer's
  gRPC and web ports listen on 127.0.0.1 only, nothing on 0.0.0.0.
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from explorer_helpers import free_port, wait_for

pytest.importorskip("rerun")
pytest.importorskip("trimesh")
psutil = pytest.importorskip("psutil")

CHROMIUM = Path("/usr/bin/chromium")
ROOT = Path(__file__).resolve().parent.parent
# WebGL through SwiftShader: the web viewer needs a GPU API, headless Chromium has none
BROWSER_ARGS = [
    "--headless",
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
    "--disable-background-networking",
]


def listening(pid: int) -> list[tuple[str, int]]:
    """(address, port) of every TCP socket the process ``pid`` listens on."""
    conns = psutil.Process(pid).net_connections(kind="tcp")
    return sorted((c.laddr.ip, c.laddr.port) for c in conns if c.status == psutil.CONN_LISTEN)


@pytest.fixture(scope="module")
def transient_rrd(tmp_path_factory):
    from tyremodal.explorer.cli import main

    path = tmp_path_factory.mktemp("viewer") / "transient.rrd"
    argv = ["simulate", "tyre-ring", "--speed", "30", "--load", "3000", "--modes", "30"]
    argv += ["--road", "iso8608:class=C,seed=1", "--duration", "0.1", "--rrd", str(path)]
    assert main([*argv, "--json"]) == 0
    return path


def tyre_and_road(img: np.ndarray) -> dict:
    """Where the tyre (saturated turbo colours) and the road (mid grey) are in the 3D view.

    ``img`` is the 3D view's part of the screenshot, (h, w, 3) uint8. Returns the bounding box
    of the coloured pixels and the lowest row of road-grey pixels (background is near white).
    """
    rgb = img.astype(float)
    sat = rgb.max(axis=2) - rgb.min(axis=2)
    grey = (sat < 20) & (rgb.mean(axis=2) > 60) & (rgb.mean(axis=2) < 190)
    ys, xs = np.nonzero(sat > 80)
    gy, _ = np.nonzero(grey)
    return {
        "count": ys.size,
        "height": (ys.max() - ys.min()) if ys.size else 0,
        "width": (xs.max() - xs.min()) if xs.size else 0,
        "bottom": ys.max() if ys.size else 0,
        "road_bottom": gy.max() if gy.size else 0,
    }


@pytest.mark.slow  # software WebGL: 15-60 s, depending on the machine's load
@pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian's chromium at /usr/bin/chromium")
def test_transient_recording_in_the_web_viewer(transient_rrd):
    from PIL import Image
    from playwright.sync_api import sync_playwright

    from tyremodal.explorer.recording import rerun_executable

    grpc, web = free_port(), free_port()
    cmd = [rerun_executable(), "--serve-web", "--bind", "127.0.0.1", "--port", str(grpc)]
    cmd += ["--web-viewer-port", str(web), "--hide-welcome-screen", str(transient_rrd)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out = ROOT / "artifacts" / "rerun-transient.png"
    out.parent.mkdir(exist_ok=True)
    try:
        assert wait_for(lambda: len(listening(proc.pid)) >= 2, timeout=30, step=0.1)
        assert all(ip == "127.0.0.1" for ip, _ in listening(proc.pid)), listening(proc.pid)
        url = f"http://127.0.0.1:{web}/?url=rerun%2Bhttp://127.0.0.1:{grpc}/proxy"
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=BROWSER_ARGS)
            try:
                page = browser.new_page(viewport={"width": 1200, "height": 750})
                page.goto(url)
                found = {}
                deadline = time.monotonic() + 90
                while time.monotonic() < deadline:  # until the 3D view has drawn the tyre
                    time.sleep(2.0)
                    page.screenshot(path=str(out))
                    img = np.asarray(Image.open(out).convert("RGB"))
                    h, w = img.shape[:2]
                    found = tyre_and_road(img[int(0.06 * h) : int(0.75 * h), : int(0.58 * w)])
                    if upright(found):  # (the page shows other things while it loads)
                        break
            finally:
                browser.close()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    assert img.std() > 20  # not blank
    assert found["count"] > 4000, found  # the tyre's coloured surface is drawn
    assert upright(found), found


def upright(found: dict) -> bool:
    """The ring seen from the side is about as tall as wide (lying flat, as with the viewer's
    default Z up, it is a wide, flat ellipse) and the road reaches below it (not a wall)."""
    return (
        found["count"] > 4000
        and found["height"] > 0.7 * found["width"]
        and found["road_bottom"] > found["bottom"]
    )


def test_live_serve_listens_on_loopback_only(fast_surface):
    from tyremodal.explorer.recording import LiveLogger, _viewers, start_live, stop_viewers

    grpc, web = free_port(), free_port()
    rec, message = start_live("serve", grpc_port=grpc, web_port=web)
    try:
        assert f"127.0.0.1:{web}" in message and f"127.0.0.1:{grpc}" in message
        pid = _viewers[-1].pid
        socks = listening(pid)
        assert {p for _, p in socks} >= {grpc, web}
        assert all(ip == "127.0.0.1" for ip, _ in socks), socks  # nothing on 0.0.0.0
        ss = subprocess.run(["ss", "-ltn"], capture_output=True, text=True, check=False).stdout
        for port in (grpc, web):
            assert f"0.0.0.0:{port} " not in ss and f"*:{port} " not in ss
        # the stream takes frames (the SDK connects to the viewer, it serves nothing itself)
        live = LiveLogger(rec, period=0.0)
        s = fast_surface
        live.push(0.0, s, s.reference, None, {})
        live.flush()
        rec.flush()
        me = listening(psutil.Process().pid)
        assert all(p not in (grpc, web) for _, p in me)
    finally:
        rec.disconnect()
        stop_viewers()
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE


def test_live_rejects_an_unknown_mode():
    from tyremodal.explorer.recording import start_live

    with pytest.raises(ValueError, match="'spawn' or 'serve'"):
        start_live("web")


@pytest.fixture(scope="module")
def fast_surface():
    from tyremodal.explorer.gui.scene import surface_for
    from tyremodal.solver.fe.mesh import ring_mesh
    from tyremodal.solver.presets import load_preset

    preset = load_preset("tyre-ring")
    return surface_for(preset, ring_mesh(preset))
