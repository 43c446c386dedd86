"""The Modes tab: the complex modes at the current speed (f, n, travel direction, ζ, stability)."""

from __future__ import annotations

import viser

from ..describe import fmt_harmonic, fmt_pct
from ..engine import instability_text, mode_rows
from .base import Panel

__all__ = ["ModesPanel"]


class ModesPanel(Panel):
    """The complex modes at the current speed: f, n, travel direction, ζ, stability."""

    title = "Modes"
    icon = viser.Icon.TABLE
    fast = True

    def build(self, app):
        self.head = app.server.gui.add_markdown("*computing…*")
        self.table = app.server.gui.add_markdown("")

    def show(self, app, fast, data):
        rows = mode_rows(fast.modes)
        sel = app.view.mode_index
        unstable = sum(not r["stable"] for r in rows)
        p = fast.params
        head = (
            f"**{len(rows)} complex modes** at {p.speed_kmh:.0f} km/h "
            f"(Ω = {fast.speed:.2f} rad/s), ζ = {p.damping_pct:.1f} %"
            + (f", load {p.load_n:.0f} N" if p.load_n > 0 else ", unloaded")
            + (f" — **⚠ {unstable} unstable**" if unstable else " — all stable")
        )
        lines = [
            "| # | f (Hz) | n | wave | purity (%) | ζ (%) | stable |",
            "|--:|--:|:-:|:-:|--:|--:|:-:|",
        ]
        for r in rows:
            mark = "✓" if r["stable"] else "**⚠ unstable**"
            cells = [
                f"{r['index'] + 1}",
                f"{r['frequency_hz']:.2f}",
                fmt_harmonic(r["harmonic"], r["direction"]),
                r["label"],
                f"{100 * r['purity']:.0f}",
                fmt_pct(r["damping_ratio"]),
                mark,
            ]
            if r["index"] == sel:
                cells = [f"**{c}**" if not c.startswith("**") else c for c in cells]
                cells[0] = "▶ " + cells[0]
            lines.append("| " + " | ".join(cells) + " |")
        why = instability_text(fast)
        self.head.content = head + (f"  \n{why}" if why else "")
        self.table.content = "\n".join(lines)

    def clear(self, app, message):
        self.head.content = message
        self.table.content = ""
