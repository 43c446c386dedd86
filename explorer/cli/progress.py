"""Progress of long commands on stderr, through tqdm: adapters for the solver's callbacks.

The solver reports progress through plain ``progress=`` callbacks (the GUI uses them too) with
three signatures; each adapter here is a context manager that is such a callback and draws one
tqdm bar on stderr, closed (and its line ended) on exit, also when the work fails. The bars are
drawn only when stderr is a terminal (tqdm's ``disable=None``) and only for work that takes
longer than :data:`DELAY_S`, so ``--json`` output, logs and test runs stay clean; stdout is never
written.
"""

from __future__ import annotations

import sys

from tqdm import tqdm

__all__ = ["DELAY_S", "FractionBar", "NewtonBar", "StepBar"]

DELAY_S = 1.0
"""A bar appears only after this many seconds of work (s)."""


class _Bar:
    """A tqdm bar on stderr, closed on exit from the ``with`` block."""

    def __init__(self, label: str, *, total: float | None, unit: str):
        self.bar = tqdm(
            total=total,
            desc=label,
            unit=unit,
            file=sys.stderr,
            disable=None,
            delay=DELAY_S,
            dynamic_ncols=True,
        )

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.bar.close()

    def _advance_to(self, n: float) -> None:
        if n > self.bar.n:
            self.bar.update(n - self.bar.n)


class StepBar(_Bar):
    """``progress(i, n)``: step ``i`` of ``n`` done (e.g. the speeds of a Campbell sweep)."""

    def __init__(self, label: str, *, unit: str = "step"):
        super().__init__(label, total=None, unit=unit)

    def __call__(self, i: int, n: int) -> None:
        if self.bar.total != n:
            self.bar.total = n
        self._advance_to(i)


class FractionBar(_Bar):
    """``progress(fraction)``: the share 0..1 of the work done (e.g. a transient's steps)."""

    STEPS = 1000

    def __init__(self, label: str):
        super().__init__(label, total=self.STEPS, unit="‰")

    def __call__(self, fraction: float) -> None:
        self._advance_to(round(min(max(fraction, 0.0), 1.0) * self.STEPS))


class NewtonBar(_Bar):
    """``progress(step, steps, iteration, residual)``: load steps of a Newton solve, with the
    iteration and relative residual of the current one."""

    def __init__(self, label: str):
        super().__init__(label, total=None, unit="load step")

    def __call__(self, step: int, steps: int, iteration: int, residual: float) -> None:
        if self.bar.total != steps:
            self.bar.total = steps
        self._advance_to(step - 1)
        self.bar.set_postfix_str(f"iteration {iteration}, residual {residual:.2e}")
