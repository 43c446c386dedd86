"""The three lecture pieces of #14 that were left: keyboard shortcuts, the interactive Campbell
diagram and the forward and backward waves side by side.

The data pieces are checked in-process (synthetic results built in the test); the rest in a real
browser (headless Debian Chromium, playwright), one server and one page for the module, in file
order: the keys play / pause and step the mode (the table's ▶ marker follows), the Campbell chart
the page holds carries one labelled series per branch and hovering names the nearest branch, and
the waves scene shows two tyres. Screenshots go to ``artifacts/lecture-*.png``.
"""

from __future__ import annotations

import io
import os
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from explorer_helpers import running_explorer, wait_for

CHROMIUM = Path("/usr/bin/chromium")
ROOT = Path(__file__).resolve().parent.parent
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
N_MODES = 24
browser_only = pytest.mark.skipif(
    not CHROMIUM.exists(), reason="the browser tests need Debian's chromium at /usr/bin/chromium"
)


# ---------------------------------------------------------------------------------------------
# in-process: the pieces' data


def _campbell_result():
    """Three branches over Ω = 0..100 rad/s: an n = 2 pair splitting linearly and an n = 0
    standing mode (frequencies analytic in the test)."""
    speeds = np.linspace(0.0, 100.0, 11)
    f = np.column_stack([50 + 0.1 * speeds, 50 - 0.1 * speeds, 80 + 0 * speeds])
    return SimpleNamespace(
        speeds=speeds,
        frequencies_hz=f,
        n=np.array([2, 2, 0]),
        direction=("forward", "backward", "standing"),
    )


def test_campbell_series_label_every_branch_and_mark_the_selection():
    from tyremodal.explorer.gui.panels.campbell_plot import branch_label, campbell_series
    from tyremodal.solver.rolling.speed import kmh_from_omega

    res = _campbell_result()
    radius = 0.3
    v_now = kmh_from_omega(45.0, radius_m=radius)  # between two grid speeds
    cs = campbell_series(
        res,
        speed_kmh=v_now,
        radius=radius,
        selected_hz=50 - 0.1 * 45.0,  # the backward branch at the current speed (analytic)
        selected_label=branch_label(2, "backward"),
        fmax_hz=120.0,
    )
    assert len(cs.data) == len(cs.series) == cs.first_branch + 3
    assert len({a.size for a in cs.data}) == 1 and cs.data[0].size == 11 + 2
    assert np.all(np.diff(cs.data[0]) >= 0)  # uPlot's x is sorted
    labels = [s["label"] for s in cs.series[cs.first_branch :]]
    assert labels == ["n = +2 forward, f (Hz)", "n = −2 backward, f (Hz)", "n = 0 standing, f (Hz)"]
    assert cs.selected_branch == 1
    assert "n = −2 backward" in cs.series[1]["label"]
    grid = np.isin(np.arange(cs.data[0].size), np.flatnonzero(cs.data[0] == v_now), invert=True)
    # golden (the inputs): every branch's values on the grid are the result's, unchanged
    for b in range(3):
        np.testing.assert_array_equal(cs.data[cs.first_branch + b][grid], res.frequencies_hz[:, b])
    line = cs.data[2]
    assert np.count_nonzero(np.isfinite(line)) == 2 and np.nanmax(line) == 120.0  # 0 .. fmax
    dot = cs.data[3]
    assert np.nanmax(dot) == pytest.approx(45.5, abs=1e-12)  # analytic: 50 − 0.1 × 45
    assert cs.top_hz == 120.0
    assert cs.top_kmh == pytest.approx(kmh_from_omega(100.0, radius_m=radius), rel=1e-12)
    auto = campbell_series(
        res, speed_kmh=v_now, radius=radius, selected_hz=45.5, selected_label="x", fmax_hz=None
    )
    # analytic: the automatic top is 1.02 × min(highest branch 80, 1.25 × the rest top 80)
    assert auto.top_hz == pytest.approx(1.02 * 80.0, rel=1e-12)


def test_pair_indices_pick_the_partner_nearest_in_frequency():
    from tyremodal.explorer.gui.compare import pair_indices, partner_index

    modes = SimpleNamespace(
        n=np.array([2, 2, 2, 0, 3]),
        direction=("backward", "forward", "forward", "standing", "forward"),
        frequencies_hz=np.array([40.0, 60.0, 90.0, 70.0, 80.0]),
    )
    assert pair_indices(modes, 0) == (1, 0)  # nearest forward n = 2 of 40 Hz: 60 Hz
    assert pair_indices(modes, 2) == (2, 0)
    assert partner_index(modes, 1) == 0
    assert pair_indices(modes, 3) is None  # standing
    assert pair_indices(modes, 4) is None  # no backward n = 3


