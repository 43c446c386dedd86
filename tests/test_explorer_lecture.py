"""The explorer in a lecture, driven in a real browser (headless Debian Chromium, playwright).

One server and one page serve every test here (module fixtures, in file order): picking a mode
updates every text that describes it, a scene loads its operating point and shows its words,
reset restores the start, the exports download a PNG and a CSV, and a transient run reuses the
FRF of the operating point instead of computing it again. Screenshots of each step go to
``artifacts/lecture-*.png``.
"""

from __future__ import annotations

import io
import os
import time
import zipfile
from pathlib import Path

import pytest
from explorer_helpers import running_explorer, wait_for

CHROMIUM = Path("/usr/bin/chromium")
ROOT = Path(__file__).resolve().parent.parent
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="the browser tests need Debian's chromium at /usr/bin/chromium",
)
N_MODES = 24


def shot(page, name: str) -> Path:
    out = ROOT / "artifacts" / f"lecture-{name}.png"
    out.parent.mkdir(exist_ok=True)
    page.screenshot(path=str(out))
    return out


@pytest.fixture(scope="module")
def app():
    with running_explorer(n_modes=N_MODES, timeout=120.0, old_start=False) as a:
        yield a


@pytest.fixture(scope="module")
def page(app):
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        pg = browser.new_page(viewport={"width": 1600, "height": 900}, accept_downloads=True)
        pg.goto(app.url)
        assert wait_for(lambda: len(app.server.get_clients()) >= 1, 30), "no client"
        pg.wait_for_selector("canvas", timeout=30_000)
        assert wait_for(lambda: "Animating #" in pg.inner_text("body"), 30)
        yield pg
        browser.close()


def choose(page, handle, option: str) -> None:
    """Pick ``option`` of a viser dropdown in the page (a click on it, a click on the entry)."""
    page.locator(f'[id="{handle._impl.uuid}"]').click()
    page.get_by_role("option", name=option, exact=True).click()


def marked_row(page) -> str | None:
    """The mode table's row with the ▶ marker, as the page shows it."""
    rows = [line for line in page.inner_text("body").splitlines() if "▶" in line]
    return rows[0] if rows else None


def test_starts_on_the_loaded_rolling_tyre(app):
    p = app.result.params
    assert (p.speed_kmh, p.load_n) == (90.0, 3000.0)
    assert app.result.bundle.contact.loaded


def test_selecting_a_mode_updates_every_text_at_once(app, page):
    target = 5  # #6
    label = next(k for k, i in app._mode_labels.items() if i == target)
    assert app.view.mode_index != target
    choose(page, app.mode_dd, label)
    t0 = time.perf_counter()  # the click has been delivered
    assert wait_for(lambda: "Animating #6" in page.inner_text("body"), 5), "status not updated"
    assert wait_for(lambda: (marked_row(page) or "").startswith("▶ 6"), 5), marked_row(page)
    elapsed = time.perf_counter() - t0
    print(
        f"mode picked -> status and ▶ marker in the page: {elapsed:.2f} s, load {os.getloadavg()}"
    )
    shot(page, "mode")
    assert app.view.mode_index == target
    assert elapsed < 3.0, f"the texts followed the selection after {elapsed:.1f} s"
    # the 3D view's description names the animated mode's order
    n = int(app.result.modes.n[target])
    assert f"The animated mode (n = {n})" in page.inner_text("body")
    # next / previous mode buttons (the keys N / P: tests/test_explorer_lecture_keys.py)
    page.get_by_role("button", name="Next mode").click()
    assert wait_for(lambda: "Animating #7" in page.inner_text("body"), 5)
    assert wait_for(lambda: (marked_row(page) or "").startswith("▶ 7"), 5)
    page.get_by_role("button", name="Previous mode").click()
    assert wait_for(lambda: (marked_row(page) or "").startswith("▶ 6"), 5)


def test_pause_is_described(app, page):
    page.get_by_role("button", name="Pause").click()
    assert wait_for(lambda: "(paused)" in page.inner_text("body"), 5)
    assert not app.view.playing
    page.get_by_role("button", name="Play").click()
    assert wait_for(lambda: "(paused)" not in page.inner_text("body"), 5)
    assert app.view.playing


def test_scene_loads_its_operating_point_and_text(app, page):
    from tyremodal.explorer.gui.scenes import bryan_split_hz, get_scene

    scene = get_scene("bryan")
    choose(page, app.scene_dd, scene.title)
    assert wait_for(lambda: app.result is not None and app.result.params.model == scene.model, 120)
    assert app.wait_idle(120)
    p = app.result.params
    assert (p.speed_kmh, p.load_n, p.centrifugal) == (scene.speed_kmh, 0.0, True)
    m = app.result.modes
    j = app.view.mode_index
    assert (int(m.n[j]), m.direction[j]) == (2, "forward")  # the scene's mode
    body = page.inner_text("body")
    assert wait_for(lambda: "Coriolis" in page.inner_text("body"), 10), "scene text missing"
    assert "A free ring: no foundation, no road" in page.inner_text("body")
    assert app.tyre_view._spokes is None  # the free ring is drawn without foundation spokes
    # the model's n = 2 split against Bryan's first-order value, both on screen
    from tyremodal.explorer.gui.engine import split_summary

    split = split_summary(app.result, 2)
    assert split["tracked"]
    # cross-method: Bryan (1890) thin inextensional ring, first order in Ω; the FE ring with
    # the centrifugal prestress agrees to 2 % at 30 km/h
    bryan = bryan_split_hz(2, app.result.speed)
    assert abs(split["split_hz"] - bryan) < 0.02 * bryan, (split, bryan)
    assert wait_for(lambda: f"= {bryan:.2f} Hz" in page.inner_text("body"), 10), body
    time.sleep(1.0)
    shot(page, "scene-bryan")


