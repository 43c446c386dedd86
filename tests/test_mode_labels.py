"""Mode labels under load and speed (issue 10, part 2).

Complex modes are labelled by their dominant signed harmonic (+n forward, −n backward) and its
purity; the explorer's "n = 2 split" headline is the unloaded pair at rest continued to the shown
state (``tyremodal.solver.rolling.campbell.track_pair``), or a refusal that says why. Every pinned
number says where it comes from: analytic, cross-method (another computation in this package) or
measured.
"""

from __future__ import annotations

import json
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, compute_modes, load_preset
from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.rolling.campbell import TrackingError, track_pair
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.rotating import (
    PURITY_THRESHOLD,
    rotating_model,
    travelling_wave_labels,
)
from tyremodal.solver.rolling.speed import tread_radius

LOAD = 3000.0  # N
KMH = np.arange(0.0, 151.0, 5.0)  # the review's range, 0..150 km/h


@pytest.fixture(scope="module")
def loaded():
    b = modal_basis("tyre-ring", n_modes=40, load=LOAD).elastic()
    return b, b.road_stiffness(), tread_radius(b.coords, b.tread_nodes)


@pytest.fixture(scope="module")
def unloaded():
    b = modal_basis("tyre-ring", n_modes=40).elastic()
    return b, tread_radius(b.coords, b.tread_nodes)


@pytest.fixture(scope="module")
def seed_ring():
    m = build_model(load_preset("seed-ring"))
    b = compute_modes(m, n_modes=40).elastic()
    return b, tread_radius(b.coords, b.tread_nodes)


# ---------------------------------------------------------------------------------------------
# 1. the sign convention and the unloaded labels


def test_sign_convention_of_a_synthetic_travelling_wave():
    """Analytic: Re((cos 2β − i sin 2β) e^{iωt}) = cos(2β − ωt) travels towards +β; with Ω > 0
    about +z that is forward (+2), with Ω < 0 backward (−2)."""
    beta = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    tread = np.zeros((3, beta.size, 2))
    tread[0, :, 0] = np.cos(2 * beta)  # radial field of basis mode 0
    tread[0, :, 1] = np.sin(2 * beta)  # radial field of basis mode 1
    z = np.array([[1.0], [-1.0j]])
    fwd = travelling_wave_labels(tread, beta, z, speed=10.0)
    assert fwd.harmonic.tolist() == [2] and fwd.direction == ("forward",)
    assert_allclose(fwd.purity, 1.0, atol=1e-12)  # analytic: one harmonic only
    bwd = travelling_wave_labels(tread, beta, z, speed=-10.0)
    assert bwd.harmonic.tolist() == [-2] and bwd.direction == ("backward",)
    standing = travelling_wave_labels(tread, beta, np.array([[1.0], [0.0]]), speed=10.0)
    assert standing.harmonic.tolist() == [2] and standing.direction == ("standing",)
    assert_allclose(standing.purity, 1.0, atol=1e-12)  # analytic: E₊₂ = E₋₂, all standing
    # an ellipse with E₊₂ = 3 E₋₂ (a = 2 − √3): standing part 2E₋₂ = travelling part E₊₂ − E₋₂,
    # purity 1/2 exactly (analytic), below the threshold: "mixed"
    a = 2.0 - np.sqrt(3.0)
    mixed = travelling_wave_labels(tread, beta, np.array([[1.0], [-1j * a]]), speed=10.0)
    assert_allclose(mixed.purity, 0.5, rtol=1e-9)
    assert mixed.purity[0] < PURITY_THRESHOLD


