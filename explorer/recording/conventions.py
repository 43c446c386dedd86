"""What every recording of the explorer shares: timelines, application ids, entity paths.

See the package's docstring (:mod:`tyremodal.explorer.recording`) for the conventions these
names carry (physical ``time`` vs the live ``display_time``, one application id per kind of
recording, the entity tree under ``/tyre``).
"""

from __future__ import annotations

import rerun as rr

TIMELINE = "time"
DISPLAY_TIMELINE = "display_time"
APP_TRANSIENT = "tyre-modal-transient"
APP_MODE = "tyre-modal-mode"
APP_LIVE = "tyre-modal-live"
APPLICATION_ID = APP_MODE  # the default of new_recording / save_rrd
FRAMES_PER_PERIOD = 4
PROPERTIES = "run"  # recording properties live at /__properties/run

WORLD = "tyre"
MESH_PATH = "tyre/surface"
PATCH_PATH = "tyre/contact_patch"
DESCRIPTION_PATH = "description"
MODAL_PATH = "series/modal_amplitudes"
NODE_PATH = "series/contact_node_displacement"

TRANSIENT_SERIES = (
    "transient/hub_force",
    "transient/contact_force",
    "transient/patch_length",
    "transient/modal_coordinates",
    "transient/hub_force_dynamic",
    "transient/road_under_patch",
    "transient/node_displacement",
)


def solver_version() -> str:
    """The installed solver's version string."""
    from tyremodal import solver

    return str(solver.__version__)


def new_recording(application_id: str = APPLICATION_ID, *, recording_id: str | None = None):
    """A fresh recording stream (not the global one: several may coexist)."""
    return rr.RecordingStream(application_id, recording_id=recording_id)