def test_reset_restores_the_defaults(app, page):
    app.set_view(amplitude_pct=9.0)
    page.get_by_role("button", name="Reset to defaults").click()
    assert wait_for(lambda: app.result.params == app.defaults, 120)
    assert app.wait_idle(120)
    assert app.view.amplitude_pct == 4.0 and app.current_scene is None
    m = app.result.modes
    assert app.view.mode_index == min(j for j in range(m.n.size) if m.n[j] == 2)  # the start's
    assert wait_for(lambda: "v = 90 km/h" in page.inner_text("body"), 10)
    assert "Coriolis" not in page.inner_text("body")
    assert app.load.value == 3000.0 and app.speed.value == 90.0
    shot(page, "reset")


def test_exports_download_a_png_and_a_csv(app, page):
    from PIL import Image

    assert wait_for(lambda: all(getattr(p, "shown_image", 1) is not None for p in app.panels), 60)
    with page.expect_download(timeout=60_000) as dl:
        page.get_by_role("button", name="Screenshot (PNG)").click()
    data = Path(dl.value.path()).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    img = Image.open(io.BytesIO(data))
    assert img.size[0] >= 640 and img.size[1] >= 400
    with page.expect_download(timeout=60_000) as dl:
        page.get_by_role("button", name="Export table + plots (.zip)").click()
    z = zipfile.ZipFile(io.BytesIO(Path(dl.value.path()).read_bytes()))
    names = set(z.namelist())
    assert {"modes.csv", "campbell.png", "frf.png", "dispersion.png"} <= names, names
    rows = z.read("modes.csv").decode().splitlines()
    assert len(rows) == 2 + app.result.modes.eigenvalues.size
    assert rows[1].startswith("index,frequency_hz,n,harmonic")
    assert "-0.00" not in z.read("modes.csv").decode()
    for name in ("campbell.png", "frf.png"):
        assert z.read(name)[:8] == b"\x89PNG\r\n\x1a\n"


def test_transient_run_reuses_the_frf(app, page):
    panel = next(p for p in app.panels if p.title == "Transient")
    frf_before, disp_before = app.engine.frf_count, app.engine.dispersion_count
    drawn_before = [getattr(p, "drawn", 0) for p in app.panels]
    page.get_by_role("tab", name="Transient").click()
    panel.configure_run({"road": "sine", "duration": 0.05, "dt_ms": 0.1})
    for k in (1, 2):
        done = panel.completed
        t0 = time.perf_counter()
        page.get_by_role("button", name="Run transient").click()
        assert wait_for(lambda d=done: panel.completed == d + 1, 120), panel.status.content
        click_to_result = time.perf_counter() - t0
        work = panel.run.seconds
        print(
            f"run {k}: click to result {click_to_result:.2f} s, run's own work {work:.2f} s, "
            f"load {os.getloadavg()}"
        )
        assert app.engine.frf_count == frf_before, "the FRF was computed again"
        assert app.engine.dispersion_count == disp_before
        # click-to-result time is printed, not asserted: wall-clock limits live in benchmarks/
    assert [getattr(p, "drawn", 0) for p in app.panels] == drawn_before  # no figure redrawn
    # while the transient owns the 3D view the left panel says so
    panel.take_view()
    assert wait_for(lambda: "transient playback" in page.inner_text("body"), 10)
    assert "Animating #" not in page.inner_text("body")
    shot(page, "transient")
    panel.release_view()
    assert wait_for(lambda: "Animating #" in page.inner_text("body"), 10)


def test_frf_is_interactive_and_follows_its_options(app, page):
    panel = next(p for p in app.panels if p.title == "FRF")
    page.get_by_role("tab", name="FRF").click()
    assert wait_for(lambda: page.locator(".uplot").count() >= 2, 20), "no interactive chart"
    drawn = panel.drawn
    app.set_params(frf_response_deg=0.0, frf_direction="tangential")
    assert app.wait_idle(120) and wait_for(lambda: panel.drawn > drawn, 30)
    assert "Transfer" in panel.magnitude.title and "tangential" in panel.magnitude.title
    f, mag = panel.magnitude.data
    assert f.size == mag.size > 100
    shot(page, "frf")
    app.set_params(frf_response_deg=-90.0, frf_direction="radial")
    assert app.wait_idle(120)
