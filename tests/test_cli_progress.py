"""Progress of long commands (:mod:`tyremodal.explorer.cli.progress`): tqdm bars on a terminal's
stderr, nothing on stdout, nothing at all when stderr is not a terminal."""

from __future__ import annotations

import io

import pytest

from tyremodal.explorer.cli import progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _terminal(monkeypatch) -> _Terminal:
    """A terminal as stderr, set in the test itself (pytest swaps sys.stderr between the set-up
    and the call phases)."""
    err = _Terminal()
    monkeypatch.setattr("sys.stderr", err)
    monkeypatch.setattr(progress, "DELAY_S", 0.0)  # draw at once
    return err


def test_step_bar_counts_the_speeds_on_stderr(monkeypatch, capsys):
    terminal = _terminal(monkeypatch)
    with progress.StepBar("Campbell", unit="speed") as bar:
        for i in range(1, 4):
            bar(i, 3)
    text = terminal.getvalue()
    assert "Campbell" in text and "3/3" in text
    assert capsys.readouterr().out == ""


def test_fraction_and_newton_bars(monkeypatch):
    terminal = _terminal(monkeypatch)
    with progress.FractionBar("simulating") as bar:
        for f in (0.0, 0.25, 1.0, 1.5):  # clipped to 1
            bar(f)
    assert "1000/1000" in terminal.getvalue()
    with progress.NewtonBar("loaded state") as bar:
        bar(1, 2, 3, 1e-3)
        bar(2, 2, 1, 1e-9)
    assert "residual 1.00e-09" in terminal.getvalue()


def test_the_bar_closes_when_the_work_fails(monkeypatch):
    terminal = _terminal(monkeypatch)
    with pytest.raises(RuntimeError), progress.StepBar("Campbell") as bar:
        bar(1, 4)
        raise RuntimeError("diverged")
    assert terminal.getvalue().endswith("\n")  # closed: the line is ended before the message
    assert "1/4" in terminal.getvalue()


def test_nothing_is_drawn_without_a_terminal(monkeypatch):
    err = io.StringIO()  # isatty() is False
    monkeypatch.setattr("sys.stderr", err)
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    with progress.StepBar("Campbell") as bar:
        bar(1, 2)
        bar(2, 2)
    assert err.getvalue() == ""
