"""The explorer in a real browser: headless Debian Chromium driven by playwright (sync API).

Needs ``/usr/bin/chromium`` (``apt-get install -y chromium``; never ``playwright install``). The
page must connect, show the GUI and the tyre, and a speed change made *in the page* (keyboard on
the slider) must move the mode table's n = 2 split on the server and in every open page. The
screenshot goes to ``artifacts/explorer.png`` (and to ``assets/explorer.png``, the README's
picture, with ``TYREMODAL_UPDATE_SCREENSHOT=1``).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from explorer_helpers import free_port, wait_for

CHROMIUM = Path("/usr/bin/chromium")
ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="the browser test needs Debian's chromium at /usr/bin/chromium "
    "(apt-get install -y chromium)",
)
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]


HEADLINE = re.compile(r"n = 2 split: [0-9.]+ / [0-9.]+ Hz|n = 2 pair not tracked: [^\n]*")


def split_text(fast) -> str:
    """The n = 2 headline the server computes: the split, or why the pair is not tracked."""
    from tyremodal.explorer.gui.engine import split_summary, split_text

    m = HEADLINE.search(split_text(split_summary(fast, 2)))
    return m.group(0)


def page_split(page) -> str | None:
    m = HEADLINE.search(page.inner_text("body"))
    return m.group(0).strip() if m else None


def test_explore_command_serves_the_page():
    """``tyremodal explore`` prints its URL, serves the page and stops on Ctrl-C."""
    port = free_port()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tyremodal.explorer.cli",
            "explore",
            "tyre-ring",
            "--port",
            str(port),
            "--light",
            "--modes",
            "16",
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        # as from a terminal: a shell's background job starts with SIGINT ignored, and Python
        # then installs no KeyboardInterrupt handler (Ctrl-C is what this test is about)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        url = None
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and url is None:
            line = proc.stdout.readline()
            if not line:
                break
            m = re.search(r"(http://127\.0\.0\.1:\d+)", line)
            if m and "explorer" in line:
                url = m.group(1)
        assert url == f"http://127.0.0.1:{port}"
        html = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "<html" in html.lower()
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            rc = proc.wait(20)
        except subprocess.TimeoutExpired:  # pragma: no cover - defensive
            proc.kill()
            rc = proc.wait()
    assert rc == 0


@pytest.mark.slow  # 186 s wall in the quick run at load 16-19 (2 shared cores)
def test_explorer_in_chromium():
    sync_api = pytest.importorskip("playwright.sync_api")
    from tyremodal.explorer.gui.app import ExplorerApp

    # light rendering while the page is driven (software WebGL is slow with shadows); the
    # picture at the end is taken with the default rendering
    app = ExplorerApp("tyre-ring", port=free_port(), n_modes=24, light=True)
    try:
        assert wait_for(lambda: app.result is not None, 120) and app.wait_idle(120)
        # a loaded tyre rolling at 90 km/h (also the README picture)
        app.load.value = 3000.0
        app.speed.value = 90.0
        assert app.wait_idle(120) and app.result.bundle.contact.loaded
        with sync_api.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            page = browser.new_page(viewport={"width": 1600, "height": 900})
            page.goto(app.url)
            assert wait_for(lambda: len(app.server.get_clients()) >= 1, 30), "no client"
            page.wait_for_selector("canvas", timeout=30_000)
            for label in (
                "Speed (km/h)",
                "Load (N)",
                "Pressure (kPa)",
                "Damping ζ (%)",
                "Modes",
                "Mode",
                "Amplitude (% of R)",
                "Upload preset (.toml)",
                "Centrifugal prestress",
            ):
                assert page.get_by_text(label, exact=True).count() >= 1, label
            page.get_by_role("tab", name="Modes").wait_for(timeout=10_000)
            assert page.get_by_text("complex modes").count() >= 1  # the mode table

            # the tyre mesh: sent by the server, and drawn in its colours in the canvas
            assert app.tyre_view.surface is not None and app.tyre_view.frames > 0
            assert wait_for(lambda: page_split(page) is not None, 30)
            time.sleep(1.0)
            shot = page.screenshot(clip={"x": 420, "y": 100, "width": 540, "height": 700})
            img = _png_rgb(shot).astype(float) / 255
            # the tyre is the only saturated thing in the view (white page, grey rim and road)
            hi, lo = img.max(axis=2), img.min(axis=2)
            saturation = (hi - lo) / np.maximum(hi, 1e-9)
            coloured = ((saturation > 0.45) & (hi > 0.25)).mean()
            assert coloured > 0.02, f"tyre not visible in the canvas ({coloured:.4f})"

            # move the speed slider from the page: keyboard on the focused slider thumb
            before = page_split(page)
            assert before == split_text(app.result)
            v0 = app.result.params.speed_kmh
            thumb = page.locator(f'[id="{app.speed._impl.uuid}"] [role=slider]')
            thumb.focus()
            for _ in range(3):
                thumb.press("ArrowRight")
            assert wait_for(lambda: app.result.params.speed_kmh == v0 + 3, 20)
            assert app.wait_idle(30)
            expected = split_text(app.result)
            assert expected != before
            assert wait_for(lambda: page_split(page) == expected, 20), (page_split(page), expected)

            # a second client sees the same state and can drive it too
            page2 = browser.new_page(viewport={"width": 960, "height": 640})
            page2.goto(app.url)
            assert wait_for(lambda: len(app.server.get_clients()) >= 2, 30)
            assert wait_for(lambda: page_split(page2) == expected, 30)
            thumb2 = page2.locator(f'[id="{app.speed._impl.uuid}"] [role=slider]')
            thumb2.focus()
            for _ in range(3):
                thumb2.press("ArrowLeft")
            assert wait_for(lambda: app.result.params.speed_kmh == v0, 20)
            assert app.wait_idle(30)
            expected2 = split_text(app.result)
            assert wait_for(lambda: page_split(page) == expected2, 20)
            assert wait_for(lambda: page_split(page2) == expected2, 20)
            page2.close()

            # the README picture, with the default rendering (shadows, environment map)
            page.add_style_tag(content=".mantine-Notifications-root {display: none !important}")
            app.light_box.value = False
            assert not app.light
            page.evaluate("document.activeElement && document.activeElement.blur()")
            time.sleep(2.0)
            out = ROOT / "artifacts" / "explorer.png"
            out.parent.mkdir(exist_ok=True)
            page.screenshot(path=str(out))
            if os.environ.get("TYREMODAL_UPDATE_SCREENSHOT"):  # refresh the README picture
                shutil.copyfile(out, ROOT / "assets" / "explorer.png")
            browser.close()
    finally:
        app.stop()


def _png_rgb(data: bytes) -> np.ndarray:
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))
