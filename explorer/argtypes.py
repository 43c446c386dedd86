"""argparse value types shared by the ``tyremodal`` subcommands: messages name the option."""

from __future__ import annotations

import argparse
import math


def number(name: str, *, positive: bool = False, nonneg: bool = False, below: float = math.inf):
    """A finite float, optionally > 0, ≥ 0 or < ``below``."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text!r}")
        if positive and not v > 0:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {text}")
        if nonneg and not v >= 0:
            raise argparse.ArgumentTypeError(f"{name} must be >= 0, got {text}")
        if not v < below:
            raise argparse.ArgumentTypeError(f"{name} must be < {below:g}, got {text}")
        return v

    return parse


def count(name: str):
    """An integer ≥ 1."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} must be >= 1, got {v}")
        return v

    return parse
