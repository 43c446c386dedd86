"""The reduced model in the GUI: its error indicators under the load slider, and the exact solve.

A loaded torus's basis comes from the parametric reduced model
(:mod:`tyremodal.explorer.gui.reduced`).
:class:`ReducedView` says so under the load slider, with the indicators the answer carries (the
relative static residual and the largest eigen-residual of the full operators, against their
limits), and offers the exact solve: its button sends the shown basis key through the full solve
in the background worker, whose answer then replaces the reduced one. Above a limit the text
says that the answer is not trusted and why.
"""

from __future__ import annotations

from .base import PanelHost

__all__ = ["ReducedView", "indicator_text"]


def indicator_text(info: dict | None, *, exact_requested: bool = False) -> str:
    """Markdown of a bundle's reduced-model indicators (``BasisBundle.info["reduced"]``).

    Empty for a basis that is neither reduced nor an exact solve the user asked for.
    """
    if info is None:
        return "**exact solve** (full loaded state and modes)" if exact_requested else ""
    loads = info["sampled_loads_n"]
    head = (
        f"**reduced model** (samples {loads[0]:.0f}–{loads[-1]:.0f} N, online "
        f"{info['online_seconds']:.2f} s): static residual {info['static_residual']:.2e} "
        f"(limit {info['static_residual_limit']:g}), largest eigen-residual "
        f"{info['eigen_residual_max']:.2e} (limit {info['eigen_residual_limit']:g})"
    )
    if info["trusted"]:
        return head + " — ✓ within the limits"
    return (
        head
        + "  \n**⚠ Not trusted:** "
        + "; ".join(info["reasons"])
        + ". Press *Exact solve* for the full answer."
    )


class ReducedView:
    """The indicator text and the *Exact solve* button (built where the caller's GUI context is,
    under the load slider)."""

    def __init__(self, app: PanelHost) -> None:
        gui = app.server.gui
        self.note = gui.add_markdown("")
        self.button = gui.add_button(
            "Exact solve",
            visible=False,
            hint="replace the reduced answer by the full loaded solve (in the background)",
        )
        self.presses = 0

        @self.button.on_click
        def _(event) -> None:
            self.request_exact(app)

    def request_exact(self, app) -> None:
        """Send the shown load through the full solve (the worker replaces the shown answer)."""
        fast = app.result
        if fast is None or fast.bundle.info.get("reduced") is None:
            return
        self.presses += 1
        app.engine.request_exact(fast.params)
        app.set_params()  # resubmit the same inputs: the basis is now computed in full

    def show(self, fast) -> None:
        """Update the text and the button for a newly published result."""
        info = fast.bundle.info.get("reduced")
        self.note.content = indicator_text(
            info, exact_requested=bool(fast.bundle.info.get("exact_requested"))
        )
        self.button.visible = info is not None
        self.button.color = None if info is None or info["trusted"] else "red"
