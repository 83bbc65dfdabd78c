"""Serve the tuner with Bokeh's own server: local, offline (BokehJS comes from the server, not a CDN)."""

from __future__ import annotations

import os
import sys

from .._validate import HoverlabError

LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")
INSTALL_HINT = 'pip install "hoverlab[tune]"   (or: pip install "bokeh>=3.4")'


def require_bokeh():
    """Import Bokeh or say exactly what to install."""
    try:
        import bokeh  # noqa: F401
    except ImportError:
        raise HoverlabError(f"hoverlab tune needs Bokeh, which is not installed. Install the tune extra: "
                            f"{INSTALL_HINT}") from None


def serve(host: str = "127.0.0.1", port: int = 5006, open_browser: bool = True, stream=None) -> None:
    """Run the tuner until interrupted. ``host`` other than a loopback address exposes it on the network
    (a warning says so); ``port`` 1..65535."""
    stream = stream or sys.stdout
    if not isinstance(port, int) or not 0 < port < 65536:
        raise HoverlabError(f"--port must be an integer in 1..65535, got {port!r}")
    if not host or any(c.isspace() for c in host):
        raise HoverlabError(f"--host must be a host name or IP address, got {host!r}")
    require_bokeh()
    os.environ["BOKEH_RESOURCES"] = "server"  # BokehJS from this server: no CDN, works offline
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server

    from ._app import build_document

    if host not in LOCAL_HOSTS:
        print(f"hoverlab tune: warning: listening on {host}:{port} exposes the tuner to every machine that can "
              "reach this one (no authentication). Use the default --host 127.0.0.1 unless you mean it.",
              file=sys.stderr, flush=True)
        origins = ["*"]
    else:
        origins = [f"127.0.0.1:{port}", f"localhost:{port}"]
    try:
        server = Server({"/": Application(FunctionHandler(build_document))}, address=host, port=port,
                        allow_websocket_origin=origins, num_procs=1)
    except OSError as exc:
        raise HoverlabError(f"cannot listen on {host}:{port} ({exc.strerror or exc}); pick another --port") from None
    server.start()
    shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
    url = f"http://{shown}:{port}/"
    print(f"hoverlab tune: serving at {url}  (Ctrl+C to stop)", file=stream, flush=True)
    if open_browser:
        import webbrowser

        server.io_loop.add_callback(webbrowser.open, url)
    try:
        server.io_loop.start()
    finally:
        server.stop()
