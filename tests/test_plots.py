"""The one plotting module (:mod:`tyremodal.explorer.plots`): the same diagrams and colours on the
command line and in the GUI, dispatch on the result type.

Small synthetic results (a two-branch Campbell diagram, a one-pair set of complex modes) make the
colours checkable line by line: forward waves in FORWARD_COLOUR, backward ones in
BACKWARD_COLOUR, in the CLI's figure and in the GUI's image alike (docs/design.md, Conventions).
"""

from __future__ import annotations

import dataclasses

import matplotlib.colors as mcolors
import numpy as np
import pytest
from matplotlib.axes import Axes

from tyremodal.explorer import plots
from tyremodal.explorer.plots import diagrams, gui_images
from tyremodal.solver.rolling.campbell import CampbellResult
from tyremodal.solver.rolling.frf import DispersionResult, FRFResult
from tyremodal.solver.rolling.rotating import ComplexModes

FWD = mcolors.to_rgba(plots.FORWARD_COLOUR)
BWD = mcolors.to_rgba(plots.BACKWARD_COLOUR)


def _campbell() -> CampbellResult:
    """n = 2 pair splitting ±2Ω/2π·0.6 about 20 Hz; branch 0 backward, branch 1 forward."""
    speeds = np.linspace(0.0, 50.0, 6)
    split = 0.6 * 2 * speeds / (2 * np.pi)
    f = np.stack([20.0 - split, 20.0 + split], axis=1)
    lam = -0.01 * 2 * np.pi * f + 2j * np.pi * f
    labels = tuple(("backward", "forward") for _ in speeds)
    return CampbellResult(
        speeds=speeds,
        eigenvalues=lam,
        n=np.array([2, 2]),
        direction=("backward", "forward"),
        critical_speed=None,
        harmonic=np.tile([-2, 2], (6, 1)),
        purity=np.ones((6, 2)),
        labels=labels,
        directions=labels,
        prestress=("linear",) * 6,
        context={"rolling_radius_m": 0.3},
    )


def _modes() -> ComplexModes:
    f = np.array([18.0, 22.0, 30.0])
    return ComplexModes(
        speed=30.0,
        eigenvalues=-0.5 + 2j * np.pi * f,
        vectors=np.eye(3, dtype=complex),
        n=np.array([2, 2, 0]),
        direction=("backward", "forward", "standing"),
        forward_share=np.array([0.0, 1.0, 0.5]),
        harmonic=np.array([-2, 2, 0]),
        purity=np.array([1.0, 1.0, 1.0]),
    )


def _branch_colours(ax: Axes) -> dict[int, tuple]:
    """Colour of each Campbell branch line (gid "branch b")."""
    return {
        int(line.get_gid().split()[1]): mcolors.to_rgba(line.get_color())
        for line in ax.get_lines()
        if (line.get_gid() or "").startswith("branch ")
    }


def test_campbell_draws_forward_and_backward_in_the_stated_colours():
    res = _campbell()
    ax = plots.plot_campbell(res)
    assert _branch_colours(ax) == {0: BWD, 1: FWD}
    assert FWD != BWD
    # the same on the GUI's km/h axis, with the current speed and the selected branch
    ax = plots.plot_campbell(res, speed_axis="km/h", current_kmh=30.0, selected_hz=21.0)
    assert _branch_colours(ax) == {0: BWD, 1: FWD}
    # analytic: x = 3.6 Ω R_e with R_e = 0.3 m from the result's context
    (line,) = [ln for ln in ax.get_lines() if ln.get_gid() == "branch 1"]
    np.testing.assert_allclose(line.get_xdata(), 3.6 * 0.3 * res.speeds, rtol=1e-12)


def test_campbell_over_kmh_needs_a_radius():
    res = dataclasses.replace(_campbell(), context={})
    with pytest.raises(ValueError, match="rolling radius"):
        plots.plot_campbell(res, speed_axis="km/h")


def test_the_gui_image_is_the_same_figure_at_the_panel_size(monkeypatch):
    drawn = []
    real = gui_images.render

    def capture(fig):
        drawn.append(fig)
        return real(fig)

    monkeypatch.setattr(gui_images, "render", capture)
    img = gui_images.campbell_image(_campbell(), 30.0, 0.3, title="t", selected_hz=21.0)
    # golden: the panel's figure size and dpi (5.6 × 3.9 in at 170 dpi)
    assert img.shape == (663, 952, 3) and img.dtype == np.uint8
    (fig,) = drawn
    assert _branch_colours(fig.axes[0]) == {0: BWD, 1: FWD}


def test_dispersion_marks_eigenvalues_by_direction():
    n = np.arange(-3, 4)
    f = np.linspace(0, 40, 21)
    res = DispersionResult(
        omega=2 * np.pi * f,
        n=n,
        wavenumber=n / 0.3,
        magnitude=np.ones((n.size, f.size)),
        kim_bolton=np.full((1, n.size), np.nan),
        speed=30.0,
        modes=_modes(),
    )
    ax = plots.plot(res)
    marks = {
        ln.get_label(): (mcolors.to_rgba(ln.get_markeredgecolor()), ln.get_xdata())
        for ln in ax.get_lines()
        if ln.get_label().startswith("rotating eigenvalues")
    }
    colour, x = marks["rotating eigenvalues, forward"]
    assert colour == FWD and np.allclose(x, [2 / 0.3])  # +n: k = n/a
    colour, x = marks["rotating eigenvalues, backward"]
    assert colour == BWD and np.allclose(x, [-2 / 0.3])
    # the GUI's order axis: the same marks at ±n
    ax = plots.plot_dispersion(res, x="order")
    (fwd,) = [ln for ln in ax.get_lines() if ln.get_label().endswith("forward")]
    assert np.allclose(fwd.get_xdata(), [2])


def test_complex_modes_chart_colours_by_direction():
    ax = plots.plot(_modes())
    by_label = {ln.get_label(): ln for ln in ax.get_lines()}
    assert mcolors.to_rgba(by_label["forward"].get_color()) == FWD
    assert mcolors.to_rgba(by_label["backward"].get_color()) == BWD
    assert by_label["forward"].get_xdata().tolist() == [2]


def test_plot_dispatches_on_the_result_type_and_figure_saves(tmp_path):
    omega = 2 * np.pi * np.linspace(1, 100, 50)
    h = (1.0 / (1e4 - omega**2 + 10j * omega))[None, None, :]
    res = FRFResult(omega=omega, frf=h, kind="receptance", speed=0.0)
    ax = plots.plot(res)
    assert isinstance(ax, Axes) and ax.get_ylabel() == "|H| (m/N)"
    assert len(ax.figure.axes) == 2  # magnitude and phase
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), np.abs(h[0, 0]), rtol=1e-12)
    fig = plots.figure(_campbell())
    fig.savefig(tmp_path / "c.png")
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(TypeError, match="no diagram for a dict"):
        plots.plot({})


def test_plot_draws_on_given_axes():
    fig = diagrams.new_figure((4, 3))
    ax = fig.add_subplot()
    assert plots.plot(_campbell(), ax) is ax
    with pytest.raises(ValueError, match="three series"):
        plots.plot_transient(object(), [ax])


def test_design_document_states_the_colour_convention():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "design.md").read_text()
    assert plots.FORWARD_COLOUR in text and plots.BACKWARD_COLOUR in text
    assert "Results and their output" in text
