"""Road profiles: heights r(ξ) along the road, moving under the axle-fixed tyre at belt speed v.

In the axle frame the tyre spins counter-clockwise about +z, so its bottom (β = -π/2) moves
towards +x and the vehicle advances towards -x: the road point under the axle-frame position x at
time t is ``ξ = ξ₀ + v t − x`` (ξ grows as the tyre advances). Every profile gives the height
offset above the static road level, in m; positive raises the road into the tyre.

Profiles: flat, sine (amplitude, wavelength), cleat (height, length: a rectangular bump, its
edges smoothed over ``edge`` m), random per ISO 8608 (class A–H, or a displacement PSD
G_d(n₀) at n₀ = 0.1 cycle/m with waviness 2; reproducible seed), a user profile from a CSV of
(x, h) pairs, and the thesis's ``y_con_func.m`` case (road moving up for 0.1 s, then a travelling
sine).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "ISO8608_CLASSES",
    "RoadProfile",
    "cleat",
    "flat",
    "heights",
    "iso8608",
    "parse_road",
    "profile_from_csv",
    "profile_from_csv_text",
    "sine",
    "thesis_y_con",
]

ISO8608_CLASSES = {
    "A": 16e-6,
    "B": 64e-6,
    "C": 256e-6,
    "D": 1024e-6,
    "E": 4096e-6,
    "F": 16384e-6,
    "G": 65536e-6,
    "H": 262144e-6,
}
"""Geometric-mean displacement PSD G_d(n₀) of each ISO 8608 class (m³), n₀ = 0.1 cycle/m."""


@dataclass(frozen=True, eq=False)
class RoadProfile:
    """A road profile.

    Attributes
    ----------
    name : str
        Description (e.g. ``sine:amp=0.001,wavelength=0.1``).
    xi : ndarray or None
        Tabulated road coordinate (m) for sampled profiles; None for analytic ones.
    h : ndarray or None
        Tabulated heights (m).
    func : callable or None
        ``func(x, t, v) -> offset`` for profiles that are not a fixed function of ξ.
    """

    name: str
    xi: np.ndarray | None = None
    h: np.ndarray | None = None
    func: object = None
    params: dict = field(default_factory=dict)

    def height(self, x: np.ndarray, t: float, speed: float, *, xi0: float = 0.0) -> np.ndarray:
        """Road height offset (m) under axle-frame positions x (m) at time t (s).

        ``speed`` is the belt speed v (m/s).
        """
        if self.func is not None:
            return np.asarray(self.func(np.asarray(x, dtype=float), t, speed), dtype=float)
        if self.xi is None:
            return np.zeros_like(np.asarray(x, dtype=float))
        xi = xi0 + speed * t - np.asarray(x, dtype=float)
        return np.interp(xi, self.xi, self.h, left=self.h[0], right=self.h[-1])


def heights(profile: RoadProfile, x: np.ndarray, times: np.ndarray, speed: float) -> np.ndarray:
    """Road offsets at positions x for many times, shape (len(times), len(x)) (m)."""
    x = np.asarray(x, dtype=float)
    times = np.asarray(times, dtype=float)
    if profile.func is None:
        out = profile.height(x[None, :], times[:, None], speed)
        return np.broadcast_to(out, (times.size, x.size))
    try:
        out = np.asarray(profile.func(x[None, :], times[:, None], speed), dtype=float)
        if out.shape == (times.size, x.size):
            return out
    except (ValueError, TypeError):  # a profile written for scalar t (e.g. with an if on t)
        pass
    return np.array([profile.height(x, t, speed) for t in times]).reshape(times.size, x.size)


def flat() -> RoadProfile:
    """A flat road (zero offset)."""
    return RoadProfile(name="flat")


def sine(amplitude: float, wavelength: float) -> RoadProfile:
    """r(ξ) = A sin(2π ξ / λ) (m)."""
    if not (np.isfinite(amplitude) and amplitude >= 0):
        raise ValueError(f"sine amplitude = {amplitude!r} m must be >= 0")
    if not (np.isfinite(wavelength) and wavelength > 0):
        raise ValueError(f"sine wavelength = {wavelength!r} m must be > 0")
    k = 2 * np.pi / wavelength
    return RoadProfile(
        name=f"sine:amp={amplitude:g},wavelength={wavelength:g}",
        func=lambda x, t, v: amplitude * np.sin(k * (v * t - x)),
        params={"amplitude": amplitude, "wavelength": wavelength},
    )


def cleat(height: float, length: float, *, start: float = 0.3, edge: float = 0.002) -> RoadProfile:
    """A rectangular cleat of ``height`` and ``length`` (m) starting at ξ = ``start``.

    Edges are smoothed (half-cosine) over ``edge`` m so that the excitation is band-limited.
    """
    if not (np.isfinite(height) and np.isfinite(length) and length > 0):
        raise ValueError("cleat height must be finite and length > 0 (m)")
    xi = np.linspace(0.0, start + length + 2.0, 20001)
    rise = np.clip((xi - start) / edge, 0, 1)
    fall = np.clip((xi - start - length) / edge, 0, 1)
    h = height * (0.5 - 0.5 * np.cos(np.pi * rise)) * (0.5 + 0.5 * np.cos(np.pi * fall))
    return RoadProfile(
        name=f"cleat:height={height:g},length={length:g}",
        xi=xi,
        h=h,
        params={"height": height, "length": length},
    )


def iso8608(
    road_class: str | None = "C",
    *,
    psd: float | None = None,
    length: float = 200.0,
    dx: float = 0.005,
    n_min: float = 0.5,
    n_max: float | None = None,
    seed: int = 0,
) -> RoadProfile:
    """Random road of ISO 8608 class A–H (or G_d(n₀) = ``psd`` m³), reproducible by ``seed``.

    Sum of cosines with random phases: h(ξ) = Σ √(2 G_d(n_i) Δn) cos(2π n_i ξ + φ_i), with
    G_d(n) = G_d(n₀) (n/n₀)^-2, n₀ = 0.1 cycle/m, for n_min ≤ n ≤ n_max (default 1/(4 dx)).
    The default n_min = 0.5 cycle/m keeps wavelengths up to 2 m: the axle is fixed in this model,
    and the longer waves, which a car's suspension follows, would only lift the tyre off the road
    or crush it.
    """
    if psd is None:
        key = str(road_class).upper()
        if key not in ISO8608_CLASSES:
            raise ValueError(f"ISO 8608 class {road_class!r} must be one of A-H")
        g0 = ISO8608_CLASSES[key]
        label = f"iso8608:class={key}"
    else:
        if not (np.isfinite(psd) and psd > 0):
            raise ValueError(f"ISO 8608 psd = {psd!r} m³ must be > 0")
        g0, label = float(psd), f"iso8608:psd={psd:g}"
    if not (length > 0 and dx > 0 and length / dx <= 5e7):
        raise ValueError("ISO 8608 road needs length > 0 and dx > 0 (m), at most 5e7 samples")
    n_max = n_max or 1.0 / (4.0 * dx)
    nsamp = int(np.ceil(length / dx)) + 1
    xi = np.arange(nsamp) * dx
    dn = 1.0 / length
    n = np.arange(max(n_min, dn), n_max, dn)
    amp = np.sqrt(2.0 * g0 * (n / 0.1) ** -2 * dn)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, n.size)
    # evaluate through an inverse FFT on the grid (exact for n on the dn lattice)
    nfft = int(np.ceil(length / dx))
    spec = np.zeros(nfft // 2 + 1, dtype=complex)
    idx = np.rint(n / dn).astype(int)
    keep = idx < spec.size
    spec[idx[keep]] = 0.5 * amp[keep] * np.exp(1j * phase[keep]) * nfft
    h = np.fft.irfft(spec, n=nfft)
    h = np.append(h, h[0])[:nsamp]
    return RoadProfile(
        name=f"{label},seed={seed}",
        xi=xi,
        h=h,
        params={"psd_n0": g0, "seed": seed, "dx": dx, "length": length},
    )


def profile_from_csv(path: str | Path) -> RoadProfile:
    """A user profile from a CSV of (x in m, h in m) rows; a header row is allowed."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"road CSV {path}: no such file")
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            text = fh.read()
    except UnicodeDecodeError as exc:
        raise ValueError(f"road CSV {path}: not a text CSV of (x m, h m) rows ({exc})") from None
    except OSError as exc:
        raise ValueError(f"road CSV {path}: cannot be read ({exc.strerror})") from None
    return profile_from_csv_text(text, name=path.name, where=str(path))


