"""The physics the GUI used to compute for itself, now in ``solver``: the free-ring rule, the
contact-patch points, the mechanism markers; and the GUI's pure helpers around them (the road
objects of the road form, the mode buttons' rules, the texts). No server is started here.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver.presets import has_foundation, is_free_ring, is_mounted, load_preset
from tyremodal.solver.rolling.mechanisms import (
    RING_CAVITY_FRACTION,
    SPEED_OF_SOUND,
    cavity_radius,
    cavity_resonance_hz,
    mechanism_frequencies,
    tread_impact_hz,
)
from tyremodal.solver.static.road_contact import patch_points
from tyremodal.solver.transient.road_profiles import parse_road

ROOT = Path(__file__).resolve().parent.parent


# ------------------------------------------------------------------ the free-ring rule


def test_free_ring_rule_of_the_shipped_presets():
    # analytic (by definition): seed-ring has no foundation, tyre-ring one, a torus is clamped
    seed, tyre, torus = (load_preset(n) for n in ("seed-ring", "tyre-ring", "seed-torus"))
    assert is_free_ring(seed) and not has_foundation(seed) and not is_mounted(seed)
    assert has_foundation(tyre) and not is_free_ring(tyre) and is_mounted(tyre)
    assert not has_foundation(torus) and not is_free_ring(torus) and is_mounted(torus)


def test_a_tangential_foundation_alone_mounts_the_ring():
    ring = load_preset("seed-ring").with_options(foundation_tangential=1e5)
    assert has_foundation(ring) and not is_free_ring(ring)


# ------------------------------------------------------------------ contact-patch points


def test_patch_points_of_a_torus_sit_on_the_road():
    # analytic: a point below the road is raised to it, one above keeps its height; + lift
    pos = np.array([[0.0, -0.31, 0.01], [0.02, -0.29, -0.01]])
    p = patch_points(pos, road_height=-0.30, width=0.2, dim=3, lift=1e-4)
    assert p.shape == (2, 3)
    assert_allclose(p[:, 1], [-0.30 + 1e-4, -0.29 + 1e-4], rtol=0, atol=1e-15)
    assert_allclose(p[:, [0, 2]], pos[:, [0, 2]], rtol=0, atol=0)
    assert_allclose(pos[0, 1], -0.31, rtol=0, atol=0)  # the input is not changed


def test_patch_points_of_a_ring_spread_across_the_width():
    # analytic: 7 lines at z = −0.45 w … 0.45 w, one block of the k points per line
    pos = np.array([[0.0, -0.3, 0.0], [0.01, -0.3, 0.0], [0.02, -0.3, 0.0]])
    w = 0.2
    p = patch_points(pos, road_height=np.array([-0.3, -0.29, -0.31]), width=w, dim=2, lift=0.0)
    assert p.shape == (21, 3)
    assert_allclose(p[:3, 2], -0.45 * w, rtol=0, atol=1e-15)
    assert_allclose(p[-3:, 2], 0.45 * w, rtol=0, atol=1e-15)
    assert_allclose(p[9:12, 2], 0.0, rtol=0, atol=1e-15)
    assert_allclose(p[:3, 1], [-0.3, -0.29, -0.3], rtol=0, atol=1e-15)  # per-node road height


# ------------------------------------------------------------------ mechanism markers


def test_mechanism_frequencies():
    # analytic: v/λ = 25 m/s / 0.025 m = 1000 Hz; c/(2π r) = 343 / (2π · 0.2) = 272.9507 Hz
    m = mechanism_frequencies(25.0, block_length_m=0.025, cavity_radius_m=0.2)
    assert_allclose(m["tread_impact_hz"], 1000.0, rtol=1e-12)
    assert_allclose(m["cavity_hz"], 343.0 / (2 * math.pi * 0.2), rtol=1e-12)
    assert_allclose(m["cavity_hz"], 272.9507, rtol=1e-6)
    assert m["cavity_radius_m"] == 0.2 and m["block_length_m"] == 0.025
    assert SPEED_OF_SOUND == 343.0
    assert tread_impact_hz(0.0, 0.03) == 0.0


@pytest.mark.parametrize("bad", [0.0, -0.01, float("nan")])
def test_mechanism_frequencies_refuse_a_length_that_is_not_positive(bad):
    with pytest.raises(ValueError, match="block length"):
        tread_impact_hz(10.0, bad)
    with pytest.raises(ValueError, match="cavity radius"):
        cavity_resonance_hz(bad)


def test_cavity_radius_of_ring_and_torus():
    # analytic: a ring's cavity at 0.8 R; a torus's at its tube-centre radius R_o − r_t
    ring, torus = load_preset("tyre-ring"), load_preset("seed-torus")
    assert_allclose(cavity_radius(ring, 0.3), RING_CAVITY_FRACTION * 0.3, rtol=1e-15)
    assert_allclose(cavity_radius(torus, 0.3), torus.outer_radius - torus.tube_radius, rtol=1e-15)


# ------------------------------------------------------------------ the road form's objects


@pytest.mark.parametrize(
    ("kind", "inputs"),
    [
        ("flat", {}),
        ("sine", {"amplitude_mm": 1.5, "wavelength_m": 0.2}),
        ("cleat", {"height_mm": 10.0, "length_mm": 20.0}),
        ("ISO 8608 random", {"road_class": "D", "seed": 3}),
        ("thesis example", {}),
        ("custom spec", {"spec": "sine:amp=0.002,wavelength=0.1"}),
    ],
)
def test_gui_road_objects_equal_their_parsed_specs(kind, inputs):
    # cross-method: the object the road form builds vs parse_road of the spec it shows
    from tyremodal.explorer.gui.panels.transient import make_road, road_spec

    speed = 57.0  # rad/s (the thesis road travels with Ω)
    built = make_road(kind, **inputs)(speed)
    parsed = parse_road(road_spec(kind, **inputs), speed_rad_s=speed)
    assert built.name == parsed.name
    x = np.linspace(-0.2, 0.2, 41)
    for t in (0.0, 0.013, 0.25):
        assert_allclose(built.height(x, t, 17.0), parsed.height(x, t, 17.0), rtol=0, atol=1e-15)


def test_gui_road_objects_refuse_a_missing_csv_and_a_server_path():
    from tyremodal.explorer.gui.panels.transient import make_road

    with pytest.raises(ValueError, match="upload a road CSV"):
        make_road("CSV file")
    with pytest.raises(ValueError, match="csv:PATH"):
        make_road("custom spec", spec="csv:/etc/passwd")
    with pytest.raises(ValueError, match="must be one of"):
        make_road("gravel")


# ------------------------------------------------------------------ GUI helpers


def _modes():
    return SimpleNamespace(
        n=np.array([2, 2, 2, 3, 3]),
        direction=np.array(["forward", "backward", "backward", "standing", "forward"]),
        frequencies_hz=np.array([30.0, 33.0, 45.0, 50.0, 60.0]),
    )


def test_mode_buttons_rules():
    from tyremodal.explorer.gui.panels.animation_folder import partner_index, step_index

    assert step_index(5, 4, +1) == 0 and step_index(5, 0, -1) == 4 and step_index(5, 2, 1) == 3
    m = _modes()
    assert partner_index(m, 0) == 1  # the backward n = 2 nearest 30 Hz is 33, not 45
    assert partner_index(m, 2) == 0
    assert partner_index(m, 3) == 3  # a standing mode has no partner
    assert partner_index(m, 4) == 4  # no backward n = 3


def test_texts():
    from tyremodal.explorer.gui.describe import fmt_harmonic, fmt_pct
    from tyremodal.explorer.gui.export import table_csv

    assert fmt_pct(-1e-17) == "0.00" and fmt_pct(0.0123) == "1.23"
    assert fmt_harmonic(2, "forward") == "+2" and fmt_harmonic(-3, "backward") == "−3"
    assert fmt_harmonic(2, "standing") == "2"
    with pytest.raises(ValueError, match="no result yet"):
        table_csv(None)


# ------------------------------------------------------------------ the GUI's shape


def _gui_modules():
    return sorted((ROOT / "explorer" / "gui").rglob("*.py"))


def test_panels_never_import_the_app():
    for path in (ROOT / "explorer" / "gui" / "panels").rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                mod = node.module or ""
                assert not mod.endswith("app") and "gui.app" not in mod, f"{path} imports {mod}"


def test_app_implements_every_method_of_the_panel_host():
    from tyremodal.explorer.gui.app import ExplorerApp
    from tyremodal.explorer.gui.panels.base import PanelHost

    methods = [k for k, v in vars(PanelHost).items() if callable(v) and not k.startswith("_")]
    assert {"muted", "set_params", "bind_param", "user_input", "hand_back_view"} <= set(methods)
    missing = [k for k in methods if not callable(getattr(ExplorerApp, k, None))]
    assert not missing, missing


@pytest.mark.parametrize(
    "path", [p for p in _gui_modules() if p.parent.name in ("panels", "transient")], ids=str
)
def test_panel_modules_are_small(path):
    # the target of the split: no panel module over 500 lines, no function over 80
    text = path.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 500
    tree = ast.parse(text)
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            assert node.end_lineno - node.lineno + 1 <= 80, f"{path}:{node.lineno} {node.name}"
