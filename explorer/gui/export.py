"""What the explorer exports: the mode table as CSV, the figures on screen as PNG, both in one
.zip (the Lecture folder's buttons)."""

from __future__ import annotations

import csv
import io
import zipfile
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from .describe import fmt_pct
from .engine import mode_rows

if TYPE_CHECKING:  # pragma: no cover
    from .engine import FastResult
    from .panels.base import Panel

__all__ = ["plots_zip", "png_bytes", "table_csv"]


def png_bytes(image: np.ndarray) -> bytes:
    """PNG bytes of an RGB(A) uint8 image."""
    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(np.asarray(image)).save(out, format="PNG")
    return out.getvalue()


def table_csv(fast: FastResult | None) -> str:
    """The mode table of ``fast`` as CSV (a header line, then one row per complex mode).

    Raises
    ------
    ValueError
        ``fast`` is None: no result yet, nothing to export.
    """
    if fast is None:
        raise ValueError("no result yet: nothing to export")
    out = io.StringIO()
    w = csv.writer(out)
    p = fast.params
    w.writerow(
        [
            f"# {fast.bundle.preset.name}",
            f"v = {p.speed_kmh:g} km/h",
            f"F = {p.load_n:g} N",
            f"zeta = {p.damping_pct:g} %",
            f"centrifugal = {p.centrifugal}",
        ]
    )
    w.writerow(
        [
            "index",
            "frequency_hz",
            "n",
            "harmonic",
            "direction",
            "label",
            "purity",
            "damping_ratio_pct",
            "stable",
        ]
    )
    for r in mode_rows(fast.modes):
        w.writerow(
            [
                r["index"] + 1,
                f"{r['frequency_hz']:.6g}",
                r["n"],
                r["harmonic"],
                r["direction"],
                r["label"],
                f"{r['purity']:.4f}",
                fmt_pct(r["damping_ratio"]),
                r["stable"],
            ]
        )
    return out.getvalue()


def plots_zip(fast: FastResult | None, panels: Iterable[Panel]) -> bytes:
    """The mode table (``modes.csv``) and every panel's figure on screen (PNG) in one .zip."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modes.csv", table_csv(fast))
        for panel in panels:
            image = getattr(panel, "shown_image", None)
            if image is not None:
                z.writestr(f"{panel.title.lower()}.png", png_bytes(image))
    return buf.getvalue()
