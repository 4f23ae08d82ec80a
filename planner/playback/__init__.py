"""The playback room: what people look at — meshcat (live and HTML), scene visuals from trajectories, plots."""

from .meshcat_html import Recording, record, record_scene, write_html
from .meshcat_live import LiveViewer, ViewerError
from .plan_outputs import Progress, plan_and_write
from .plots import plot_margins, plot_measure_map
from .scene_view import scene_visuals, write_animation_html, write_outputs
from .visuals import AnimationError, Keyframes, ShapeKind, VisualShape, frame_times

__all__ = [
    "AnimationError", "Keyframes", "LiveViewer", "Progress", "Recording", "ShapeKind", "ViewerError",
    "VisualShape", "frame_times", "plan_and_write", "plot_margins", "plot_measure_map", "record", "record_scene",
    "scene_visuals", "write_animation_html", "write_html", "write_outputs",
]
