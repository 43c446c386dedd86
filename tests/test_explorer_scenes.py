"""The explorer's ready-made scenes: the list, the CLI's check, and every scene loaded into a
running explorer (no browser): its operating point, its mode, its text, its transient."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from explorer_helpers import running_explorer, wait_for

from tyremodal.explorer.gui.scenes import SCENES, bryan_split_hz, get_scene, scene_names

ROOT = Path(__file__).resolve().parent.parent


def test_scene_names_are_unique_and_each_has_words():
    names = scene_names()
    assert len(set(names)) == len(names) == len(SCENES)
    assert {"bryan", "load", "waves", "spin-softening", "cleat"} <= set(names)
    for s in SCENES:
        assert s.text.count(".") >= 2, s.name  # two or three sentences
        assert s.direction in ("forward", "backward", "standing")


def test_unknown_scene_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="choose one of bryan, load"):
        get_scene("nope")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "tyremodal.explorer.cli",
            "explore",
            "--scene",
            "nope",
            "--port",
            "0",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "--scene 'nope'" in err[0] and "spin-softening" in err[0], err
    assert "Traceback" not in proc.stderr


def test_bryan_split_formula():
    # analytic: n = 2 at Ω = 2π rad/s moves each wave by nΩ(n²−1)/(n²+1) = 2·2π·3/5, so the
    # pair splits by 2·2·3/5 = 2.4 Hz
    np.testing.assert_allclose(bryan_split_hz(2, 2 * math.pi), 2.4, rtol=1e-12)
    np.testing.assert_allclose(bryan_split_hz(-3, 2 * math.pi), 2 * 3 * 8 / 10, rtol=1e-12)
    assert bryan_split_hz(1, 10.0) == 0.0  # analytic: a rigid-body shift does not split


@pytest.fixture(scope="module")
def app():
    with running_explorer(n_modes=24, timeout=120.0, old_start=False) as a:
        yield a


@pytest.mark.parametrize("name", ["bryan", "load", "waves", "spin-softening"])
def test_scene_sets_its_operating_point_mode_and_text(app, name):
    scene = get_scene(name)
    app.load_scene(name)
    assert app.wait_idle(120)
    p = app.result.params
    assert (p.model, p.speed_kmh, p.load_n, p.centrifugal) == (
        scene.model,
        scene.speed_kmh,
        scene.load_n,
        scene.centrifugal,
    )
    m = app.result.modes
    j = app.view.mode_index
    assert int(m.n[j]) == scene.n
    assert m.direction[j] == scene.direction or not any(
        m.direction[k] == scene.direction for k in range(m.n.size) if m.n[k] == scene.n
    )
    assert scene.text in app.scene_note.content
    assert app.server.initial_camera.position == pytest.approx(scene.camera_position)
    if name == "spin-softening":  # unstable, and said so in words
        assert "Unstable at 50 km/h" in app.panels[0].head.content
        assert "Not computed" in app.panels[2].note.content  # the FRF of a growing mode
    if name == "waves":
        k = app.partner_mode()
        assert m.direction[k] == "backward" and int(m.n[k]) == 2
        assert "against** the rotation" in app.view_note.content


def test_cleat_scene_runs_the_transient_and_names_the_excited_modes(app):
    panel = next(p for p in app.panels if p.title == "Transient")
    done = panel.completed
    app.load_scene("cleat")
    assert wait_for(lambda: panel.completed == done + 1, 180), panel.status.content
    assert wait_for(lambda: panel.presented is panel.run, 30)
    assert panel.run.result.road.startswith("cleat")
    assert "largest peaks" in panel.spectrum_note.content
    assert panel.spectrum.visible
    assert "transient playback" in app.status.content  # the 3D view shows the run
    app.reset()
    assert app.wait_idle(120)
    assert app.scene_owner is None and app.result.params == app.defaults
