"""The explorer's state: what the user asked for, and the one worker that computes it.

GUI callbacks never compute: they record the new value in a :class:`Params` (physics inputs) or a
:class:`ViewState` (how the result is shown) and return. A single :class:`Worker` thread takes the
*newest* request from a :class:`RequestSlot` (older pending requests are dropped: the slot holds
one), computes it in stages, and between stages asks its :class:`Check` whether a newer request
has arrived, in which case it abandons the stale one (:class:`Superseded`) and starts on the newest.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

log = logging.getLogger(__name__)

__all__ = [
    "PARAM_FIELDS",
    "TRANSIENT_FIELDS",
    "VIEW_FIELDS",
    "Check",
    "Field",
    "InputError",
    "Params",
    "RequestSlot",
    "Superseded",
    "ViewState",
    "Worker",
    "validate",
]

FRF_KINDS = ("mobility", "receptance", "accelerance")
FRF_DIRECTIONS = ("radial", "tangential")
COLOUR_KINDS = ("instantaneous", "amplitude")


class InputError(ValueError):
    """A GUI value outside its control's range; the message names the control and the range.

    Attributes
    ----------
    field : str
        The :class:`Params` / :class:`ViewState` attribute that was refused.
    """

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class Field:
    """One GUI input: the attribute it sets, the control's label and the admissible values.

    The GUI widgets are built from these ranges and every value that arrives over the websocket
    is checked against them (:func:`validate`) before it reaches the state.

    Attributes
    ----------
    name : str
        Attribute of :class:`Params` or :class:`ViewState`.
    label : str
        The control's label in the GUI (named in the refusal message).
    lo, hi : float or None
        Closed range [lo, hi] of a number (GUI units); None for a choice or a flag.
    unit : str
        Unit shown in the message.
    integer : bool
        The value must be a whole number.
    optional : bool
        None is admissible (the model's default).
    choices : tuple of str, optional
        The admissible strings of a choice (the model's list is checked by the app).
    flag : bool
        A boolean.
    """

    name: str
    label: str
    lo: float | None = None
    hi: float | None = None
    unit: str = ""
    integer: bool = False
    optional: bool = False
    choices: tuple[str, ...] | None = None
    flag: bool = False

    def range_text(self) -> str:
        if self.flag:
            return "on or off"
        if self.choices is not None:
            return "one of " + ", ".join(self.choices)
        kind = "a whole number" if self.integer else "a finite number"
        unit = f" {self.unit}" if self.unit else ""
        return f"{kind} in [{self.lo:g}, {self.hi:g}]{unit}"

    def check(self, value):
        """The value if admissible (ints made int); raises :class:`InputError` otherwise."""
        if value is None and self.optional:
            return None
        bad = InputError(
            self.name, f"{self.label} = {value!r} refused: must be {self.range_text()}"
        )
        if self.flag:
            if not isinstance(value, bool):
                raise bad
            return value
        if self.choices is not None:
            if not isinstance(value, str) or value not in self.choices:
                raise bad
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad
        v = float(value)
        if not math.isfinite(v) or not (self.lo <= v <= self.hi):
            raise bad
        if self.integer:
            if v != round(v):
                raise bad
            return round(v)
        return v


PARAM_FIELDS: tuple[Field, ...] = (
    Field("speed_kmh", "Speed (km/h)", 0.0, 200.0, "km/h"),
    Field("load_n", "Load (N)", 0.0, 6000.0, "N"),
    Field("pressure_kpa", "Pressure (kPa)", 0.0, 600.0, "kPa", optional=True),
    Field("damping_pct", "Damping ζ (%)", 0.0, 10.0, "%"),
    Field("n_modes", "Modes", 12, 120, integer=True),
    Field("block_length_m", "Block length λ (m)", 0.002, 0.5, "m"),
    Field("cavity_radius_m", "Cavity mean radius (m)", 0.01, 5.0, "m", optional=True),
    Field("frf_kind", "FRF kind", choices=FRF_KINDS),
    Field("max_speed_kmh", "Campbell top speed (km/h)", 10.0, 400.0, "km/h"),
    Field("centrifugal", "Centrifugal prestress", flag=True),
    Field("campbell_fmax_hz", "Campbell top frequency (Hz, 0 = auto)", 0.0, 5000.0, "Hz"),
    Field("frf_drive_deg", "FRF drive point β (°)", -180.0, 180.0, "°"),
    Field("frf_response_deg", "FRF response point β (°)", -180.0, 180.0, "°"),
    Field("frf_direction", "FRF direction", choices=FRF_DIRECTIONS),
)
"""Every physics input of the GUI with its admissible range (the model is checked by the app
against its catalogue of shipped, uploaded and user-directory presets)."""

VIEW_FIELDS: tuple[Field, ...] = (
    Field("amplitude_pct", "Amplitude (% of R)", 0.0, 15.0, "%"),
    Field("rate_hz", "Rate (cycles/s)", 0.1, 2.0, "cycles/s"),
    Field("mode_index", "Mode", 0, 10_000, integer=True),
    Field("colour_by", "Colour by", choices=COLOUR_KINDS),
    Field("playing", "Play", flag=True),
    Field("cycles", "Cycles", 1, 10, integer=True),
)
"""The animation's inputs and their admissible ranges."""

TRANSIENT_FIELDS: tuple[Field, ...] = (
    Field("sine_amp", "Amplitude (mm)", 0.0, 50.0, "mm"),
    Field("sine_wl", "Wavelength (m)", 0.005, 20.0, "m"),
    Field("cleat_h", "Cleat height (mm)", 0.0, 50.0, "mm"),
    Field("cleat_l", "Cleat length (mm)", 1.0, 500.0, "mm"),
    Field("iso_seed", "Seed", 0, 1_000_000, integer=True),
    Field("duration", "Duration (s)", 0.001, 10.0, "s"),
    Field("dt_ms", "Time step (ms)", 0.001, 2.0, "ms"),
    Field("rate", "Rate (× real time)", 0.01, 1.0),
    Field("exaggeration", "Exaggeration ×", 1.0, 10_000.0),
    Field("time_ms", "Time (ms)", 0.0, 1e7, "ms"),
)
"""The transient panel's numeric inputs and their admissible ranges (the road and ISO class
choices are checked against their lists by the panel)."""


def validate(changes: dict, fields: tuple[Field, ...]) -> dict:
    """Check every value of ``changes`` against its :class:`Field`; the checked values.

    Raises
    ------
    InputError
        For the first value outside its control's range (nothing is applied then).
    KeyError
        For a name that is not a field (a programming error, not user input).
    """
    table = {f.name: f for f in fields}
    return {k: table[k].check(v) for k, v in changes.items()}


@dataclass(frozen=True)
class Params:
    """Physics inputs of one explorer state (GUI units at the edge: km/h, N, kPa, %).

    Attributes
    ----------
    model : str
        Catalogue name of the model (:class:`tyremodal.explorer.gui.userfiles.Catalogue`): a shipped
        preset (``tyre-ring``), an upload (``upload: NAME``), a ``--user-dir`` file (``dir: NAME``)
        or the operator's command-line file (``file: NAME``); never a path from a client.
    speed_kmh : float
        Rolling speed v (km/h); Ω = v / R_e with R_e = R − δ/3 the effective rolling radius
        (``tyremodal.solver.rolling.speed``).
    load_n : float
        Vertical hub load F (N); 0 is the inflated, unloaded tyre.
    pressure_kpa : float or None
        Inflation pressure (kPa); None keeps the preset's.
    damping_pct : float
        Uniform modal damping ratio ζ (%).
    n_modes : int
        Modes of the basis (rigid-body modes included; the rotating model drops them).
    block_length_m : float
        Tread block length λ (m) of the tread-impact marker f = v / λ.
    cavity_radius_m : float or None
        Mean cavity radius (m) of the cavity-resonance marker f = c / (2π r); None: model default.
    frf_kind : str
        "receptance", "mobility" or "accelerance".
    max_speed_kmh : float
        Top of the Campbell diagram's speed grid (km/h).
    centrifugal : bool
        Add the centrifugal prestress stiffness Ω² ΦᵀK_σΦ of the spinning tyre to the rotating
        model (off: the thesis's spin-softening model, unstable for a free ring near 45 km/h).
    campbell_fmax_hz : float
        Top of the Campbell diagram's frequency axis (Hz); 0: automatic.
    frf_drive_deg, frf_response_deg : float
        Angles β (°, axle-fixed, −90° = the contact patch) of the FRF's drive and response
        tread points.
    frf_direction : str
        "radial" or "tangential": direction of the force and of the response.
    """

    model: str = "tyre-ring"
    speed_kmh: float = 60.0
    load_n: float = 0.0
    pressure_kpa: float | None = None
    damping_pct: float = 2.0
    n_modes: int = 40
    block_length_m: float = 0.03
    cavity_radius_m: float | None = None
    frf_kind: str = "mobility"
    max_speed_kmh: float = 200.0
    centrifugal: bool = True
    campbell_fmax_hz: float = 0.0
    frf_drive_deg: float = -90.0
    frf_response_deg: float = -90.0
    frf_direction: str = "radial"

    def replace(self, **changes) -> Params:
        return dataclasses.replace(self, **changes)

    def basis_key(self) -> tuple:
        """Inputs that select the modal basis (a change means a new eigen-solution)."""
        return (self.model, int(self.n_modes), round(float(self.load_n), 6), self.pressure_kpa)


class Superseded(Exception):
    """Raised inside the worker when a newer request makes the current one stale."""


class RequestSlot:
    """A one-element mailbox: ``submit`` overwrites, ``take`` empties it (coalescing).

    Every submission gets a generation number; a computation started for generation g is stale
    as soon as a submission with a larger generation exists.
    """

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._pending: Params | None = None
        self._generation = 0
        self._closed = False
        self.submitted = 0

    @property
    def generation(self) -> int:
        with self._cond:
            return self._generation

    def submit(self, params: Params) -> int:
        with self._cond:
            self._generation += 1
            self.submitted += 1
            self._pending = params
            self._cond.notify_all()
            return self._generation

    def take(self, timeout: float | None = None) -> tuple[int, Params] | None:
        """The newest pending request (and its generation); None when closed or timed out."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            while self._pending is None and not self._closed:
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return None
                self._cond.wait(remaining)
            if self._closed:
                return None
            p, self._pending = self._pending, None
            return self._generation, p

    def peek(self) -> Params | None:
        """The pending request, if any (not taken)."""
        with self._cond:
            return self._pending

    def newer_than(self, generation: int) -> bool:
        with self._cond:
            return self._generation > generation or self._closed

    def wait_newer(self, generation: int, timeout: float) -> bool:
        """Wait up to ``timeout`` s for a request newer than ``generation``; True if one came."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while self._generation <= generation and not self._closed:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._cond.wait(remaining)
            return True

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()


@dataclass
class Check:
    """Handed to every compute stage: ``check()`` raises :class:`Superseded` when stale."""

    slot: RequestSlot
    generation: int
    cancel_event: threading.Event | None = None

    def stale(self) -> bool:
        return self.slot.newer_than(self.generation) or (
            self.cancel_event is not None and self.cancel_event.is_set()
        )

    def __call__(self) -> None:
        if self.stale():
            raise Superseded()

    def cancelled(self) -> bool:
        return self.cancel_event is not None and self.cancel_event.is_set()

    def basis_stale(self, key: tuple) -> bool:
        """True when the basis being computed is no longer wanted: cancelled, or the newest
        request needs another basis (a newer request for the same basis lets it finish)."""
        if self.cancelled():
            return True
        if not self.slot.newer_than(self.generation):
            return False
        pending = self.slot.peek()
        return pending is None or pending.basis_key() != key


class Worker(threading.Thread):
    """The one thread that computes: newest request first, stale ones dropped.

    Parameters
    ----------
    slot : RequestSlot
    compute : callable
        ``compute(params, check)``; it calls ``check()`` between stages.
    on_error : callable, optional
        ``on_error(params, exc)`` for an exception other than :class:`Superseded`; the worker
        keeps running (the server never dies of a bad request).
    """

    def __init__(
        self,
        slot: RequestSlot,
        compute: Callable[[Params, Check], None],
        *,
        on_error: Callable[[Params, BaseException], None] | None = None,
        cancel_event: threading.Event | None = None,
    ) -> None:
        super().__init__(name="tyremodal-explorer-worker", daemon=True)
        self.slot = slot
        self.compute = compute
        self.on_error = on_error
        self.cancel_event = cancel_event
        self.started_count = 0
        self.completed_count = 0
        self.superseded_count = 0
        self.failed_count = 0
        self.completed_params: list[Params] = []
        self._done = threading.Condition()
        self._finished_generation = 0

    def run(self) -> None:
        while True:
            item = self.slot.take()
            if item is None:
                return
            generation, params = item
            self.started_count += 1
            if self.cancel_event is not None:
                self.cancel_event.clear()
            try:
                self.compute(params, Check(self.slot, generation, self.cancel_event))
            except Superseded:
                self.superseded_count += 1
            except Exception as exc:  # shown in the GUI; the worker survives
                self.failed_count += 1
                log.warning("explorer request failed: %s", exc, exc_info=log.isEnabledFor(10))
                if self.on_error is not None:
                    try:
                        self.on_error(params, exc)
                    except Exception:  # pragma: no cover - defensive
                        log.exception("error handler failed")
            else:
                self.completed_count += 1
                self.completed_params.append(params)
            finally:
                with self._done:
                    self._finished_generation = generation
                    self._done.notify_all()

    def wait_idle(self, timeout: float = 30.0) -> bool:
        """Block until every request submitted so far has been finished (or dropped)."""
        deadline = time.monotonic() + timeout
        with self._done:
            while self._finished_generation < self.slot.generation:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._done.wait(min(remaining, 0.05))
        return True

    def stop(self) -> None:
        self.slot.close()


@dataclass
class ViewState:
    """How the current result is shown; read by the animation loop, never recomputes physics.

    Attributes
    ----------
    mode_index : int
        Selected complex mode (index into the current ComplexModes, ascending frequency).
    amplitude_pct : float
        Largest modal displacement of the animation as % of the tread radius.
    playing : bool
    rate_hz : float
        Animation cycles per wall-clock second (the animation is slowed to be seen).
    colour_by : str
        "instantaneous" (|u(t)|) or "amplitude" (|shape|, the envelope).
    cycles : int
        Cycles of the selected mode in a downloaded recording.
    """

    mode_index: int = 0
    amplitude_pct: float = 4.0
    playing: bool = True
    rate_hz: float = 0.5
    colour_by: str = "instantaneous"
    cycles: int = 3
    version: int = 0
    lock: threading.Lock = dataclasses.field(default_factory=threading.Lock, repr=False)

    def update(self, **changes) -> None:
        with self.lock:
            for k, v in changes.items():
                setattr(self, k, v)
            self.version += 1

    def snapshot(self) -> ViewState:
        with self.lock:
            return dataclasses.replace(self, lock=threading.Lock())
