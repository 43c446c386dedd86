"""The explorer's reduced path for tori: a load change answered by the parametric reduced model.

On a torus preset a load change would otherwise rebuild the loaded state and its modes (about a
minute of CPU on ``seed-torus``). :class:`ReducedSource` keeps, per preset (pressure included) and
mode count, the offline stage of :mod:`tyremodal.solver.eigen.reduced` (sample loads 0 …
:data:`REDUCED_MAX_LOAD` N), computed once in a child process that fills the disk cache (so that
it can be cancelled, and its progress shown), and answers each new load by the online stage
(:func:`tyremodal.solver.eigen.reduced.reduced_basis`) on the worker thread.

Every answer carries its error indicators (static and eigen-residuals of the full operators) and
whether they are within their limits; the GUI shows them
(:mod:`tyremodal.explorer.gui.panels.reduced`) and offers the exact solve, after which
:meth:`ReducedSource.request_exact` sends that basis key through the full solve instead.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import threading
import time
from collections import OrderedDict
from collections.abc import Callable

from tyremodal.solver.eigen.reduced import ReducedAnswer, ReducedModel, build_reduced, reduced_basis

from .child import run_child

__all__ = ["REDUCED_MAX_LOAD", "SAMPLE_MARGIN", "ReducedSource"]

REDUCED_MAX_LOAD = 4500.0
"""Largest sample load of the explorer's reduced models (N), as the CLI's ``--reduced``; a larger
load goes through the full solve."""

SAMPLE_MARGIN = 20
"""Modes per sample beyond the requested count (the top of a Ritz spectrum is least accurate)."""

Progress = Callable[[float | None, str], None]


def _reduced_child(spec: dict) -> None:  # pragma: no cover - runs in the child process
    """Child process body: build the offline stage into the disk cache; JSON lines on stdout
    (``{"progress": …}`` per sample, then ``{"status": …}``)."""
    try:
        from tyremodal.solver.presets import RingPreset, TorusPreset

        cls = {"ring": RingPreset, "torus": TorusPreset}[spec["kind"]]
        preset = cls(**spec["preset"])  # exactly the parent's preset: the same cache key
        build_reduced(
            preset,
            max_load=spec["max_load"],
            samples=spec["samples"],
            n_modes=spec["n_modes"],
            progress=lambda msg: print(json.dumps({"progress": msg}), flush=True),
        )
        print(json.dumps({"status": "ok"}), flush=True)
    except Exception as exc:
        print(
            json.dumps({"status": "error", "message": f"{type(exc).__name__}: {exc}"}), flush=True
        )


class ReducedSource:
    """Reduced models of the explorer's torus presets and their online answers.

    Parameters
    ----------
    kinds : tuple of str
        Preset kinds whose loaded bases come from the reduced model.
    max_load : float
        Largest sample load (N); loads above it, and load 0, take the full solve.
    samples : int
        Sample loads of the offline stage.
    in_child : bool
        Build the offline stage in a child process (cancellable; the parent then reads it from
        the disk cache). False builds it on the calling thread (tests).
    max_models : int
        Offline stages kept in memory.
    """

    def __init__(
        self,
        *,
        kinds: tuple[str, ...] = ("torus",),
        max_load: float = REDUCED_MAX_LOAD,
        samples: int = 4,
        in_child: bool = True,
        max_models: int = 2,
    ) -> None:
        self.kinds = kinds
        self.max_load = float(max_load)
        self.samples = int(samples)
        self.in_child = in_child
        self._max_models = max_models
        self._models: OrderedDict[tuple, ReducedModel] = OrderedDict()
        self._exact: set[tuple] = set()
        self._lock = threading.Lock()
        self.answers = 0  # online answers given
        self.child: subprocess.Popen | None = None

    def applies(self, preset, load: float | None, basis_key: tuple) -> bool:
        """Whether a request's basis comes from the reduced model: a loaded preset of one of
        :attr:`kinds` within the sampled loads, unless the exact solve was asked for."""
        if preset.kind not in self.kinds or load is None or not 0.0 < load <= self.max_load:
            return False
        with self._lock:
            return basis_key not in self._exact

    def request_exact(self, basis_key: tuple) -> None:
        """From now on the basis of ``basis_key`` is the full solve (the GUI's exact button)."""
        with self._lock:
            self._exact.add(basis_key)

    def is_exact_requested(self, basis_key: tuple) -> bool:
        with self._lock:
            return basis_key in self._exact

    def answer(
        self, preset, *, n_modes: int, load: float, check, progress: Progress
    ) -> ReducedAnswer:
        """The online answer at ``load`` (N) for ``preset``, its offline stage built first if
        needed (``check()`` raises when the request goes stale)."""
        rm = self.model(preset, n_modes=n_modes, check=check, progress=progress)
        check()
        progress(None, f"reduced model of {preset.name}: online answer at {load:g} N")
        ans = reduced_basis(rm, load=load, n_modes=n_modes)
        self.answers += 1
        return ans

    def model(self, preset, *, n_modes: int, check, progress: Progress) -> ReducedModel:
        """The offline stage of ``preset`` for ``n_modes`` online modes (memory, disk or built)."""
        key = (repr(preset), int(n_modes))
        with self._lock:
            if key in self._models:
                self._models.move_to_end(key)
                return self._models[key]
        spec = {
            "kind": preset.kind,
            "preset": dataclasses.asdict(preset),
            "max_load": self.max_load,
            "samples": self.samples,
            "n_modes": int(n_modes) + SAMPLE_MARGIN,
        }
        if self.in_child:
            self._build_in_child(spec, preset.name, check, progress)
        progress(None, f"reduced model of {preset.name}: reading the offline stage")
        rm = build_reduced(
            preset,
            max_load=self.max_load,
            samples=self.samples,
            n_modes=spec["n_modes"],
            progress=lambda msg: progress(None, f"reduced model of {preset.name} (offline): {msg}"),
        )
        with self._lock:
            self._models[key] = rm
            while len(self._models) > self._max_models:
                self._models.popitem(last=False)
        return rm

    def _build_in_child(self, spec: dict, name: str, check, progress: Progress) -> None:
        """Run the offline stage in a child process (it fills the disk cache; a cache hit there
        returns at once), showing its progress; terminate it when the request goes stale."""
        t0 = time.monotonic()

        def on_poll(lines: list[str]) -> None:
            check()
            last = next(
                (json.loads(x)["progress"] for x in reversed(lines) if x.startswith('{"progress"')),
                "starting",
            )
            progress(
                None,
                f"offline stage of the reduced model of {name} (once, then cached): {last}, "
                f"{time.monotonic() - t0:.0f} s (Cancel stops it)",
            )

        run_child(
            "tyremodal.explorer.gui.reduced:_reduced_child",
            spec,
            on_poll=on_poll,
            what="the offline stage",
            owner=self,
        )
