"""argparse value types shared by the ``tyremodal`` subcommands: messages name the option.

Every numeric option has a range: the types here check what is known from the text alone (a
finite number, a sign, a fixed physical bound); the bounds that depend on the model (speeds,
loads, mesh sizes, mode counts) are checked by :mod:`tyremodal.explorer.cli.checks` before any
computation.
:class:`OneLineParser` reports a bad value in one line on stderr with exit status 2.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import NoReturn

__all__ = ["OneLineParser", "count", "number", "output_file", "output_folder"]


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line (``PROG: error: MESSAGE``), exit status 2.

    argparse prints the whole usage block before the message; for a script or a reviewer the
    single line naming the option is the useful part (``--help`` still shows the usage).
    """

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _fmt(v: float) -> str:
    return f"{v:g}"


def number(
    name: str,
    *,
    positive: bool = False,
    nonneg: bool = False,
    below: float = math.inf,
    low: float | None = None,
    high: float | None = None,
    unit: str = "",
):
    """A finite float, optionally > 0, ≥ 0, < ``below``, ≥ ``low`` or ≤ ``high``.

    The message names the option, the allowed range (with ``unit``) and the value given.
    """
    lo, left = low, "["
    if positive or nonneg:
        lo = 0.0 if lo is None else max(lo, 0.0)
        left = "(" if positive and lo == 0.0 else "["
    hi, right = high, "]"
    if below < math.inf and (high is None or below <= high):
        hi, right = below, ")"
    u = f" {unit}" if unit else ""
    text_range = (
        f"{left}{'-inf' if lo is None else _fmt(lo)}, {'inf' if hi is None else _fmt(hi)}{right}"
    )

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(
                f"{name} {text} is not a finite number"
                if lo is None and hi is None
                else f"{name} {text} is out of range {text_range}{u} (must be finite)"
            )
        bad = (lo is not None and (v < lo or (left == "(" and v == lo))) or (
            hi is not None and (v > hi or (right == ")" and v == hi))
        )
        if bad:
            raise argparse.ArgumentTypeError(f"{name} {text} is out of range {text_range}{u}")
        return v

    return parse


def count(name: str, *, low: int = 1, high: int | None = None):
    """An integer in [``low``, ``high``] (no float text, no overflow for huge values)."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < low or (high is not None and v > high):
            top = "inf" if high is None else str(high)
            raise argparse.ArgumentTypeError(f"{name} {v} is out of range [{low}, {top}]")
        return v

    return parse


def _check_writable_folder(name: str, text: str, folder: Path) -> None:
    """ArgumentTypeError naming option ``name`` (value ``text``) unless ``folder`` exists and is
    writable (and searchable)."""
    if not folder.is_dir():
        raise argparse.ArgumentTypeError(f"{name} {text!r}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{name} {text!r}: folder {str(folder)!r} is not writable")


def output_file(name: str, *, suffix: str | None = None):
    """A file path to write later: its folder must exist and be writable, and the path must not
    be a folder; checked when the options are parsed, before any computation."""

    def parse(text: str) -> str:
        if not text:
            raise argparse.ArgumentTypeError(f"{name} needs a file name")
        if suffix is not None and not text.lower().endswith(suffix):
            raise argparse.ArgumentTypeError(f"{name} {text!r}: the file name must end in {suffix}")
        path = Path(text)
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{name} {text!r} is a folder: give a file name")
        _check_writable_folder(name, text, path.parent if str(path.parent) else Path("."))
        if path.exists() and not os.access(path, os.W_OK):
            raise argparse.ArgumentTypeError(f"{name} {text!r}: the file is not writable")
        return text

    return parse


def output_folder(name: str):
    """A folder to write into: it exists and is writable, or its parent does (it is created);
    checked when the options are parsed, before any computation."""

    def parse(text: str) -> str:
        if not text:
            raise argparse.ArgumentTypeError(f"{name} needs a folder name")
        path = Path(text)
        if path.exists() and not path.is_dir():
            raise argparse.ArgumentTypeError(f"{name} {text!r} is a file: give a folder")
        target = path if path.is_dir() else (path.parent if str(path.parent) else Path("."))
        _check_writable_folder(name, text, target)
        return text

    return parse
