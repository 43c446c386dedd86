"""Solver work in a child process that the GUI can cancel.

A plain ``python -c`` child (not multiprocessing): it does not re-import the caller's main
module, and it can be killed at any point without harm (the cache writes are atomic). The child
gets a JSON spec in ``argv[1]``, prints JSON lines (progress lines of its own, then one
``{"status": "ok"}`` or ``{"status": "error", "message": …}``), and the parent polls it every
0.25 s, terminating it when ``on_poll`` raises (a stale or cancelled request).
"""

from __future__ import annotations

import contextlib
import json
import subprocess
import sys
import threading
from collections.abc import Callable
from typing import Any

__all__ = ["run_child"]

POLL_SECONDS = 0.25


def run_child(
    target: str,
    spec: dict,
    *,
    on_poll: Callable[[list[str]], None],
    what: str,
    owner: Any = None,
) -> dict:
    """Run ``target`` (``"package.module:function"``, called with ``spec``) in a child process.

    Parameters
    ----------
    target : str
        The child's entry point, ``"module:function"``.
    spec : dict
        Its JSON-serialisable input.
    on_poll : callable
        Called every 0.25 s with the child's stdout lines so far; it reports progress and may
        raise (e.g. ``Superseded``) to stop the child, which is then terminated.
    what : str
        What the child does, for the error message of a child that ends without a status.
    owner : object, optional
        Gets the running process as ``owner.child`` (its Cancel terminates it).

    Returns
    -------
    dict
        The child's last status line (``{"status": "ok", …}``).

    Raises
    ------
    RuntimeError
        The child's own message, else its last stderr line, else its exit code.
    """
    module, function = target.split(":")
    code = f"import json, sys; from {module} import {function}; {function}(json.loads(sys.argv[1]))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, json.dumps(spec)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    if owner is not None:
        owner.child = proc
    lines: list[str] = []
    errors: list[str] = []
    readers = [
        threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True),
        threading.Thread(target=lambda: errors.extend(proc.stderr), daemon=True),
    ]
    for r in readers:
        r.start()
    try:
        while proc.poll() is None:
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(POLL_SECONDS)
            on_poll(lines)
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:  # pragma: no cover - defensive
                proc.kill()
                proc.wait()
    for r in readers:
        r.join(5)
    report: dict = {}
    for line in reversed(lines):
        with contextlib.suppress(ValueError):
            candidate = json.loads(line)
            if isinstance(candidate, dict) and "status" in candidate:
                report = candidate
                break
    if report.get("status") != "ok":
        raise RuntimeError(
            report.get("message")
            or (errors[-1].strip() if errors else None)
            or f"{what} ended with code {proc.returncode}"
        )
    return report