def test_shortcut_legend_names_every_key():
    from tyremodal.explorer.gui.keys import SHORTCUTS, Shortcuts, legend_markdown

    text = legend_markdown()
    for s in SHORTCUTS:
        assert f"**{s.shown}**" in text and callable(getattr(Shortcuts, s.action))
    assert not {s.key for s in SHORTCUTS} & {"W", "A", "S", "D", "Q", "E", "arrowleft"}


# ---------------------------------------------------------------------------------------------
# in the browser


def shot(page, name: str) -> Path:
    out = ROOT / "artifacts" / f"lecture-{name}.png"
    out.parent.mkdir(exist_ok=True)
    page.screenshot(path=str(out), timeout=120_000)
    return out


def marked_row(page) -> str | None:
    """The mode table's row with the ▶ marker, as the page shows it."""
    rows = [line for line in page.inner_text("body").splitlines() if "▶" in line]
    return rows[0] if rows else None


@pytest.fixture(scope="module")
def app():
    with running_explorer(n_modes=N_MODES, timeout=180.0, old_start=False) as a:
        yield a


@pytest.fixture(scope="module")
def page(app):
    if not CHROMIUM.exists():
        pytest.skip("the browser tests need Debian's chromium at /usr/bin/chromium")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        pg = browser.new_page(viewport={"width": 1600, "height": 900})
        pg.goto(app.url)
        assert wait_for(lambda: len(app.server.get_clients()) >= 1, 30), "no client"
        pg.wait_for_selector("canvas[data-engine]", timeout=60_000)
        assert wait_for(lambda: "Animating #" in pg.inner_text("body"), 60)
        yield pg
        browser.close()


def focus_3d_view(page) -> None:
    """Click the 3D view (no drag): keys then go to the page, not to a form field."""
    box = page.locator("canvas[data-engine]").bounding_box()
    page.mouse.click(box["x"] + 0.5 * box["width"], box["y"] + 0.9 * box["height"])


@browser_only
def test_keys_play_pause_and_step_the_mode(app, page):
    assert "**Space** play / pause" in app.shortcuts.note.content
    assert "Keys (click the 3D view first)" in page.inner_text("body")  # the legend is shown
    focus_3d_view(page)
    assert app.view.playing
    t0 = time.perf_counter()
    page.keyboard.press("Space")
    assert wait_for(lambda: not app.view.playing, 5), "Space did not pause"
    assert wait_for(lambda: "(paused)" in page.inner_text("body"), 5)
    print(f"Space -> paused in the page: {time.perf_counter() - t0:.2f} s, load {os.getloadavg()}")
    page.keyboard.press("Space")
    assert wait_for(lambda: app.view.playing, 5)
    assert wait_for(lambda: "(paused)" not in page.inner_text("body"), 5)
    j = app.view.mode_index
    page.keyboard.press("n")
    assert wait_for(lambda: app.view.mode_index == j + 1, 5), "N did not step the mode"
    assert wait_for(lambda: (marked_row(page) or "").startswith(f"▶ {j + 2}"), 5), marked_row(page)
    assert wait_for(lambda: f"Animating #{j + 2}" in page.inner_text("body"), 5)
    page.keyboard.press("p")
    assert wait_for(lambda: (marked_row(page) or "").startswith(f"▶ {j + 1}"), 5), marked_row(page)
    assert app.view.mode_index == j
    # B: the partner travelling the other way, as the button does
    m = app.result.modes
    page.keyboard.press("b")
    assert wait_for(lambda: m.direction[app.view.mode_index] != m.direction[j], 5)
    assert int(m.n[app.view.mode_index]) == int(m.n[j])
    page.keyboard.press("b")
    assert wait_for(lambda: app.view.mode_index == j, 5)


@browser_only
def test_space_on_a_focused_button_toggles_once(app, page):
    """After a click on Pause the button keeps the focus: Space must not press it as well."""
    count = app.shortcuts.triggered["play_pause"]
    page.get_by_role("button", name="Pause").click()
    assert wait_for(lambda: not app.view.playing, 5)
    page.keyboard.press("Space")
    assert wait_for(lambda: app.shortcuts.triggered["play_pause"] == count + 1, 5)
    time.sleep(0.5)  # a second toggle (the button's own click) would arrive by now
    assert app.view.playing


