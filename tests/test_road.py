"""Road profiles: ISO 8608 spectrum, CSV validation, the CLI spec parser."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.signal import welch

from tyremodal.solver.transient.road_profiles import (
    ISO8608_CLASSES,
    cleat,
    heights,
    iso8608,
    parse_road,
    profile_from_csv,
)


def test_iso8608_profile_has_the_class_psd():
    road = iso8608("C", seed=1, length=400.0, dx=0.01)
    f, p = welch(road.h, fs=100.0, nperseg=8192)
    band = (f > 0.7) & (f < 5.0)
    # literature (ISO 8608): one-sided G_d(n) = G_d(n0) (n/n0)^-2, class C: 256e-6 m³
    g0 = np.median(p[band] * (f[band] / 0.1) ** 2)
    assert_allclose(g0, ISO8608_CLASSES["C"], rtol=0.1)
    again = iso8608("C", seed=1, length=400.0, dx=0.01)
    assert_allclose(again.h, road.h, rtol=0, atol=0)  # reproducible by seed
    assert not np.allclose(iso8608("C", seed=2, length=400.0, dx=0.01).h, road.h)


def test_road_moves_under_the_axle_at_belt_speed():
    road = cleat(0.01, 0.02, start=0.3)
    v = 10.0
    # analytic: ξ = v t − x; the cleat (ξ in [0.3, 0.32]) is under the axle (x = 0) at
    # t = 0.031 s and 0.01 s later at x = +0.1 m: the road moves towards +x, with the tread
    # at the bottom of a tyre spinning counter-clockwise
    assert road.height(np.array([0.0]), 0.031, v)[0] == pytest.approx(0.01)
    assert road.height(np.array([0.1]), 0.041, v)[0] == pytest.approx(0.01)
    assert road.height(np.array([-0.1]), 0.041, v)[0] == 0.0
    assert road.height(np.array([0.0]), 0.0, v)[0] == 0.0
    h = heights(road, np.array([0.0, 0.1]), np.array([0.031, 0.041]), v)
    assert h.shape == (2, 2) and h[0, 0] == pytest.approx(0.01) and h[1, 1] == pytest.approx(0.01)


def test_csv_profile_validation(tmp_path):
    good = tmp_path / "road.csv"
    good.write_text("x_m,h_m\n0,0\n1,0.001\n2,0\n")
    assert profile_from_csv(good).h.max() == 0.001
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0\n1,abc\n")
    with pytest.raises(ValueError, match="line 2"):
        profile_from_csv(bad)
    unordered = tmp_path / "unordered.csv"
    unordered.write_text("0,0\n2,0\n1,0\n")
    with pytest.raises(ValueError, match="x must increase"):
        profile_from_csv(unordered)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("sine:amp=abc,wavelength=0.1", "amp = 'abc' must be a number"),
        ("sine:amp=0.001", "needs wavelength"),
        ("sine:amp=0.001,wavelength=-1", "wavelength"),
        ("iso8608:class=Z", "A-H"),
        ("bumpy", "must be flat, sine"),
        ("sine:amp=0.001,wavelength=0.1,colour=red", "unknown option"),
    ],
)
def test_bad_road_specs_name_the_option(spec, message):
    with pytest.raises(ValueError, match=message):
        parse_road(spec)