def profile_from_csv_text(text: str, *, name: str, where: str | None = None) -> RoadProfile:
    """A user profile from CSV text held in memory: rows of (x in m, h in m), x strictly
    increasing, a header row allowed, ``#`` lines skipped.

    Parameters
    ----------
    text : str
        The CSV text (e.g. a file uploaded to the explorer; no file is read).
    name : str
        The profile's name is ``csv:<name>``.
    where : str, optional
        What error messages call the source (default ``name``).
    """
    where = where or name
    rows = []
    try:
        parsed = list(csv.reader(io.StringIO(text.removeprefix("\ufeff"), newline="")))
    except csv.Error as exc:
        raise ValueError(f"road CSV {where}: not a text CSV of (x m, h m) rows ({exc})") from None
    for lineno, row in enumerate(parsed, start=1):
        if not row or row[0].strip().startswith("#"):
            continue
        try:
            rows.append((float(row[0]), float(row[1])))
        except (ValueError, IndexError):
            if lineno == 1:
                continue  # header
            raise ValueError(
                f"road CSV {where}, line {lineno}: expected two numbers (x m, h m), got {row}"
            ) from None
    if len(rows) < 2:
        raise ValueError(f"road CSV {where}: needs at least two (x, h) rows")
    a = np.array(rows)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"road CSV {where}: values must be finite")
    if not np.all(np.diff(a[:, 0]) > 0):
        bad = int(np.argmin(np.diff(a[:, 0]) > 0)) + 2
        raise ValueError(f"road CSV {where}: x must increase strictly (row {bad})")
    return RoadProfile(name=f"csv:{name}", xi=a[:, 0], h=a[:, 1])


