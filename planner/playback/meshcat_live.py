"""The live meshcat viewer: a server in a child process, a browser URL, cleaned up reliably."""

from __future__ import annotations

import atexit
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterable, Mapping
from types import FrameType, TracebackType
from typing import Any

import umsgpack
import zmq
from numpy.typing import ArrayLike

from ..exceptions import PlannerError
from .meshcat_commands import PackedAnimation, prepare_scene, send_scene, viewer_js_path, visualizer
from .overlay import OVERLAY_JS, ViewSpec
from .visuals import Keyframes, VisualShape

__all__ = ["LiveViewer", "ViewerError"]


class ViewerError(PlannerError, RuntimeError):
    """The live meshcat server could not be started or stopped answering."""


# Runs meshcat's server in a child process that exits as soon as its stdin reaches end of
# file, i.e. when the parent closes the pipe or dies in any way (even SIGKILL). meshcat's
# own launcher starts the server in a new session and leaks it when the parent is killed.
# The page it serves is meshcat's with the overlay script of planner.playback.overlay: its
# folder (argv[1], made by the parent) replaces meshcat's viewer folder.
_SERVER_BOOTSTRAP = """
import os, shutil, sys, threading

page = sys.argv[1]

def _exit_with_parent():
    try:
        while os.read(0, 4096):
            pass
    finally:
        shutil.rmtree(page, ignore_errors=True)
        os._exit(0)

threading.Thread(target=_exit_with_parent, daemon=True).start()
sys.argv = ["meshcat-server"]
import meshcat.servers.zmqserver as server
server.VIEWER_ROOT = page
server.main()
"""

