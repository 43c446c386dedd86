"""The explorer's Downloads tab in a real browser (headless Debian Chromium, playwright): each
button sends a file built on the server from the operating point shown, read back here.

Mode shapes as a zip of VTUs (one per complex mode, meshio reads them), complex modes as UFF 55
(the page's eigenvalues), the contact point's radial FRF as UFF 58 (the engine's FRF).
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest
from explorer_helpers import running_explorer, wait_for
from numpy.testing import assert_allclose

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(), reason="the browser tests need Debian's chromium at /usr/bin/chromium"
)
UFF_RTOL = 1e-5  # golden: UFF 55 records λ to 6 significant digits (measured 3.8e-6)


@pytest.fixture(scope="module")
def app():
    with running_explorer(n_modes=24, timeout=120.0, old_start=False) as a:
        yield a


def _download(page, label: str) -> bytes:
    with page.expect_download(timeout=120_000) as dl:
        page.get_by_role("button", name=label).click()
    return Path(dl.value.path()).read_bytes()


def test_downloads_tab_sends_vtu_uff55_uff58(app, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api")
    import meshio
    import pyuff

    from tyremodal.explorer.gui.panels.downloads import DownloadsPanel

    panel = next(p for p in app.panels if isinstance(p, DownloadsPanel))
    assert wait_for(lambda: panel._fast is not None, 60)
    fast = app.result
    lam = fast.modes.eigenvalues
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1600, "height": 900}, accept_downloads=True)
        page.goto(app.url)
        assert wait_for(lambda: len(app.server.get_clients()) >= 1, 30), "no client"
        page.get_by_role("tab", name="Downloads").click()
        z = zipfile.ZipFile(io.BytesIO(_download(page, "Mode shapes (VTU, zip)")))
        names = sorted(z.namelist())
        assert len(names) == lam.size and names[0] == "mode_001.vtu"
        z.extract(names[0], tmp_path)
        m = meshio.read(tmp_path / names[0])
        assert m.points.shape[0] == fast.bundle.basis.coords.shape[0]
        uff = tmp_path / "modes.uff"
        uff.write_bytes(_download(page, "Complex modes (UFF 55)"))
        sets = pyuff.UFF(str(uff)).read_sets()
        assert [s["type"] for s in sets] == [2411] + [55] * lam.size
        got = np.array([s["eig"] for s in sets[1:]])
        assert_allclose(got.imag, lam.imag, rtol=UFF_RTOL)
        frf = tmp_path / "frf.uff"
        frf.write_bytes(_download(page, "FRF at the contact (UFF 58)"))
        fsets = pyuff.UFF(str(frf)).read_sets()
        assert fsets[1]["type"] == 58 and fsets[1]["rsp_dir"] == 0  # radial: no global axis
        res = app.engine.point_frf(fast, drive_beta=-np.pi / 2, direction="radial")
        assert fsets[1]["num_pts"] == res.omega.size
        h = np.asarray(fsets[1]["data"])
        assert_allclose(np.abs(h), np.abs(res.frf[0, 0]), rtol=UFF_RTOL)
        browser.close()
    assert panel.sent == ["tyre-modal-modes-vtu.zip", "tyre-modal-modes.uff", "tyre-modal-frf.uff"]
