"""The explorer's background spinning states for the slow kinds (the torus), issue 18.

Run on the tyre ring declared a slow kind (``Engine(subprocess_kinds=("ring",))``): the same
code path as the torus (child process, disk cache, linear model shown meanwhile), seconds instead
of minutes.
"""

from __future__ import annotations

import dataclasses
import re
import threading
import time

from tyremodal.explorer.gui.engine import Engine, prestress_text
from tyremodal.explorer.gui.spin_states import BackgroundStates
from tyremodal.explorer.gui.state import Check, Params, RequestSlot
from tyremodal.solver.presets import load_preset


def _fast(eng: Engine, params: Params):
    slot = RequestSlot()
    gen = slot.submit(params)
    slot.take()
    return eng.fast(params, gen, Check(slot, gen))


def test_slow_kind_shows_linear_until_its_background_states_are_ready(tmp_path, monkeypatch):
    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path))  # the child inherits it
    ready = threading.Event()
    progress = []
    eng = Engine(subprocess_kinds=("ring",))
    eng.spin_jobs.on_change = lambda ok: ready.set() if ok else progress.append(time.monotonic())
    params = Params(model="tyre-ring", n_modes=24, speed_kmh=300.0, max_speed_kmh=320.0, load_n=0)
    first = _fast(eng, params)
    assert first.rot.states is None and first.rot.prestress == "linear"
    line = prestress_text(first)
    assert line.startswith("Prestress: linear Ω²K_σ about rest, unchecked; consistent spinning")
    assert "computing in the background" in line
    assert ready.wait(600), "the background states did not finish"
    job = first.prestress_job
    assert job.status == "ready" and job.states_done >= 2
    assert "ready" in prestress_text(first)  # read live
    second = _fast(eng, params)  # the worker now loads them from the disk cache
    assert second.rot.states is not None and second.rot.basis is not second.bundle.basis
    text = prestress_text(second)
    # Ω_s with one decimal (not 68.1818), and the certified bound
    assert re.fullmatch(
        r"Prestress: spinning state at Ω_s = \d+\.\d rad/s \(within \d\.\d\d % of the spinning "
        r"state\)",
        text,
    ), text
    camp = eng.campbell(second, Check(RequestSlot(), 0), n_speeds=5)
    assert camp.prestress[0] == "linear" and camp.prestress[-1].startswith("spinning state")


def test_a_loaded_slow_kind_says_why_it_stays_linear():
    eng = Engine(subprocess_kinds=("ring",))
    params = Params(model="tyre-ring", n_modes=12, speed_kmh=100.0, load_n=1500.0)
    fast = _fast(eng, params)
    assert fast.rot.states is None
    assert "loaded torus are not computed" in prestress_text(fast)
    assert eng.spin_jobs.child is None  # no background child was started


def test_background_job_is_cancelled_and_its_child_ends(tmp_path, monkeypatch):
    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path))
    jobs = BackgroundStates()
    spec = {
        "kind": "ring",
        "preset": dataclasses.asdict(load_preset("tyre-ring")),  # as the engine sends it
        "n_modes": 40,
        "pressure": None,
        "top_speed": 300.0,
    }
    job = jobs.request(("tyre-ring", 40), spec)
    assert jobs.request(("tyre-ring", 40), spec) is job  # one job per key
    deadline = time.monotonic() + 30
    while jobs.child is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    jobs.cancel()
    deadline = time.monotonic() + 10
    while job.status == "running" and time.monotonic() < deadline:
        time.sleep(0.05)
    assert job.status == "cancelled"
    assert jobs.child.poll() is not None  # terminated
    assert "cancelled" in job.text()


def test_campbell_note_says_the_free_ring_keeps_the_linear_prestress_by_design():
    from tyremodal.explorer.gui.panels.campbell import prestress_note

    eng = Engine()
    fast = _fast(eng, Params(model="seed-ring", n_modes=12, speed_kmh=30.0, load_n=0.0))
    camp = eng.campbell(fast, Check(RequestSlot(), 0), n_speeds=3)
    note = prestress_note(fast, camp)
    assert "linear Ω²K_σ model at every speed, by design for the free ring" in note
    assert "passes standstill" in note and "Bryan" in note
    off = _fast(eng, Params(model="seed-ring", n_modes=12, speed_kmh=30.0, centrifugal=False))
    assert prestress_note(off, camp).startswith("No centrifugal prestress")