_LIVE_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>parakin</title>
<style>
body { margin: 0; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script type="text/javascript" src="main.min.js"></script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
try { viewer.connect(); } catch (e) { console.info("Not connected to the meshcat server: ", e); }
</script>
<script>
OVERLAY
</script>
</body>
</html>
"""


def _page_folder() -> str:
    """A folder holding the live page: a copy of meshcat's viewer script and its page with the overlay.

    A copy, not a link: the server refuses files that resolve outside its folder.
    """
    folder = tempfile.mkdtemp(prefix="parakin-viewer-")
    js = viewer_js_path()
    shutil.copyfile(js, os.path.join(folder, js.name))
    with open(os.path.join(folder, "index.html"), "w", encoding="utf-8") as f:
        f.write(_LIVE_PAGE.replace("OVERLAY", OVERLAY_JS))
    return folder

_registry_lock = threading.Lock()
_live_viewers: set[LiveViewer] = set()
_previous_sigterm: Any = None
_sigterm_installed = False


def _close_all_viewers() -> None:
    with _registry_lock:
        viewers = list(_live_viewers)
    for viewer in viewers:
        viewer.close()


atexit.register(_close_all_viewers)


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    """Stop every live server, then exit as SIGTERM asks (or defer to the prior handler)."""
    previous = _previous_sigterm
    _close_all_viewers()
    if callable(previous):
        previous(signum, frame)
        return
    raise SystemExit(128 + signum)


def _register(viewer: LiveViewer) -> None:
    global _previous_sigterm, _sigterm_installed
    with _registry_lock:
        _live_viewers.add(viewer)
        if _sigterm_installed or threading.current_thread() is not threading.main_thread():
            return  # off the main thread the stdin watchdog still ends the server
        current = signal.getsignal(signal.SIGTERM)
        if current is signal.SIG_IGN:
            return
        _previous_sigterm = current
        signal.signal(signal.SIGTERM, _on_sigterm)
        _sigterm_installed = True


def _unregister(viewer: LiveViewer) -> None:
    global _previous_sigterm, _sigterm_installed
    with _registry_lock:
        _live_viewers.discard(viewer)
        if _live_viewers or not _sigterm_installed:
            return
        if threading.current_thread() is not threading.main_thread():
            return
        if signal.getsignal(signal.SIGTERM) is _on_sigterm:
            previous = _previous_sigterm
            signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)
        _previous_sigterm = None
        _sigterm_installed = False


class _ZmqWindow:
    """meshcat window talking to the server over zmq, never waiting longer than `timeout`."""

    def __init__(self, zmq_url: str, timeout: float, proc: subprocess.Popen[bytes]) -> None:
        self.zmq_url = zmq_url
        self.timeout = timeout
        self._proc = proc
        self._context = zmq.Context()
        self._socket: zmq.Socket[bytes] | None = None

    def _connect(self) -> zmq.Socket[bytes]:
        if self._socket is None:
            sock = self._context.socket(zmq.REQ)
            ms = max(1, int(self.timeout * 1000))
            sock.setsockopt(zmq.LINGER, 0)
            sock.setsockopt(zmq.RCVTIMEO, ms)
            sock.setsockopt(zmq.SNDTIMEO, ms)
            sock.connect(self.zmq_url)
            self._socket = sock
        return self._socket

    def _drop_socket(self) -> None:
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None

    def send(self, command: Any) -> None:
        data = command.lower()
        frames = [data["type"].encode(), data["path"].encode(), umsgpack.packb(data)]
        if self._proc.poll() is not None:
            raise ViewerError(f"the meshcat server exited with code {self._proc.returncode}; open a new LiveViewer")
        sock = self._connect()
        try:
            sock.send_multipart(frames)
            reply = sock.recv()
        except zmq.Again:
            # A REQ socket that missed its reply cannot send again: start afresh next time.
            self._drop_socket()
            state = "still running" if self._proc.poll() is None else f"exited with code {self._proc.returncode}"
            raise ViewerError(
                f"the meshcat server at {self.zmq_url} did not answer '{data['type']}' within"
                f" {self.timeout} s (server process {state}); raise LiveViewer(timeout=...)"
                " for very large scenes"
            ) from None
        if reply != b"ok":
            raise ViewerError(f"the meshcat server refused '{data['type']}': {reply!r}")

    def close(self) -> None:
        self._drop_socket()
        self._context.term()


class LiveViewer:
    """A meshcat server in a child process, with a browser URL, cleaned up reliably.

    Use it as a context manager::

        with LiveViewer() as viewer:
            print(viewer.url)
            viewer.show(shapes, static_poses, keyframes)

    The server stops on `close()`, on leaving the ``with`` block (normally, by an
    exception or Ctrl-C), at interpreter exit and on SIGTERM (a handler stops the servers,
    then exits with status 143 or calls the handler that was installed before). Should
    the parent die without running any of those (SIGKILL), the server notices its stdin
    closing and exits by itself. Every request to the server times out after `timeout`
    seconds with a `ViewerError` instead of blocking.
    """

    def __init__(self, *, timeout: float = 10.0, startup_timeout: float = 30.0) -> None:
        """Start the server and wait until it announces its URLs.

        Args:
            timeout: Longest wait for any one reply from the server [s].
            startup_timeout: Longest wait for the server to start [s].

        Raises:
            ViewerError: If the server does not start in time or exits early.
        """
        self._timeout = float(timeout)
        self._proc: subprocess.Popen[bytes] | None = None
        self._window: _ZmqWindow | None = None
        self._log_fd: int | None = None
        self._page: str | None = None
        self.url = ""
        """Address of the viewer page for a browser, e.g. ``http://127.0.0.1:7000/static/``."""
        self.zmq_url = ""
        """Address of the server's command socket, e.g. ``tcp://127.0.0.1:6000``."""
        try:
            self._start(float(startup_timeout))
        except BaseException:
            self.close()
            raise

    def _start(self, startup_timeout: float) -> None:
        # The server's output goes to an already unlinked file: nothing to drain, nothing
        # left on disk, and the first lines can be read back with pread.
        fd, log_name = tempfile.mkstemp(prefix="parakin-meshcat-", suffix=".log")
        os.unlink(log_name)
        self._log_fd = fd
        self._page = _page_folder()
        self._proc = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_BOOTSTRAP, self._page],
            stdin=subprocess.PIPE,
            stdout=fd,
            stderr=fd,
            start_new_session=True,  # Ctrl-C in a terminal reaches us, not the server
            close_fds=True,
        )
        _register(self)
        deadline = time.monotonic() + startup_timeout
        while True:
            text = self._log_text()
            zmq_match = re.search(r"^zmq_url=(\S+)$", text, re.MULTILINE)
            web_match = re.search(r"^web_url=(\S+)$", text, re.MULTILINE)
            if zmq_match and web_match:
                break
            if self._proc.poll() is not None:
                raise ViewerError(
                    f"the meshcat server exited with code {self._proc.returncode} while"
                    f" starting; its output:\n{text[-2000:]}"
                )
            if time.monotonic() > deadline:
                raise ViewerError(
                    f"the meshcat server did not report its URLs within {startup_timeout} s;"
                    f" its output:\n{text[-2000:]}"
                )
            time.sleep(0.02)
        self.zmq_url = zmq_match.group(1)
        self.url = web_match.group(1)
        self._window = _ZmqWindow(self.zmq_url, self._timeout, self._proc)
        self._vis = visualizer(self._window)

    def _log_text(self) -> str:
        if self._log_fd is None:
            return ""
        return os.pread(self._log_fd, 1 << 16, 0).decode("utf-8", "replace")

    @property
    def pid(self) -> int | None:
        """Process id of the server, or None once closed."""
        return None if self._proc is None else self._proc.pid

    @property
    def running(self) -> bool:
        """Whether the server process is alive."""
        return self._proc is not None and self._proc.poll() is None

    def show(
        self,
        shapes: Iterable[VisualShape],
        static_poses: Mapping[str, ArrayLike] | None = None,
        keyframes: Keyframes | None = None,
        fps: float = 30.0,
        *,
        loop: bool = True,
        play: bool = True,
        view: ViewSpec | None = None,
    ) -> None:
        """Replace what the viewer shows; arguments as for `record`.

        Raises:
            AnimationError: On invalid input (nothing is sent then).
            ViewerError: If the viewer is closed or the server does not answer.
        """
        scene = prepare_scene(shapes, static_poses, keyframes, fps)
        if self._window is None or not self.running:
            raise ViewerError("this LiveViewer is closed or its server has exited")
        self._vis.delete()
        send_scene(self._vis, scene, play=play, loop=loop, view=view)
        if scene.animation is None:
            # Drop an animation left by a previous show(); the server keeps it otherwise.
            self._vis.set_animation(PackedAnimation(fps, 0.0), play=False)

    def close(self) -> None:
        """Stop the server and release its ports; safe to call more than once."""
        window, self._window = self._window, None
        if window is not None:
            window.close()
        proc, self._proc = self._proc, None
        if proc is not None:
            if proc.stdin is not None:
                try:
                    proc.stdin.close()  # the server's watchdog exits on end of file
                except OSError:
                    pass
            try:
                proc.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                proc.terminate()
                try:
                    proc.wait(timeout=3.0)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
        if self._log_fd is not None:
            os.close(self._log_fd)
            self._log_fd = None
        if self._page is not None:
            shutil.rmtree(self._page, ignore_errors=True)
            self._page = None
        _unregister(self)

    def __enter__(self) -> LiveViewer:
        """Return the running viewer."""
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Stop the server, whatever ended the block."""
        self.close()

    def __del__(self) -> None:
        """Stop the server of a viewer dropped without `close()`."""
        if getattr(self, "_proc", None) is not None:
            self.close()

    def __repr__(self) -> str:
        """Show the URL while running."""
        state = f"url={self.url!r}" if self.running else "closed"
        return f"LiveViewer({state})"
