"""rerun blueprints of the recordings: the 3D view of the tyre beside its time-series views,
and the views an ``.rrd``'s stored blueprint holds (:func:`blueprint_views`).
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

from .conventions import (
    DESCRIPTION_PATH,
    DISPLAY_TIMELINE,
    MODAL_PATH,
    NODE_PATH,
    TIMELINE,
    TRANSIENT_SERIES,
    WORLD,
)

_TRANSIENT_VIEW_NAMES = (
    "hub force [N]",
    "contact force [N]",
    "patch length [m]",
    "modal coordinates η [√kg·m]",
    "hub force − mean [N]",
    "road height under the patch [m]",
    "node displacement u [m]",
)


def _eye(radius: float) -> rrb.EyeControls3D:
    """A camera beside and slightly above the tyre, looking at the lower half (patch in view).

    The tyre (radius R, axle along z, y up) is seen from the +z side at 30° off the axle, from
    0.35 R above the axle, looking at a point 0.35 R below it.
    """
    r = float(radius)
    return rrb.EyeControls3D(
        kind="Orbital",
        position=(1.3 * r, 0.35 * r, 2.6 * r),
        look_target=(0.0, -0.35 * r, 0.0),
        eye_up=(0.0, 1.0, 0.0),
    )


def _layout(
    *,
    radius: float,
    series: Sequence[tuple[str, str]],
    text: bool,
    playback_speed: float,
    title: str,
    timeline: str = TIMELINE,
) -> rrb.Blueprint:
    views = [rrb.TimeSeriesView(origin=f"/{path}", name=name) for path, name in series]
    left = [rrb.Spatial3DView(origin=f"/{WORLD}", name=title, eye_controls=_eye(radius))]
    if text:
        left.append(rrb.TextDocumentView(origin=f"/{DESCRIPTION_PATH}", name="run description"))
    main = rrb.Vertical(*left, row_shares=[4, 1]) if len(left) > 1 else left[0]
    parts = [main]
    if views:
        parts.append(rrb.Vertical(*views))
    return rrb.Blueprint(
        rrb.Horizontal(*parts, column_shares=[3, 2]) if len(parts) > 1 else main,
        rrb.TimePanel(
            state="collapsed", timeline=timeline, playback_speed=playback_speed, loop_mode="all"
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def default_blueprint(
    mesh_origin: str = WORLD,
    series: Sequence[str] = (MODAL_PATH, NODE_PATH),
    *,
    radius: float = 0.3,
) -> rrb.Blueprint:
    """3D view of the tyre beside one time-series view per series entity (named by its path)."""
    return _layout(
        radius=radius,
        series=[(s, s.rsplit("/", 1)[-1].replace("_", " ")) for s in series],
        text=False,
        playback_speed=1.0,
        title="tyre",
    )


def mode_blueprint(*, radius: float = 0.3, frequency_hz: float = 100.0) -> rrb.Blueprint:
    """The mode animation: the tyre, its modal amplitudes and the node's displacement.

    Played back looping, slowed so that one period of the mode takes about 2 s.
    """
    speed = 1.0 / (2.0 * max(abs(float(frequency_hz)), 1.0))
    return _layout(
        radius=radius,
        series=[(MODAL_PATH, "modal amplitudes η [√kg·m]"), (NODE_PATH, "node displacement [m]")],
        text=True,
        playback_speed=speed,
        title="tyre (mode shape, exaggerated)",
    )


def transient_blueprint(
    *, radius: float = 0.3, duration: float = 0.5, road: bool = True
) -> rrb.Blueprint:
    """The tyre and its description beside every transient series (units in the view names).

    Played back looping so that the run (``duration`` s) takes about 20 s.
    """
    named = dict(zip(TRANSIENT_SERIES, _TRANSIENT_VIEW_NAMES, strict=True))
    order = [0, 4, 1, 2, 5, 6, 3]  # forces first, then the patch, the road, nodes, modes
    series = [
        (TRANSIENT_SERIES[k], named[TRANSIENT_SERIES[k]])
        for k in order
        if road or TRANSIENT_SERIES[k] != "transient/road_under_patch"
    ]
    return _layout(
        radius=radius,
        series=series,
        text=True,
        playback_speed=max(float(duration), 1e-3) / 20.0,
        title="tyre (dynamic displacement exaggerated)",
    )


def live_blueprint(*, radius: float = 0.3) -> rrb.Blueprint:
    """The live explorer stream: the tyre and the named modal amplitudes, on the display time."""
    return _layout(
        radius=radius,
        series=[(MODAL_PATH, "modal amplitudes η [√kg·m]")],
        text=True,
        playback_speed=1.0,
        title="tyre (live)",
        timeline=DISPLAY_TIMELINE,
    )


def blueprint_views(path) -> list[dict]:
    """The views of an ``.rrd``'s stored blueprint(s): ``{"kind", "name", "origin"}`` each.

    ``kind`` is rerun's view class (``"3D"``, ``"TimeSeries"``, ``"TextDocument"``), ``origin``
    the entity path the view shows (with everything under it: ``$origin/**``).
    """
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    keys = {"class_identifier": "kind", "display_name": "name", "space_origin": "origin"}
    views: dict[str, dict] = {}
    for store in reader.blueprints():
        for c in reader.stream(store=store).to_chunks():
            parts = c.entity_path.strip("/").split("/")
            if len(parts) != 2 or parts[0] != "view":
                continue
            rb = c.to_record_batch()
            v = views.setdefault(c.entity_path, {"kind": None, "name": None, "origin": None})
            for col in rb.schema.names:
                field = col.rsplit(":", 1)[-1]
                if col.startswith("ViewBlueprint:") and field in keys:
                    vals = [x for x in rb.column(col).to_pylist() if x]
                    if vals:
                        v[keys[field]] = vals[-1][0]
    return list(views.values())