def thesis_y_con(speed_rad_s: float) -> RoadProfile:
    """The thesis's ``y_con_func.m`` road (appendix A), as an offset from first touch.

    y_con = 0.5 t + 0.1 t sin(40 (x + 0.25 Ω t)) − 0.3 for t ≤ 0.1 s, then
    0.05 + 0.01 sin(40 (x + 0.25 Ω t)) − 0.3: the road rises 5 cm in 0.1 s with a growing sine
    of wavenumber 40 rad/m travelling at 0.25 Ω m/s. The −0.3 m (the ring radius) is the level
    of first touch, so the offset is y_con + 0.3.
    """
    om = float(speed_rad_s)

    def f(x, t, v):
        wave = np.sin(40.0 * (x + 0.25 * om * t))
        if t <= 0.1:
            return 0.5 * t + 0.1 * t * wave
        return 0.05 + 0.01 * wave

    return RoadProfile(name="thesis-y-con", func=f)


def _seed(text: str) -> int:
    """The ``seed`` option of an iso8608 road: an integer in [0, 2**63)."""
    try:
        seed = int(text)
    except ValueError:
        raise ValueError(f"road option seed = {text!r} must be an integer in [0, 2**63)") from None
    if not 0 <= seed < 2**63:
        raise ValueError(f"road option seed = {text!r} must be an integer in [0, 2**63)")
    return seed


def parse_road(spec: str, *, speed_rad_s: float = 0.0) -> RoadProfile:
    """A profile from a CLI spec: ``flat``, ``sine:amp=1e-3,wavelength=0.1``,
    ``cleat:height=0.01,length=0.02``, ``iso8608:class=C,seed=1``, ``csv:PATH``, ``thesis``."""
    kind, _, rest = spec.partition(":")
    kind = kind.strip().lower()
    if kind == "csv":
        return profile_from_csv(rest)
    opts: dict[str, str] = {}
    for part in filter(None, (p.strip() for p in rest.split(","))):
        key, eq, val = part.partition("=")
        if not eq:
            raise ValueError(f"road option {part!r} must be key=value")
        opts[key.strip().lower()] = val.strip()

    def num(key, default=None):
        if key not in opts:
            if default is None:
                raise ValueError(f"road {kind!r} needs {key}=...")
            return default
        text = opts.pop(key)
        try:
            return float(text)
        except ValueError:
            raise ValueError(f"road option {key} = {text!r} must be a number") from None

    if kind == "flat":
        prof = flat()
    elif kind == "sine":
        prof = sine(num("amp"), num("wavelength"))
    elif kind == "cleat":
        prof = cleat(num("height"), num("length"))
    elif kind == "iso8608":
        cls = opts.pop("class", "C")
        psd = num("psd", 0.0) or None
        prof = iso8608(cls, psd=psd, seed=_seed(opts.pop("seed", "0")), length=num("length", 200.0))
    elif kind in ("thesis", "thesis-y-con"):
        prof = thesis_y_con(speed_rad_s)
    else:
        raise ValueError(f"road {kind!r} must be flat, sine, cleat, iso8608, csv:PATH or thesis")
    if opts:
        raise ValueError(f"road {kind!r}: unknown option(s) {', '.join(sorted(opts))}")
    return prof