@browser_only
def test_key_r_resets_the_camera(app, page):
    client = next(iter(app.server.get_clients().values()))
    home = np.array(app.server.initial_camera.position)
    client.camera.position = tuple(home + np.array([0.4, 0.3, 0.2]))
    assert wait_for(lambda: np.linalg.norm(np.array(client.camera.position) - home) > 0.3, 10)
    focus_3d_view(page)
    page.keyboard.press("r")
    assert wait_for(lambda: np.allclose(client.camera.position, home, atol=1e-3), 10), (
        client.camera.position,
        home,
    )


def _chart(page, uuid: str) -> dict:
    return page.evaluate(
        """(u) => {
            const tp = (window.__viserTestpoints || {}).uplots || {};
            if (!tp[u]) return null;
            const c = tp[u].chart;
            return {labels: c.series.map(s => s.label), n: c.data.length,
                    len: c.data[0].length, xmax: c.scales.x.max, ymax: c.scales.y.max};
        }""",
        uuid,
    )


def _hover(page, uuid: str, x: float, y: float) -> list[str]:
    """Move the mouse to the chart's point (x km/h, y Hz); the legend rows the page shows."""
    pos = page.evaluate(
        """([u, x, y]) => {
            const c = window.__viserTestpoints.uplots[u].chart;
            const r = c.over.getBoundingClientRect();
            return [r.left + c.valToPos(x, 'x'), r.top + c.valToPos(y, 'y')];
        }""",
        [uuid, x, y],
    )
    page.mouse.move(pos[0] - 3, pos[1] - 3)
    page.mouse.move(pos[0], pos[1] + 1)
    time.sleep(0.5)
    return page.evaluate(
        """(u) => {
            const c = window.__viserTestpoints.uplots[u].chart;
            return [...c.root.querySelectorAll('.u-legend tr.u-series')]
                .filter(e => getComputedStyle(e).display != 'none').map(e => e.innerText);
        }""",
        uuid,
    )


@browser_only
def test_campbell_hover_names_the_nearest_branch(app, page):
    panel = next(p for p in app.panels if p.title == "Campbell")
    page.get_by_role("tab", name="Campbell").click()
    assert wait_for(lambda: panel.chart.shown is not None, 120), "no Campbell chart"
    cs = panel.chart.shown
    uuid = panel.chart.plot._impl.uuid
    assert wait_for(lambda: (_chart(page, uuid) or {}).get("n") == len(cs.series), 30)
    got = _chart(page, uuid)
    # what the page holds is what the server sent: one labelled series per branch
    assert got["labels"] == [s["label"] for s in cs.series]
    assert got["len"] == cs.data[0].size
    res = panel._shown[0]
    nb = res.frequencies_hz.shape[1]
    assert len(got["labels"]) == cs.first_branch + nb
    for b in range(nb):
        lab = got["labels"][cs.first_branch + b]
        n = int(res.n[b])
        assert lab.startswith("n = ") and f"{n} {res.direction[b]}" in lab, lab
    assert got["xmax"] == pytest.approx(app.result.params.max_speed_kmh, rel=1e-6)
    assert got["ymax"] == pytest.approx(cs.top_hz, rel=1e-6)
    m = app.result.modes
    j = min(app.view.mode_index, m.n.size - 1)
    sign = "+" if m.direction[j] == "forward" else "−"
    assert f"n = {sign}{int(m.n[j])}" in cs.series[1]["label"]
    # point at the branch standing farthest from its neighbours at a grid speed below the
    # current one (not the animated mode's): the readout names it, and only it, with its f
    x, i = cs.data[0], 6
    assert x[i] < app.result.params.speed_kmh
    col = np.array([cs.data[cs.first_branch + k][i] for k in range(nb)])

    def gap(k):
        return np.nanmin(np.abs(np.delete(col, k) - col[k]))

    cand = [k for k in range(nb) if k != cs.selected_branch and 0 < col[k] < 0.9 * cs.top_hz]
    b = max(cand, key=gap)
    f_b = float(col[b])
    shown = _hover(page, uuid, float(x[i]), f_b)
    print(f"hover at {x[i]:.1f} km/h, {f_b:.2f} Hz (gap {gap(b):.1f} Hz) -> {shown}")
    assert shown[0].startswith("v (km/h)"), shown
    assert len(shown) == 2, shown  # the speed and the nearest branch only
    label = cs.series[cs.first_branch + b]["label"]
    assert shown[1].startswith(label), (shown, label)
    value = f"{f_b:.3f}".rstrip("0").rstrip(".")
    assert value in shown[1].replace(",", ""), (shown, value)
    # at the animated mode's branch the readout names that branch
    shown = _hover(page, uuid, float(x[i]), float(cs.data[1][i]))
    assert len(shown) == 2 and shown[1].startswith("animated mode's branch"), shown
    shot(page, "campbell-hover")


