"""Point forces on the tyre: fixed in space or fixed to the material, with time signals.

A force fixed in space acts at one tread node in a fixed direction. A force fixed to the material
rotates with the tyre: in the axle frame its point of application moves at β(t) = β₀ + Ωt and its
direction (radial, tangential or axial at that point) turns with it; it is shared linearly between
the two tread nodes around β(t).

Signals (N): sine, swept sine (linear chirp), band-limited noise (seeded), impulse (half-sine).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..eigen.modes import ModalBasis

__all__ = ["PointForce", "band_noise", "half_sine_impulse", "sine_signal", "swept_sine"]


def sine_signal(amplitude: float, frequency_hz: float, *, phase: float = 0.0):
    """F(t) = A cos(2π f t + φ)."""
    w = 2 * np.pi * frequency_hz
    return lambda t: amplitude * np.cos(w * t + phase)


def swept_sine(amplitude: float, f0: float, f1: float, duration: float):
    """Linear chirp from f0 to f1 Hz over ``duration`` s."""
    if not (duration > 0 and f0 >= 0 and f1 >= 0):
        raise ValueError("swept sine needs duration > 0 and non-negative frequencies")
    rate = (f1 - f0) / duration
    return lambda t: amplitude * np.sin(2 * np.pi * (f0 * t + 0.5 * rate * t**2))


def half_sine_impulse(amplitude: float, width: float, *, start: float = 0.0):
    """A half-sine pulse of peak ``amplitude`` N and ``width`` s starting at ``start``."""
    if not width > 0:
        raise ValueError("impulse width must be > 0 s")

    def f(t):
        s = (t - start) / width
        return amplitude * np.sin(np.pi * s) if 0.0 <= s <= 1.0 else 0.0

    return f


def band_noise(rms: float, f_lo: float, f_hi: float, duration: float, *, dt: float, seed: int = 0):
    """Band-limited Gaussian noise (flat spectrum between f_lo and f_hi Hz), linear between samples.

    Returns the signal and its sample grid (for spectra).
    """
    n = int(np.ceil(duration / dt)) + 2
    rng = np.random.default_rng(seed)
    spec = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, dt)
    spec[(f < f_lo) | (f > f_hi)] = 0.0
    x = np.fft.irfft(spec, n)
    x *= rms / max(x.std(), 1e-300)
    t = np.arange(n) * dt

    def sig(tt):
        return float(np.interp(tt, t, x))

    sig.samples = (t, x)  # type: ignore[attr-defined]
    return sig


@dataclass(frozen=True, kw_only=True)
class PointForce:
    """A point force on the tread.

    Attributes
    ----------
    beta : float
        Angle of application at t = 0 (rad); -π/2 is the contact patch centre.
    direction : {"radial", "tangential", "axial", "x", "y", "z"}
        Direction; cylindrical directions at the current point of application.
    signal : callable
        F(t) in N.
    fixed_to : {"space", "material"}
        Fixed in the axle frame, or rotating with the tyre.
    """

    beta: float
    direction: str = "radial"
    signal: object = None
    fixed_to: str = "space"

    def __post_init__(self):
        if self.fixed_to not in ("space", "material"):
            raise ValueError(f"fixed_to = {self.fixed_to!r} must be 'space' or 'material'")
        if self.signal is None or not callable(self.signal):
            raise ValueError("a point force needs a callable signal F(t) in N")

    def distribution(self, basis: ModalBasis, t: float, speed: float) -> np.ndarray:
        """The force's DOF-space vector per unit signal at time t (ndof,)."""
        from ..rolling.frf import probe

        beta = self.beta + (speed * t if self.fixed_to == "material" else 0.0)
        tb = basis.tread_beta
        d = np.angle(np.exp(1j * (tb - beta)))
        if self.fixed_to == "space":
            j = int(np.argmin(np.abs(d)))
            return probe(basis, int(basis.tread_nodes[j]), self.direction)
        # share between the two neighbours on the (sorted, periodic) tread line
        j0 = int(np.searchsorted(tb, np.mod(beta, 2 * np.pi)) - 1) % tb.size
        j1 = (j0 + 1) % tb.size
        span = np.mod(tb[j1] - tb[j0], 2 * np.pi)
        w1 = np.mod(np.mod(beta, 2 * np.pi) - tb[j0], 2 * np.pi) / span
        out = (1 - w1) * probe(basis, int(basis.tread_nodes[j0]), self.direction)
        out += w1 * probe(basis, int(basis.tread_nodes[j1]), self.direction)
        if self.direction in ("radial", "tangential"):  # turn to the direction at β itself
            c, s = np.cos(beta), np.sin(beta)
            vec = np.array([c, s]) if self.direction == "radial" else np.array([-s, c])
            dim = basis.dim
            for j, w in ((j0, 1 - w1), (j1, w1)):
                node = int(basis.tread_nodes[j])
                out[dim * node : dim * node + 2] = w * vec
        return out
