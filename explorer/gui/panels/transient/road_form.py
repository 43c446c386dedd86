"""The road form of the Transient tab: the road choice and its inputs, the duration and time
step of a run, and the road a run uses.

The GUI builds the road object itself (:func:`make_road`: the
``tyremodal.solver.transient.road_profiles`` constructors, called with the accepted inputs in SI
units); :func:`road_spec` is the same road as a ``parse_road`` spec, the text shown under the form
and passed to the CLI. Only a road typed as a spec ("custom spec") is parsed.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

import viser

from tyremodal.solver.transient.road_profiles import (
    ISO8608_CLASSES,
    RoadProfile,
    cleat,
    flat,
    iso8608,
    parse_road,
    sine,
    thesis_y_con,
)

from ...state import TRANSIENT_FIELDS, InputError, validate
from ...userfiles import UserFileError
from ..base import resend

__all__ = ["NO_FILE", "ROAD_KINDS", "RoadForm", "make_road", "road_spec"]

ROAD_KINDS = (
    "flat",
    "sine",
    "cleat",
    "ISO 8608 random",
    "thesis example",
    "custom spec",
    "CSV file",
)
"""The road choices of the GUI (each but "CSV file" becomes a
``tyremodal.solver.transient.road_profiles.parse_road`` spec; a CSV file is one the client uploaded
or one of the server's ``--user-dir``, by name)."""

NO_FILE = "—"


def road_spec(kind: str, **v) -> str:
    """The ``parse_road`` spec of a GUI road choice (GUI units: mm for heights and lengths).

    >>> road_spec("sine", amplitude_mm=1.0, wavelength_m=0.2)
    'sine:amp=0.001,wavelength=0.2'
    """
    if kind == "flat":
        return "flat"
    if kind == "sine":
        return f"sine:amp={v['amplitude_mm'] * 1e-3!r},wavelength={float(v['wavelength_m'])!r}"
    if kind == "cleat":
        return f"cleat:height={v['height_mm'] * 1e-3!r},length={v['length_mm'] * 1e-3!r}"
    if kind == "ISO 8608 random":
        return f"iso8608:class={v['road_class']},seed={int(v['seed'])}"
    if kind == "thesis example":
        return "thesis"
    if kind == "custom spec":
        spec = str(v["spec"]).strip()
        if spec.partition(":")[0].strip().lower() == "csv":
            raise ValueError(
                "Road spec: csv:PATH names a file on the server and is not accepted here; "
                "upload the CSV (Road = CSV file, Upload road CSV) instead"
            )
        return spec
    if kind == "CSV file":
        if v.get("file", NO_FILE) == NO_FILE:
            raise ValueError("Road = CSV file: upload a road CSV or choose a Road file")
        return f"csv:{v['file']}"
    raise ValueError(f"road choice {kind!r} must be one of {', '.join(ROAD_KINDS)}")


def make_road(kind: str, **v) -> Callable[[float], RoadProfile]:
    """The road of a GUI road choice, built from its inputs (GUI units: mm for heights and
    lengths, m for the wavelength), as a function of the speed Ω (rad/s): the thesis's road
    travels with the wheel, the others ignore Ω.

    Parameters
    ----------
    kind : str
        One of :data:`ROAD_KINDS`.
    **v
        The inputs of that choice: ``amplitude_mm, wavelength_m`` (sine), ``height_mm,
        length_mm`` (cleat), ``road_class, seed`` (ISO 8608), ``spec`` (custom spec),
        ``profile`` (CSV file: the parsed profile).

    Raises
    ------
    ValueError
        A choice without its inputs, a custom spec naming a server file, an unknown choice.
    """
    if kind == "flat":
        return lambda speed: flat()
    if kind == "sine":
        amp, wl = float(v["amplitude_mm"]) * 1e-3, float(v["wavelength_m"])
        return lambda speed: sine(amp, wl)
    if kind == "cleat":
        h, length = float(v["height_mm"]) * 1e-3, float(v["length_mm"]) * 1e-3
        return lambda speed: cleat(h, length)
    if kind == "ISO 8608 random":
        road_class, seed = str(v["road_class"]), int(v["seed"])
        return lambda speed: iso8608(road_class, seed=seed)
    if kind == "thesis example":
        return thesis_y_con
    if kind == "custom spec":
        spec = road_spec(kind, spec=v["spec"])  # refuses csv:PATH
        return lambda speed: parse_road(spec, speed_rad_s=speed)
    if kind == "CSV file":
        profile = v.get("profile")
        if profile is None:
            raise ValueError("Road = CSV file: upload a road CSV or choose a Road file")
        return lambda speed: profile
    raise ValueError(f"road choice {kind!r} must be one of {', '.join(ROAD_KINDS)}")


class RoadForm:
    """The road and run inputs of
    :class:`~tyremodal.explorer.gui.panels.transient.panel.TransientPanel` (a part of the panel: it
    keeps the accepted values in ``self.values``)."""

    def _build_road_form(self, gui, app) -> None:
        """The road choice, its inputs, duration and time step (inside the current folder)."""
        self.road_dd = gui.add_dropdown("Road", ROAD_KINDS, initial_value="sine")
        self.sine_amp = gui.add_number(
            "Amplitude (mm)", 1.0, min=0.0, max=50.0, step=0.05, hint="r = A sin(2π ξ/λ)"
        )
        self.sine_wl = gui.add_number(
            "Wavelength (m)", 0.2, min=0.005, max=20.0, step=0.005, hint="λ"
        )
        self.cleat_h = gui.add_number("Cleat height (mm)", 10.0, min=0.0, max=50.0, step=0.5)
        self.cleat_l = gui.add_number("Cleat length (mm)", 20.0, min=1.0, max=500.0, step=1.0)
        self.iso_class = gui.add_dropdown(
            "ISO 8608 class", tuple(ISO8608_CLASSES), initial_value="C"
        )
        self.iso_seed = gui.add_number("Seed", 1, min=0, max=1_000_000, step=1)
        self.custom = gui.add_text(
            "Road spec",
            "sine:amp=0.001,wavelength=0.1",
            hint="flat | sine:amp=M,wavelength=M | cleat:height=M,length=M | "
            "iso8608:class=C,seed=1 | thesis (SI units); a CSV road: Road = CSV file",
        )
        self.road_file = gui.add_dropdown(
            "Road file",
            self._road_names(app),
            initial_value=NO_FILE,
            hint="an uploaded road CSV, or a CSV of the server's --user-dir",
        )
        self.road_upload = gui.add_upload_button(
            "Upload road CSV",
            icon=viser.Icon.FILE_UPLOAD,
            mime_type=".csv",
            hint="rows of x (m), h (m), x increasing; parsed on the server in memory "
            "(at most 1 MB)",
        )
        self.duration = gui.add_number(
            "Duration (s)", 0.2, min=0.001, max=10.0, step=0.01, hint="simulated time"
        )
        self.dt_ms = gui.add_number(
            "Time step (ms)",
            0.1,
            min=0.001,
            max=2.0,
            step=0.001,
            hint="default 0.1 ms; the linear part is exact at any step, the contact "
            "(nodes entering and leaving the patch) is second order",
        )
        self.spec_note = gui.add_markdown("")

    def _road_numbers(self) -> dict:
        """The form's numeric inputs, by :data:`~tyremodal.explorer.gui.state.TRANSIENT_FIELDS`
        name."""
        return {
            "sine_amp": self.sine_amp,
            "sine_wl": self.sine_wl,
            "cleat_h": self.cleat_h,
            "cleat_l": self.cleat_l,
            "iso_seed": self.iso_seed,
            "duration": self.duration,
            "dt_ms": self.dt_ms,
        }

    def _road_names(self, app) -> list[str]:
        return [NO_FILE, *app.catalogue.road_names()]

    def _wire_road_form(self, app) -> None:
        user, accept, choice = self._user, self._accept, self._choice
        user(self.road_dd, choice("road", lambda: ROAD_KINDS))
        user(self.iso_class, choice("iso_class", lambda: tuple(ISO8608_CLASSES)))
        user(self.road_file, choice("road_file", lambda: self._road_names(app)))
        for name in ("sine_amp", "sine_wl", "cleat_h", "cleat_l", "iso_seed"):
            user(self._road_numbers()[name], accept(name, lambda v: self._sync_road_inputs()))
        user(self.duration, accept("duration"))
        user(self.dt_ms, accept("dt_ms"))
        user(self.custom, lambda v: self._sync_road_inputs())

        @self.road_upload.on_upload
        def _(event):
            f = self.road_upload.value
            try:
                self.add_road_upload(f.name, f.content)
            except ValueError as exc:  # UserFileError, a malformed CSV: the file's problem
                self._refuse(str(exc))

    def _sync_road_inputs(self) -> None:
        kind = self.values["road"] if hasattr(self, "values") else self.road_dd.value
        for h, kinds in (
            (self.road_file, ("CSV file",)),
            (self.road_upload, ("CSV file",)),
            (self.sine_amp, ("sine",)),
            (self.sine_wl, ("sine",)),
            (self.cleat_h, ("cleat",)),
            (self.cleat_l, ("cleat",)),
            (self.iso_class, ("ISO 8608 random",)),
            (self.iso_seed, ("ISO 8608 random",)),
            (self.custom, ("custom spec",)),
        ):
            h.visible = kind in kinds
        if not hasattr(self, "values"):
            return
        try:
            spec = self.road_spec()
        except ValueError as exc:
            self.spec_note.content = f"**⚠** {exc}"
            return
        extra = (
            " — the thesis's `y_con_func.m`: the road rises 5 cm in 0.1 s, then a travelling sine"
            if kind == "thesis example"
            else ""
        )
        self.spec_note.content = f"road spec `{spec}`{extra}"

    def road_spec(self) -> str:
        """The road spec of the accepted inputs (a CSV file: ``csv:<catalogue name>``)."""
        return road_spec(self.values["road"], **self._road_inputs(), file=self.values["road_file"])

    def _road_inputs(self) -> dict:
        """The road form's numbers and texts, as :func:`road_spec` and :func:`make_road` take
        them."""
        v = self.values
        return dict(
            amplitude_mm=float(v["sine_amp"]),
            wavelength_m=float(v["sine_wl"]),
            height_mm=float(v["cleat_h"]),
            length_mm=float(v["cleat_l"]),
            road_class=v["iso_class"],
            seed=int(v["iso_seed"]),
            spec=self.custom.value,
        )

    def road_profile(self) -> RoadProfile | None:
        """The chosen CSV file's profile (Road = CSV file), None for the other roads."""
        if self.values["road"] != "CSV file":
            return None
        if self.values["road_file"] == NO_FILE:
            raise UserFileError("Road = CSV file: upload a road CSV or choose a Road file first")
        return self.app.catalogue.road(self.values["road_file"])

    def road_maker(self) -> Callable[[float], RoadProfile]:
        """The road of the accepted inputs as a function of Ω (:func:`make_road`)."""
        return make_road(self.values["road"], **self._road_inputs(), profile=self.road_profile())

    def add_road_upload(self, filename: str, content: bytes) -> str:
        """An uploaded road CSV: parsed in memory, listed under Road file and chosen."""
        name = self.app.catalogue.add_road_upload(filename, content)
        with self.app.muted():
            self.road_file.options = self._road_names(self.app)
            self.road_file.value = name
            self.road_dd.value = "CSV file"
        self.values.update(road_file=name, road="CSV file")
        self._sync_road_inputs()
        return name

    def _refuse(self, message: str) -> None:
        """A refused input: every client's controls back to the accepted values, and why."""
        self.app.refused += 1
        self.sync_controls()
        self.spec_note.content = f"**⚠** {message}"

    def sync_controls(self) -> None:
        """Set the panel's controls of every client to the accepted values (muted)."""
        handles = {**self._numbers(), "road": self.road_dd, "iso_class": self.iso_class}
        handles["road_file"] = self.road_file
        with self.app.muted():
            for name, h in handles.items():
                with contextlib.suppress(ValueError, TypeError):
                    h.value = self.values[name]
                resend(h)

    def configure_run(self, values: dict, *, run: bool = False) -> int | None:
        """Set the road and run inputs (``road`` one of the road kinds, numbers by
        :data:`~tyremodal.explorer.gui.state.TRANSIENT_FIELDS` name), checked like the GUI's; with
        ``run`` press Run. Returns the worker generation of the run (None if none was queued).

        Raises
        ------
        InputError
            A value outside its control's range (nothing is changed then).
        """
        values = dict(values)
        road = values.pop("road", self.values["road"])
        if road not in ROAD_KINDS:
            raise InputError("road", f"Road = {road!r} refused: one of {', '.join(ROAD_KINDS)}")
        checked = validate(values, TRANSIENT_FIELDS)
        self.values.update(checked, road=road)
        handles = {**self._numbers(), "road": self.road_dd}
        with self.app.muted():
            for name, value in {**checked, "road": road}.items():
                handles[name].value = value
        self._sync_road_inputs()
        return self.request_run() if run else None