@browser_only
def test_campbell_follows_the_frequency_range(app, page):
    panel = next(p for p in app.panels if p.title == "Campbell")
    uuid = panel.chart.plot._impl.uuid
    app.set_params(campbell_fmax_hz=200.0)
    assert app.wait_idle(120)
    assert wait_for(lambda: (_chart(page, uuid) or {}).get("ymax") == 200.0, 30), _chart(page, uuid)
    app.set_params(campbell_fmax_hz=0.0)
    assert app.wait_idle(120)


def _saturated_columns(png: bytes) -> np.ndarray:
    """Per pixel column of a screenshot: how many strongly coloured pixels (the tyre's
    displacement colours; the road, rim and background are grey or white)."""
    from PIL import Image

    hsv = np.asarray(Image.open(io.BytesIO(png)).convert("RGB").convert("HSV"), dtype=float)
    return ((hsv[..., 1] > 120) & (hsv[..., 2] > 60)).sum(axis=0)


@browser_only
def test_waves_scene_shows_forward_and_backward_side_by_side(app, page):
    from tyremodal.explorer.gui.compare import SPACING

    canvas = page.locator("canvas[data-engine]")
    page.get_by_role("tab", name="Modes").click()
    before = _saturated_columns(canvas.screenshot(timeout=120_000))
    app.load_scene("waves")
    assert app.wait_idle(120)
    sbs = app.side_by_side
    assert wait_for(lambda: sbs.active and sbs.frames > 3, 30), (sbs.active, sbs.frames)
    m = app.result.modes
    f, b = sbs.pair
    assert (m.direction[f], m.direction[b]) == ("forward", "backward")
    assert int(m.n[f]) == int(m.n[b]) == 2
    assert app.view.mode_index in (f, b)
    r = app.result.bundle.radius
    assert app.tyre_view.offset == pytest.approx(-SPACING * r) and sbs.twin.offset == pytest.approx(
        SPACING * r
    )
    assert sbs.twin.surface is app.tyre_view.surface is not None  # two copies of one mesh
    texts = [h.text for h in sbs._labels]
    assert texts[0].startswith("forward wave") and texts[1].startswith("backward wave"), texts
    assert wait_for(lambda: "left the forward wave" in page.inner_text("body"), 10)
    assert f"right the backward wave #{b + 1}" in page.inner_text("body")
    box = page.locator(f'[id="{sbs.checkbox._impl.uuid}"]')
    assert box.is_checked()
    # both copies keep moving
    frames = app.tyre_view.frames, sbs.twin.frames
    assert wait_for(
        lambda: sbs.twin.frames > frames[1] + 5 and app.tyre_view.frames > frames[0], 10
    )
    time.sleep(1.0)
    after = _saturated_columns(canvas.screenshot(timeout=120_000))
    w = after.size
    centre = slice(int(0.47 * w), int(0.53 * w))
    print(
        f"coloured pixels at the centre: one tyre {before[centre].sum()}, two {after[centre].sum()}"
    )
    assert before[centre].sum() > 50  # one tyre: its tread crosses the axle's column
    assert after[centre].sum() < 0.1 * before[centre].sum()  # two tyres: a gap between them
    left, right = after[: w // 2].sum(), after[w // 2 :].sum()
    assert left > 1000 and right > 1000 and 0.5 < left / right < 2.0, (left, right)
    shot(page, "side-by-side")
    # off again (the checkbox, as a lecturer clicks it): one tyre, back in the middle
    box.click()
    assert wait_for(lambda: not sbs.active and app.tyre_view.offset == 0.0, 10)
    assert sbs.twin.surface is None
    assert wait_for(lambda: "left the forward wave" not in page.inner_text("body"), 10)
    # a value that is not on or off is refused like any GUI value: nothing changes
    refused = app.refused
    assert not app.user_input(sbs.checkbox, sbs.set_enabled, "on")
    assert app.refused == refused + 1 and not sbs.enabled
    assert "side by side = 'on' refused" in app.model_note.content