def test_unloaded_labels_are_pure_and_mirror_with_the_spin(unloaded):
    basis, _ = unloaded
    rest = rotating_model(basis, 0.0).modes()
    assert set(rest.labels) == {"standing"}
    # analytic 1: the pairs at rest are the real basis modes of one harmonic each, so their
    # energy is all standing; measured 1 − purity ≤ 1.4e-6 (the top pair, n = 18, whose FE field
    # along the tread line is the least pure harmonic)
    assert_allclose(rest.purity, 1.0, atol=1e-5)
    spin = rotating_model(basis, 50.0).modes()
    assert_allclose(spin.purity, 1.0, atol=1e-5)
    travelling = np.array([d != "standing" for d in spin.direction])
    sign = np.where(np.array(spin.direction) == "forward", 1, -1)
    assert np.all(spin.harmonic[travelling] == (sign * spin.n)[travelling])
    assert set(spin.labels) <= {"forward", "backward", "standing"}  # nothing mixed unloaded
    # analytic: an axisymmetric tyre spun the other way is the mirror image β -> −β, so the
    # same frequencies carry the same labels relative to the rotation
    back = rotating_model(basis, -50.0).modes()
    assert_allclose(back.frequencies_hz, spin.frequencies_hz, rtol=1e-9)
    assert back.harmonic[travelling].tolist() == spin.harmonic[travelling].tolist()


# ---------------------------------------------------------------------------------------------
# 2. loaded: labels say how mixed the modes are


def test_loaded_signed_labels_are_unique_above_the_threshold(loaded):
    """No two modes of one speed carry the same signed label with purity above the threshold
    (the review: two modes "n = 2 forward" at 100 km/h), over 0..150 km/h, below 300 Hz (the
    ring's second, extensional family starts at the n = 0 mode near 375 Hz and carries the same
    harmonics)."""
    basis, road, radius = loaded
    worst = 0.0
    for v in KMH:
        cm = rotating_model(basis, v / 3.6 / radius, extra_stiffness=road).modes()
        keep = (cm.frequencies_hz < 300.0) & (np.array(cm.direction) != "standing")
        seen: dict[int, list[float]] = {}
        for j in np.flatnonzero(keep):
            seen.setdefault(int(cm.harmonic[j]), []).append(float(cm.purity[j]))
        for h, p in seen.items():
            p = sorted(p, reverse=True)
            if len(p) > 1:
                worst = max(worst, p[1])
                assert p[1] < PURITY_THRESHOLD, (v, h, p)
        if v == 100.0:  # the review's case: mixtures are called so
            assert "mixed" in cm.labels
    # measured 0.51 with these 40 modes (0.56 with 60): the reason the threshold is 0.6, not 1/2
    print(f"\nlargest second purity of a shared signed harmonic: {worst:.3f}")


# ---------------------------------------------------------------------------------------------
# 3. the n = 2 pair continued from rest


def _pair_path(basis, road, radius, kmh):
    out = []
    for v in kmh:
        tr = track_pair(basis, v / 3.6 / radius, extra_stiffness=road, centrifugal=False)
        out.append((tr.frequencies_hz.copy(), tr.problem()))
    return np.array([f for f, _ in out]), [p for _, p in out]


def test_loaded_pair_is_continuous_and_its_split_grows_while_tracked(loaded):
    basis, road, radius = loaded
    f, problems = _pair_path(basis, road, radius, KMH)
    om = KMH / 3.6 / radius
    # continuous: no jump larger than the step allows. A wave of order k is transported at
    # dω/dΩ = k; the members hold harmonics |k| ≤ 6 here (measured slope ≤ 6.4), so with
    # |Δω| ≤ 8 ΔΩ a jump of more than 8 ΔΩ / 2π (≈ 5.9 Hz at 5 km/h, 1.2 Hz at 1 km/h) fails
    for kmh, fk in ((KMH, f), (np.arange(30.0, 51.0, 1.0), None)):
        fk = _pair_path(basis, road, radius, kmh)[0] if fk is None else fk
        slope = np.abs(np.diff(2 * np.pi * fk, axis=0)) / np.diff(kmh / 3.6 / radius)[:, None]
        assert slope.max() <= 8.0, slope.max()
    # path independence (cross-method): a fresh basis object (empty cache) asked directly for
    # 150 km/h gives the pair the walk through every 5 km/h gave
    fresh = basis.select(np.arange(basis.nmodes))
    direct = track_pair(fresh, om[-1], extra_stiffness=road, centrifugal=False)
    assert_allclose(direct.frequencies_hz, f[-1], rtol=1e-10)
    tracked = np.array([p is None for p in problems])
    # measured: a clean ±2 pair from rest to 35 km/h; from 40 km/h its forward member holds
    # more −3 than +2 (the road couples the forward n = 2 wave to the backward n = 3 wave
    # passing it, a veering about 8 Hz wide)
    assert tracked[KMH <= 35].all()
    assert not tracked[KMH >= 45].any()
    split = f[tracked, 1] - f[tracked, 0]
    assert np.all(split > 0) and np.all(np.diff(split) > 0), split  # measured 7.00 .. 10.65 Hz
    assert all("n = 2 pair not tracked" in p for p in problems if p is not None)
    assert "forward member" in problems[int(np.flatnonzero(KMH == 60.0)[0])]
    assert "is now mostly -3 backward" in problems[int(np.flatnonzero(KMH == 60.0)[0])]


