"""rerun recordings of the explorer: meshes and time series, saved as ``.rrd`` or streamed live.

A recording explains itself to a reviewer who opens it in rerun's own viewer: it states its up
axis, carries a blueprint that shows every logged entity (with units in the view and series
names), a text view with the run's description, and recording properties (preset, speed, load,
pressure, damping, road, time step, modes, exaggeration, solver version) that a script reads back
with :func:`read_properties`.

Conventions
-----------
* **Coordinates**: the model's own frame, logged as ``ViewCoordinates.RIGHT_HAND_Y_UP`` (static)
  at the 3D view's origin ``/tyre``: x along the road (the patch centre is at x = 0), y up
  (the road normal; the contact patch is at β = −90°, below the axle), z along the axle. Nothing
  is rotated for display.
* **Timelines**: ``time`` is physical time (a duration, s). The live stream adds
  ``display_time`` (wall-clock seconds since the stream started), distinct from physical time.
* **Application ids**, one per kind of recording so that the viewer keeps one blueprint each:
  ``tyre-modal-transient`` (``simulate --rrd``, the transient panel), ``tyre-modal-mode`` (one
  mode's animation), ``tyre-modal-live`` (``explore --rerun``).
* **Mesh**: topology and vertex normals are logged once (static, normals of the first frame);
  vertex positions and colours per frame with ``rr.send_columns`` (static vertex positions would
  shadow the temporal ones).
* **Frames** (:func:`frame_indices`): at least :data:`FRAMES_PER_PERIOD` frames per period of
  the highest mode drawn on the mesh, never more than ``max_frames``. When the cap binds, the
  modes faster than (frame rate / 4) are left out of the mesh (they would alias) and the
  description says so; every mode stays in the modal series at the full time step.
* **Series**: ``rr.Scalars`` columns, several scalars per row giving several lines, named once
  with ``rr.SeriesLines`` (names carry units, e.g. ``F_y [N]``).

Modules
-------
``conventions`` (timelines, application ids, entity paths), ``blueprints``, ``primitives``
(meshes, series, the static scene, run properties), ``files`` (``.rrd`` written and read
back), ``modes`` (one mode's animation), ``transient`` (a transient run), ``live`` (the
viewer process and :class:`LiveLogger`). Every public name is importable from this package.
"""

from __future__ import annotations

from .blueprints import (
    blueprint_views,
    default_blueprint,
    live_blueprint,
    mode_blueprint,
    transient_blueprint,
)
from .conventions import (
    APP_LIVE,
    APP_MODE,
    APP_TRANSIENT,
    APPLICATION_ID,
    DESCRIPTION_PATH,
    DISPLAY_TIMELINE,
    FRAMES_PER_PERIOD,
    MESH_PATH,
    MODAL_PATH,
    NODE_PATH,
    PATCH_PATH,
    PROPERTIES,
    TIMELINE,
    TRANSIENT_SERIES,
    WORLD,
    new_recording,
    solver_version,
)
from .files import read_properties, read_series, read_vertex_positions, rrd_bytes, save_rrd
from .live import LiveLogger, rerun_executable, start_live, stop_viewers
from .live import viewers as _viewers  # noqa: F401  (the old module's name, read by tests)
from .modes import mode_animation, record_mode
from .primitives import (
    log_mesh,
    log_run_properties,
    log_series,
    log_static_scene,
    log_vertex_positions,
    log_view_coordinates,
    turbo_colours,
    vertex_normals,
)
from .transient import frame_indices, record_transient, transient_properties

__all__ = [
    "APPLICATION_ID",
    "APP_LIVE",
    "APP_MODE",
    "APP_TRANSIENT",
    "DESCRIPTION_PATH",
    "DISPLAY_TIMELINE",
    "FRAMES_PER_PERIOD",
    "MESH_PATH",
    "MODAL_PATH",
    "NODE_PATH",
    "PATCH_PATH",
    "PROPERTIES",
    "TIMELINE",
    "TRANSIENT_SERIES",
    "WORLD",
    "LiveLogger",
    "blueprint_views",
    "default_blueprint",
    "frame_indices",
    "live_blueprint",
    "log_mesh",
    "log_run_properties",
    "log_series",
    "log_static_scene",
    "log_vertex_positions",
    "log_view_coordinates",
    "mode_animation",
    "mode_blueprint",
    "new_recording",
    "read_properties",
    "read_series",
    "read_vertex_positions",
    "record_mode",
    "record_transient",
    "rerun_executable",
    "rrd_bytes",
    "save_rrd",
    "solver_version",
    "start_live",
    "stop_viewers",
    "transient_blueprint",
    "transient_properties",
    "turbo_colours",
    "vertex_normals",
]
