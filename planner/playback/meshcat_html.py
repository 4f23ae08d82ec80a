"""Self-contained HTML pages of a scene and its animation: meshcat commands recorded, no server, no network."""

from __future__ import annotations

import base64
import html as html_lib
import os
import tempfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import umsgpack
from numpy.typing import ArrayLike

from ..exceptions import PlannerError
from ..files import output_mode
from .meshcat_commands import RecordingWindow, prepare_scene, send_scene, viewer_js, visualizer
from .overlay import OVERLAY_JS, ViewSpec
from .visuals import Keyframes, VisualShape

__all__ = ["OutputError", "Recording", "record", "record_scene", "write_html"]


class OutputError(PlannerError, FileNotFoundError):
    """An output file cannot be written where it was asked for."""

_HTML_HEAD = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
"""

# Commands are decoded and applied synchronously, in recording order (meshcat's own
# static page fetches data: URLs, whose completion order is not guaranteed).
_HTML_TAIL = """</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {
  var commands = [
COMMANDS
  ];
  for (var i = 0; i < commands.length; i++) {
    var s = atob(commands[i]);
    var bytes = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) { bytes[j] = s.charCodeAt(j); }
    viewer.handle_command_bytearray(bytes);
  }
})();
</script>
<script>
OVERLAY
</script>
</body>
</html>
"""


@dataclass(frozen=True, eq=False)
class Recording:
    """The meshcat commands that draw a scene and its animation, in sending order."""

    commands: tuple[dict[str, Any], ...]
    """Lowered meshcat commands (``set_object``, ``set_transform``, ``set_animation``) as
    the viewer receives them after msgpack decoding; numeric arrays are `umsgpack.Ext`."""

    def html(self, title: str = "parakin") -> str:
        """A self-contained HTML page (viewer JS inlined, no network) showing the scene."""
        blobs = ",\n".join('"' + base64.b64encode(umsgpack.packb(c)).decode("ascii") + '"' for c in self.commands)
        return (
            _HTML_HEAD.format(title=html_lib.escape(title))
            + viewer_js()
            + "\n"
            + _HTML_TAIL.replace("COMMANDS", blobs).replace("OVERLAY", OVERLAY_JS)
        )


def record(
    shapes: Iterable[VisualShape],
    static_poses: Mapping[str, ArrayLike] | None = None,
    keyframes: Keyframes | None = None,
    fps: float = 30.0,
    *,
    loop: bool = True,
    play: bool = True,
    view: ViewSpec | None = None,
) -> Recording:
    """Record the meshcat commands drawing `shapes` and animating them, without a server.

    Geometry is sent once; the animation carries only transforms. The keyframes are
    resampled onto the grid `frame_times(keyframes.duration, fps)` (translations
    linearly, rotations by slerp; the first and last samples are the given first and last
    poses), so the page holds ``ceil(duration * fps) + 1`` samples per animated shape
    whatever the number of keyframes. Keyframes lying on that grid are reproduced
    exactly; three.js interpolates the same way between samples. Animation time 0 is
    ``keyframes.times[0]`` and the viewer's animation duration is ``keyframes.duration``.

    Args:
        shapes: Shapes to draw; paths must be unique and not nested.
        static_poses: Shape path -> (4, 4) world-from-shape for shapes that do not move.
            Shapes neither here nor in `keyframes` sit at the identity.
        keyframes: Motion of the moving shapes, or None for a still scene.
        fps: Sampling rate of the recorded animation [1/s].
        loop: Repeat the animation forever (otherwise it plays once).
        play: Start playing when the page loads.
        view: Camera, labels, legend and clock of the page (:mod:`planner.playback.overlay`);
            None keeps meshcat's default camera.

    Returns:
        The recording; `Recording.html()` gives the page.

    Raises:
        AnimationError: On any invalid shape, pose, path or rate.
    """
    scene = prepare_scene(shapes, static_poses, keyframes, fps)
    window = RecordingWindow()
    send_scene(visualizer(window), scene, play=play, loop=loop, view=view)
    return Recording(tuple(window.commands))


def record_scene(
    shapes: Iterable[VisualShape],
    static_poses: Mapping[str, ArrayLike] | None = None,
    keyframes: Keyframes | None = None,
    fps: float = 30.0,
    *,
    loop: bool = True,
    play: bool = True,
    title: str = "parakin",
    view: ViewSpec | None = None,
) -> str:
    """Self-contained HTML page of the scene and its animation; see `record`."""
    return record(shapes, static_poses, keyframes, fps, loop=loop, play=play, view=view).html(title)


def write_html(path: str | os.PathLike[str], html: str) -> Path:
    """Write `html` to `path` atomically: readers see the old file or the whole new one.

    Missing folders are created (like the trajectory's and the plots'); a folder that
    cannot be created is an :class:`OutputError` naming it.
    The text goes to a temporary file in the same directory, is flushed to disk and then
    renamed over `path`; on any failure the temporary file is removed and `path` is left
    as it was.

    Returns:
        The path written.
    """
    target = Path(path)
    directory = target.parent
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"cannot write {target}: folder {str(directory)!r} cannot be created "
                          f"({e.strerror or e}); give a file in a folder you can write") from None
    mode = output_mode(target)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(html)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp_name, mode)
        os.replace(tmp_name, target)
    except BaseException:
        try:
            os.unlink(tmp_name)
        except FileNotFoundError:
            pass
        raise
    return target