@pytest.mark.parametrize("speed", [2.0, 5.0, 10.0])
def test_seed_ring_pair_split_is_bryans(seed_ring, speed):
    """Analytic (tests/test_rotating.py, Bryan): the fixed-frame n = 2 pair of a free spinning
    ring is S ± nΩ(n²−1)/(n²+1), so the split is 2nΩ(n²−1)/(n²+1) whatever S is."""
    basis, _ = seed_ring
    n = 2
    pair = track_pair(basis, speed, centrifugal=False)
    bryan = 2 * n * speed * (n**2 - 1) / (n**2 + 1) / (2 * np.pi)
    assert pair.modes.harmonic.tolist() == [-2, 2]
    assert pair.modes.direction == ("backward", "forward")
    assert_allclose(pair.split_hz, bryan, rtol=1e-3)  # measured 1.4e-4 (ring thickness)


def test_seed_ring_at_100_kmh(seed_ring):
    """The review's seed-ring case (it showed 559.98 / 17.22 Hz, Δ = −542.75 Hz)."""
    basis, radius = seed_ring
    om = 100 / 3.6 / radius
    # without the centrifugal prestress the free ring passes its n = 2 critical speed
    # (analytic: S² = ω₂² + γ² − Ω² < 0 from Ω ≈ ω₂) long before 100 km/h: refuse, say where
    with pytest.raises(TrackingError, match=r"n = 2 pair not tracked: at Ω .* critical speed"):
        track_pair(basis, om, centrifugal=False)
    # with it the ring is stable; the hoop tension changes S only, so the split stays Bryan's
    pair = track_pair(basis, om, centrifugal=True)
    n = 2
    bryan = 2 * n * om * (n**2 - 1) / (n**2 + 1) / (2 * np.pi)
    assert pair.problem() is None and pair.split_hz > 0
    assert_allclose(pair.split_hz, bryan, rtol=2e-3)  # analytic; measured 7e-4
    cm = rotating_model(basis, om, centrifugal=True).modes()
    assert_allclose(cm.eigenvalues[pair.index], pair.modes.eigenvalues, rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# 4. the headline and the CLI


def test_split_summary_headline(unloaded, loaded):
    from tyremodal.explorer.gui.engine import split_summary, split_text

    basis, radius = unloaded
    om = 100 / 3.6 / radius
    rot = rotating_model(basis, om)
    s = split_summary(SimpleNamespace(rot=rot), 2)
    assert s["tracked"] and s["harmonic"] == (-2, 2)
    # cross-method: the pair is the table's ±2 modes (unloaded, pure waves)
    cm = rot.modes()
    (b,) = [j for j in range(cm.n.size) if cm.harmonic[j] == -2 and cm.n[j] == 2][:1]
    (f,) = [j for j in range(cm.n.size) if cm.harmonic[j] == 2 and cm.n[j] == 2][:1]
    assert s["index"] == (b, f)
    assert_allclose(s["split_hz"], cm.frequencies_hz[f] - cm.frequencies_hz[b], rtol=1e-12)
    assert split_text(s).startswith(f"n = 2 split: {cm.frequencies_hz[b]:.2f} / ")
    # damped, at rest: the pair is the basis's n = 2 pair with its damped eigenvalues
    # (cross-method: the rotating model's own modes)
    damped = rotating_model(basis, 0.0, damping=Damping.modal(0.02))
    pair = track_pair(basis, 0.0, damping=damped.damping, centrifugal=False)
    ref = damped.modes().eigenvalues[pair.index]
    assert_allclose(pair.modes.eigenvalues, ref, rtol=1e-12)
    # analytic: a modally damped mode rings at ω √(1 − ζ²)
    assert_allclose(
        pair.modes.frequencies_hz,
        basis.frequencies_hz[basis.n == 2][:2] * np.sqrt(1 - 0.02**2),
        rtol=1e-12,
    )
    lb, road, lr = loaded
    rot = rotating_model(lb, 100 / 3.6 / lr, extra_stiffness=road)
    s = split_summary(SimpleNamespace(rot=rot), 2)
    assert not s["tracked"] and split_text(s).startswith("n = 2 pair not tracked: ")


def test_campbell_cli_reports_purity_and_the_pair():
    run = subprocess.run(
        [
            *(
                sys.executable,
                "-m",
                "tyremodal.explorer.cli",
                "campbell",
                "tyre-ring",
                "--modes",
                "40",
            ),
            *("--load", "3000", "--speeds", "100", "--kmh", "--json"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    labels = [(b["harmonic"][0], b["label"][0], b["purity"][0]) for b in out["branches"]]
    assert all(0.0 <= p <= 1.0 + 1e-12 for _, _, p in labels)
    # the review's bug: two modes "n = 2 forward"; now at most one clean +2 forward
    assert sum(1 for h, lab, _ in labels if h == 2 and lab == "forward") <= 1
    assert out["n2_pair"]["tracked"] is False
    assert out["n2_pair"]["reason"].startswith("n = 2 pair not tracked")


@pytest.mark.parametrize("kmh", [(30.0, 32.0), (100.0, 101.0)])
def test_the_explorer_follows_the_selected_mode_by_shape(loaded, kmh):
    """Cross-method: the GUI's selected-mode follower (largest MAC to the shown mode) stays on
    the branches the continuation tracks across a slider step, also at 100 km/h where both
    are "mixed" −3 / −4 and labels cannot tell."""
    from tyremodal.explorer.gui.engine import follow_mode

    basis, road, radius = loaded
    a, b = (v / 3.6 / radius for v in kmh)
    before = rotating_model(basis, a, extra_stiffness=road).modes()
    after = rotating_model(basis, b, extra_stiffness=road).modes()
    pa = track_pair(basis, a, extra_stiffness=road, centrifugal=False)
    pb = track_pair(basis, b, extra_stiffness=road, centrifugal=False)
    for k in range(2):
        assert follow_mode(before, after, int(pa.index[k])) == int(pb.index[k])


def test_campbell_substeps_follow_the_continued_pair(loaded, monkeypatch):
    """Cross-method: on a coarse 15 km/h grid the Campbell branches that start at the pair
    at rest are the pair ``track_pair`` continues, thanks to the sub-steps where a match is
    ambiguous; without them (MAX_SUBSTEPS = 0) a branch jumps (measured 2.7 Hz off)."""
    import tyremodal.solver.rolling.campbell as sc

    basis, road, radius = loaded
    om = np.arange(0.0, 151.0, 15.0) / 3.6 / radius
    ref = np.array(
        [track_pair(basis, w, extra_stiffness=road, centrifugal=False).frequencies_hz for w in om]
    )
    start = track_pair(basis, 0.0, extra_stiffness=road, centrifugal=False).index

    def branch_error() -> float:
        # the pair continued in the thesis's model (no prestress): ask campbell for the same
        got = sc.campbell(basis, om, extra_stiffness=road, centrifugal=False).frequencies_hz
        got = got[:, start]
        return float(np.abs(np.sort(got, axis=1) - np.sort(ref, axis=1)).max())

    assert branch_error() < 1e-9  # the same eigenvalues, the same branch
    monkeypatch.setattr(sc, "MAX_SUBSTEPS", 0)
    assert branch_error() > 1.0
