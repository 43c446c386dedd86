"""The explorer's Transient tab (:class:`TransientPanel`): the loaded, rolling tyre on a road, in
the time domain; one module per part (road form, run control, view and playback, presentation,
recording), glued in :mod:`.panel`."""

from .panel import TransientPanel
from .present import TimeSeriesPlot
from .road_form import ROAD_KINDS, make_road, road_spec
from .run_control import MAX_FRAMES, MAX_STEPS, RunRequest, TransientRun, output_interval

__all__ = [
    "MAX_FRAMES",
    "MAX_STEPS",
    "ROAD_KINDS",
    "RunRequest",
    "TimeSeriesPlot",
    "TransientPanel",
    "TransientRun",
    "make_road",
    "output_interval",
    "road_spec",
]
