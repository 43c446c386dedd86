"""The consistent spinning states of a slow model (the torus), computed in the background.

A torus's spinning state takes minutes (a nonlinear solve and an eigen-solve each, a few states
per ladder), too long for the explorer's one worker thread. :class:`BackgroundStates` runs
:func:`tyremodal.solver.pipeline.spinning_states` in a cancellable child process
(:func:`tyremodal.explorer.gui.child.run_child`) that fills the disk cache, on a thread of its
own, while the worker keeps showing the linear Ω²K_σ model and the status line says so. When the
child is done, ``on_change(True)`` tells the app to recompute the shown request; the worker then
loads the states from the disk cache in seconds and uses them without the user choosing anything.
"""

from __future__ import annotations

import atexit
import json
import logging
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field

from tyremodal.solver.pipeline import spinning_states

from .child import run_child

__all__ = ["BackgroundStates", "StatesJob"]

log = logging.getLogger(__name__)

NOTIFY_SECONDS = 2.0
"""Least interval between two progress notifications (``on_change(False)``)."""


_RUNNERS: weakref.WeakSet = weakref.WeakSet()
"""Every :class:`BackgroundStates`: their children end with the explorer's process."""


@atexit.register
def _end_children() -> None:
    for runner in list(_RUNNERS):
        child = runner.child
        if child is not None and child.poll() is None:
            child.terminate()


class _Stopped(Exception):
    """The job was cancelled or replaced (raised in the child's poll to terminate it)."""


@dataclass
class StatesJob:
    """One background computation of the states of one request.

    Attributes
    ----------
    key : tuple
        What the states depend on (basis key and top speed), see :meth:`BackgroundStates.key`.
    spec : dict
        The child's input (the preset as a dict, modes, pressure, top speed).
    started : float
        ``time.monotonic()`` at the start.
    states_done : int
        Ladder bases the child has finished (rest state included).
    last_speed : float or None
        Ω (rad/s) of the last finished basis.
    status : {"running", "ready", "failed", "cancelled"}
    message : str
        Why it failed.
    """

    key: tuple
    spec: dict
    started: float = field(default_factory=time.monotonic)
    states_done: int = 0
    last_speed: float | None = None
    status: str = "running"
    message: str = ""
    cancel: threading.Event = field(default_factory=threading.Event)

    def text(self) -> str:
        """One short phrase for the status line."""
        if self.status == "ready":
            return "consistent spinning states ready"
        if self.status == "failed":
            return f"consistent spinning states failed: {self.message}"
        if self.status == "cancelled":
            return "consistent spinning states cancelled"
        seconds = time.monotonic() - self.started
        at = "" if self.last_speed is None else f", last at Ω = {self.last_speed:.1f} rad/s"
        return (
            f"consistent spinning states computing in the background "
            f"({self.states_done} done{at}, {seconds:.0f} s)"
        )


