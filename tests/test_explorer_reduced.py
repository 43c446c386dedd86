"""The explorer's reduced path for tori (issue 12): a load change on a torus is answered by the
parametric reduced model, its indicators are shown, and the exact solve replaces it on request.

The torus is a coarse seed-torus (12 × 12 elements, written to a user directory) so that the
offline stage (four sample solves) takes seconds. References are cross-method: the reduced
model's own online answer (``tyremodal.solver.eigen.reduced``) and the full loaded solve.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from explorer_helpers import free_port, wait_for
from numpy.testing import assert_allclose

from tyremodal.explorer.gui.engine import Engine
from tyremodal.explorer.gui.panels.reduced import indicator_text
from tyremodal.explorer.gui.reduced import SAMPLE_MARGIN, ReducedSource
from tyremodal.explorer.gui.state import Check, Params, RequestSlot
from tyremodal.explorer.gui.userfiles import Catalogue, UserDir
from tyremodal.solver import load_preset
from tyremodal.solver.eigen.reduced import build_reduced, reduced_basis

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
MESH = {"circumferential_elements": 12, "section_elements": 12, "wall_elements": 1}
N_MODES = 20
NAME = "dir: coarse-torus.toml"


@pytest.fixture(scope="module")
def torus_dir(tmp_path_factory) -> Path:
    """A user directory holding seed-torus with a coarse mesh (the shipped file, mesh edited)."""
    text = (ROOT / "assets" / "models" / "seed-torus.toml").read_text()
    text = text.replace('name = "seed-torus"', 'name = "coarse-torus"')
    for key, value in MESH.items():
        text, n = re.subn(rf"(?m)^{key} = \d+", f"{key} = {value}", text)
        assert n == 1, key
    d = tmp_path_factory.mktemp("tori")
    (d / "coarse-torus.toml").write_text(text)
    return d


def _fast(engine: Engine, params: Params):
    slot = RequestSlot()
    gen = slot.submit(params)
    slot.take()
    return engine.fast(params, gen, Check(slot, gen))


@pytest.fixture(scope="module")
def engine(torus_dir) -> Engine:
    # the offline stage on the calling thread (the app's default runs it in a child process)
    return Engine(
        catalogue=Catalogue(user_dir=UserDir(torus_dir)),
        reduced=ReducedSource(in_child=False),
    )


def test_a_loaded_torus_comes_from_the_reduced_model(engine):
    params = Params(model=NAME, n_modes=N_MODES, load_n=1500.0, speed_kmh=30.0)
    fast = _fast(engine, params)
    info = fast.bundle.info["reduced"]
    assert info is not None and info["trusted"], info
    # cross-method: the reduced model's own online answer at that load
    preset = engine.preset(params)
    rm = build_reduced(preset, n_modes=N_MODES + SAMPLE_MARGIN)
    assert rm.info["cache_hit"]  # the engine's offline stage, read back
    ans = reduced_basis(rm, load=1500.0, n_modes=N_MODES)
    assert_allclose(fast.bundle.basis.omega, ans.basis.elastic().omega, rtol=1e-12)
    assert_allclose(info["static_residual"], ans.static_residual, rtol=1e-9)
    assert fast.bundle.static_exact and fast.bundle.contact.loaded
    # a second load: a new online answer, no new offline stage
    before = engine.reduced.answers
    other = _fast(engine, params.replace(load_n=2500.0))
    assert engine.reduced.answers == before + 1
    assert other.bundle.info["reduced"]["trusted"]
    assert other.bundle.deflection_mm > fast.bundle.deflection_mm
    text = indicator_text(other.bundle.info["reduced"])
    assert "reduced model" in text and "static residual" in text and "✓" in text


def test_the_exact_solve_replaces_the_reduced_answer(engine):
    params = Params(model=NAME, n_modes=N_MODES, load_n=1500.0, speed_kmh=30.0)
    reduced = _fast(engine, params)
    engine.request_exact(params)
    exact = _fast(engine, params)
    assert exact.bundle is not reduced.bundle
    assert exact.bundle.info["reduced"] is None and exact.bundle.info["exact_requested"]
    assert "exact solve" in indicator_text(None, exact_requested=True)
    # cross-method: reduced vs full loaded solve, lowest elastic frequencies within 0.5 %,
    # deflection within 1 % (the accuracy targets)
    f_red = reduced.bundle.basis.frequencies_hz
    f_full = exact.bundle.basis.frequencies_hz
    assert_allclose(f_red[: N_MODES // 2], f_full[: N_MODES // 2], rtol=5e-3)
    assert_allclose(reduced.bundle.deflection_mm, exact.bundle.deflection_mm, rtol=1e-2)


def test_loads_outside_the_samples_and_unloaded_take_the_full_solve(torus_dir):
    src = ReducedSource(in_child=False)
    preset = Catalogue(user_dir=UserDir(torus_dir)).preset(NAME)
    key = ("k",)
    assert src.applies(preset, 1000.0, key)
    assert not src.applies(preset, None, key)  # unloaded
    assert not src.applies(preset, src.max_load + 1.0, key)
    assert not src.applies(load_preset("tyre-ring"), 1000.0, key)  # rings: the full solve
    src.request_exact(key)
    assert not src.applies(preset, 1000.0, key)


def test_untrusted_indicators_say_so_and_offer_the_exact_solve():
    info = {
        "sampled_loads_n": [0.0, 4500.0],
        "online_seconds": 0.5,
        "static_residual": 0.4,
        "static_residual_limit": 0.2,
        "eigen_residual_max": 0.1,
        "eigen_residual_limit": 0.5,
        "trusted": False,
        "reasons": ["static residual 4.00e-01 exceeds 0.2"],
    }
    text = indicator_text(info)
    assert "Not trusted" in text and "exceeds 0.2" in text and "Exact solve" in text


@pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian's chromium at /usr/bin/chromium")
def test_load_change_in_chromium_updates_modes_and_indicator(torus_dir):
    sync_api = pytest.importorskip("playwright.sync_api")
    from tyremodal.explorer.gui.app import ExplorerApp

    app = ExplorerApp(
        NAME,
        port=free_port(),
        n_modes=N_MODES,
        light=True,
        user_dir=torus_dir,
        speed_kmh=30.0,
        load_n=1500.0,
    )
    try:
        # the first answer needs the offline stage (a child process; cached afterwards)
        assert wait_for(lambda: app.result is not None or app.error, 600) and app.wait_idle(600)
        assert app.error is None, app.error
        assert app.result.bundle.info["reduced"] is not None
        with sync_api.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            page = browser.new_page(viewport={"width": 1600, "height": 900})
            page.goto(app.url)
            assert wait_for(lambda: len(app.server.get_clients()) >= 1, 60), "no client"
            page.get_by_role("tab", name="Modes").wait_for(timeout=60_000)
            assert wait_for(lambda: "reduced model" in page.inner_text("body"), 60)
            first = app.result
            f_before = f"{first.modes.frequencies_hz[0]:.2f}"
            # move the load slider from the page: keyboard on its thumb (+100 N per step)
            thumb = page.locator(f'[id="{app.load._impl.uuid}"] [role=slider]')
            thumb.focus()
            for _ in range(5):
                thumb.press("ArrowRight")
            # the load the page's slider reached (a result arriving mid-keypress may leave the
            # thumb a step short on a busy machine; seen once in a full run with two workers)
            assert wait_for(
                lambda: app.params.load_n > 1500.0 and app.result.params == app.params, 120
            )
            assert app.wait_idle(120)
            new = app.result
            assert new.bundle.info["reduced"] is not None and new.bundle is not first.bundle
            f_after = f"{new.modes.frequencies_hz[0]:.2f}"
            assert f_after != f_before
            # the page shows the new mode table and the new answer's indicator
            static = f"{new.bundle.info['reduced']['static_residual']:.2e}"
            assert wait_for(lambda: f_after in page.inner_text("body"), 60)
            assert wait_for(lambda: static in page.inner_text("body"), 60)
            assert page.get_by_role("button", name="Exact solve").count() >= 1
            browser.close()
    finally:
        app.stop()
