"""Ready-made lecture demos ("scenes") of the explorer: model, operating point, animated mode,
camera and a short explanation, chosen by name in the GUI or with ``tyremodal explore --scene``.

A scene only *sets inputs* (through the same validated path as the GUI's controls); every number
on screen is still computed by the model at that operating point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PAIR_CAMERA", "SCENES", "Scene", "bryan_split_hz", "get_scene", "scene_names"]


@dataclass(frozen=True)
class Scene:
    """One demo.

    Attributes
    ----------
    name : str
        Identifier (``--scene NAME``).
    title : str
        Shown in the Scene list.
    model : str
        Shipped preset.
    speed_kmh, load_n : float
        Operating point (km/h, N).
    centrifugal : bool
        Centrifugal prestress on or off.
    n : int
        Circumferential order of the mode to animate.
    direction : str
        "forward", "backward" or "standing" (the nearest-frequency mode of that order is
        taken, or any of order ``n`` if none travels that way).
    camera_position, camera_look_at : tuple of float
        Camera (m, y up).
    text : str
        Two or three sentences shown on screen (markdown).
    campbell_fmax_hz : float
        Top of the Campbell diagram's frequency axis (Hz; 0: automatic).
    transient : dict, optional
        Transient panel inputs (``road`` and its numbers) to run once the scene is loaded.
    side_by_side : bool
        Show the forward and backward waves of the mode's order side by side (two copies of
        the tyre, :mod:`tyremodal.explorer.gui.compare`).
    """

    name: str
    title: str
    model: str
    speed_kmh: float
    load_n: float
    centrifugal: bool
    n: int
    direction: str
    camera_position: tuple[float, float, float]
    camera_look_at: tuple[float, float, float]
    text: str
    campbell_fmax_hz: float = 0.0
    transient: dict | None = None
    side_by_side: bool = False


_SIDE = ((0.0, 0.02, 1.05), (0.0, 0.0, 0.0))
_PATCH = ((0.30, -0.02, 0.78), (0.0, -0.2, 0.0))
PAIR_CAMERA = ((0.0, 0.05, 1.75), (0.0, 0.0, 0.0))
"""Camera (position, look-at; m) wide enough for two tyres side by side."""

SCENES: tuple[Scene, ...] = (
    Scene(
        name="bryan",
        title="Bryan effect: the free ring's n = 2 pair splits with speed",
        model="seed-ring",
        speed_kmh=30.0,
        load_n=0.0,
        centrifugal=True,
        n=2,
        direction="forward",
        camera_position=_SIDE[0],
        camera_look_at=_SIDE[1],
        text=(
            "A free ring spinning at Ω, seen from the axle. If the n = 2 pattern were simply "
            "carried round by the material, its forward and backward waves would move by ±nΩ "
            "in this frame. The Coriolis force drags each wave back through the material by "
            "2nΩ/(n²+1) (Bryan, 1890), so each moves by only ±nΩ(n²−1)/(n²+1) — for n = 2, "
            "3/5 of nΩ — and the pair splits by twice that; the status line compares the "
            "model's split with Bryan's. Move *Speed*: the split grows linearly."
        ),
        campbell_fmax_hz=30.0,
    ),
    Scene(
        name="load",
        title="Load: the flattened tyre, its patch, split pairs",
        model="tyre-ring",
        speed_kmh=0.0,
        load_n=3000.0,
        centrifugal=True,
        n=2,
        direction="standing",
        camera_position=_PATCH[0],
        camera_look_at=_PATCH[1],
        text=(
            "The tyre at rest pressed on the road with 3000 N: flattened, with its contact "
            "patch in magenta. Unloaded, every n ≥ 1 has two equal frequencies (the cos nβ and "
            "sin nβ shapes differ only by a rotation); the patch breaks that symmetry: the "
            "shape moving the patch meets the road springs, its partner hardly, so the pair "
            "splits. Use *Next mode* to compare the two members, and set *Load* to 0 to see "
            "the pairs close again."
        ),
    ),
    Scene(
        name="waves",
        title="Forward and backward waves of the rolling, loaded tyre",
        model="tyre-ring",
        speed_kmh=90.0,
        load_n=3000.0,
        centrifugal=True,
        n=2,
        direction="forward",
        camera_position=PAIR_CAMERA[0],
        camera_look_at=PAIR_CAMERA[1],
        text=(
            "Rolling at 90 km/h under 3000 N, two copies of the tyre. Left: the n = 2 wave "
            "that travels *with* the rotation (black arrow), at the higher frequency; right: "
            "its partner travelling *against* it, lower. Both run on one clock at their own "
            "frequencies, so the left one runs faster. Under load the road mixes "
            "neighbouring orders: the table's purity says how much of a mode is its "
            "dominant wave. *Next mode* (N) steps through the other orders' pairs."
        ),
        side_by_side=True,
    ),
    Scene(
        name="spin-softening",
        title="Spin softening (thesis) against the prestressed ring",
        model="seed-ring",
        speed_kmh=50.0,
        load_n=0.0,
        centrifugal=False,
        n=2,
        direction="backward",
        camera_position=_SIDE[0],
        camera_look_at=_SIDE[1],
        text=(
            "The thesis's model keeps the spin softening −Ω²W (the centrifugal force follows "
            "the displaced material outward) but not the hoop stress σ = ρΩ²R² that the same "
            "force sets up in the spinning ring. Without it the softening outgrows the "
            "ring's bending stiffness above about 41 km/h: frequencies fall to zero and modes grow "
            "(⚠ in the table). Tick *Centrifugal prestress*: the hoop stress stiffens the "
            "ring by Ω²K_σ and every mode is stable again."
        ),
        campbell_fmax_hz=30.0,
    ),
    Scene(
        name="cleat",
        title="Cleat impact: hub force and the modes it excites",
        model="tyre-ring",
        speed_kmh=30.0,
        load_n=3000.0,
        centrifugal=True,
        n=0,
        direction="standing",
        camera_position=_PATCH[0],
        camera_look_at=_PATCH[1],
        text=(
            "The loaded tyre rolls at 30 km/h over a 10 mm × 20 mm cleat (the Transient tab "
            "runs it). The short kick excites every mode; the hub force rings at the modes "
            "that move the axle (n = 0 and the n = 1 pair), the peaks of its spectrum in the "
            "Transient tab. *Show in 3D* plays the run back."
        ),
        transient={"road": "cleat", "cleat_h": 10.0, "cleat_l": 20.0, "duration": 0.2},
    ),
)
"""The shipped scenes, in the order of the GUI's list."""


def scene_names() -> tuple[str, ...]:
    return tuple(s.name for s in SCENES)


def get_scene(name: str) -> Scene:
    """The scene called ``name``; ValueError naming the choices otherwise."""
    for s in SCENES:
        if s.name == name:
            return s
    raise ValueError(f"--scene {name!r} is not a scene: choose one of {', '.join(scene_names())}")


def bryan_split_hz(n: int, omega: float) -> float:
    """Bryan's forward–backward split of a thin ring's n-wave pair in the axle-fixed frame (Hz).

    To first order in the spin Ω (rad/s), an inextensional ring's n-waves move by
    ±nΩ(n²−1)/(n²+1) in the axle-fixed frame, so the pair splits by

        Δf = 2 n Ω (n² − 1) / ((n² + 1) 2π).
    """
    n = abs(int(n))
    return 2.0 * n * omega * (n * n - 1) / ((n * n + 1) * 2.0 * math.pi)