class BackgroundStates:
    """At most one background job at a time; a new key replaces (terminates) the running one.

    Parameters
    ----------
    on_change : callable, optional
        ``on_change(ready)``: ``True`` once when a job's states are on disk (recompute the shown
        request), ``False`` for progress (at most every :data:`NOTIFY_SECONDS`) and failures.
    """

    def __init__(self, on_change: Callable[[bool], None] | None = None) -> None:
        self.on_change = on_change
        self._lock = threading.Lock()
        self._job: StatesJob | None = None
        self._done: dict[tuple, StatesJob] = {}
        self.child = None  # the running child process (run_child sets it)
        _RUNNERS.add(self)

    @staticmethod
    def key(basis_key: tuple, top_speed: float) -> tuple:
        """The job key: the request's basis key and the top speed (rad/s, to 1e-6)."""
        return (*basis_key, round(float(top_speed), 6))

    @staticmethod
    def _covers(have: tuple, key: tuple) -> bool:
        """A job of ``have`` serves ``key``: the same basis, a top speed at least as high."""
        return have[:-1] == key[:-1] and have[-1] >= key[-1]

    def job(self, key: tuple) -> StatesJob | None:
        """The job serving ``key`` (running or finished; the highest top speed), or None."""
        with self._lock:
            if self._job is not None and self._covers(self._job.key, key):
                return self._job
            done = [j for k, j in self._done.items() if self._covers(k, key)]
            return max(done, key=lambda j: j.key[-1]) if done else None

    def ready(self, key: tuple) -> bool:
        """The states of ``key`` (or of a higher top speed) are on disk."""
        with self._lock:
            return any(self._covers(k, key) and j.status == "ready" for k, j in self._done.items())

    def request(self, key: tuple, spec: dict) -> StatesJob:
        """The job serving ``key``: running, finished, or started now. A new job replaces
        (terminates) a running one of another basis or a lower top speed; its finished bases
        stay in the disk cache, and the ladder's speeds do not depend on the top speed, so the
        new one continues where it stopped. A failed job is not restarted (its message stays in
        the status line); a cancelled one is.
        """
        with self._lock:
            if self._job is not None and self._covers(self._job.key, key):
                return self._job
            for k, have in self._done.items():
                if self._covers(k, key) and have.status in ("ready", "failed"):
                    return have
            if self._job is not None:
                self._job.cancel.set()
            job = StatesJob(key=key, spec=spec)
            self._job = job
        threading.Thread(
            target=self._run, args=(job,), name="tyremodal-spin-states", daemon=True
        ).start()
        return job

    def cancel(self) -> None:
        """Stop the running job (its child is terminated within a poll interval)."""
        with self._lock:
            if self._job is not None:
                self._job.cancel.set()

    def _run(self, job: StatesJob) -> None:
        last, seen = [0.0], [0]

        def on_poll(lines: list[str]) -> None:
            if job.cancel.is_set():
                raise _Stopped()
            new, seen[0] = lines[seen[0] :], len(lines)
            for line in new:
                try:
                    msg = json.loads(line)
                except ValueError:
                    continue
                if isinstance(msg, dict) and "state_speed" in msg:
                    job.states_done += 1
                    job.last_speed = float(msg["state_speed"])
            now = time.monotonic()
            if now - last[0] >= NOTIFY_SECONDS:
                last[0] = now
                self._notify(False)

        try:
            run_child(
                "tyremodal.explorer.gui.spin_states:states_child",
                job.spec,
                on_poll=on_poll,
                what="the spinning states",
                owner=self,
            )
        except _Stopped:
            job.status = "cancelled"
        except RuntimeError as exc:  # the child's own message
            job.status, job.message = "failed", str(exc)
            log.warning("spinning states failed: %s", exc)
        else:
            job.status = "ready"
        with self._lock:
            if self._job is job:
                self._job = None
            self._done[job.key] = job
        if job.status != "cancelled":
            self._notify(job.status == "ready")

    def _notify(self, ready: bool) -> None:
        if self.on_change is None:
            return
        try:
            self.on_change(ready)
        except Exception:  # the GUI's hook must not kill the job thread
            log.exception("spinning states notification failed")


def states_child(spec: dict) -> None:  # pragma: no cover - runs in the child process
    """Child process body: the ladder of spinning states into the disk cache, one JSON line per
    finished basis (``{"state_speed": Ω}``), then the status line."""
    try:
        from tyremodal.solver.presets import RingPreset, TorusPreset

        cls = {"ring": RingPreset, "torus": TorusPreset}[spec["kind"]]
        preset = cls(**spec["preset"])  # exactly the parent's preset: the same cache keys

        def progress(speed: float) -> None:
            print(json.dumps({"state_speed": speed}), flush=True)

        spinning_states(
            preset,
            top_speed=spec["top_speed"],
            n_modes=spec["n_modes"],
            pressure=spec["pressure"],
            progress=progress,
        )
        print(json.dumps({"status": "ok"}), flush=True)
    except Exception as exc:
        print(
            json.dumps({"status": "error", "message": f"{type(exc).__name__}: {exc}"}), flush=True
        )
