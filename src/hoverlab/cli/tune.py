"""``hoverlab tune``: the interactive PID/LQR tuner in the browser."""

from __future__ import annotations

HELP = "interactive PID/LQR tuner for the planar quadrotor in the browser (needs the tune extra: Bokeh)"


def add_arguments(p):
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default %(default)s, this machine only; anything else exposes the "
                        "tuner to the network and prints a warning)")
    p.add_argument("--port", type=int, default=5006, help="port (default %(default)s)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser tab")
    p.add_argument("--json", action="store_true", help="errors as one JSON document")


def run(args) -> int:
    from ..tune._server import serve

    serve(args.host, args.port, open_browser=not args.no_browser)
    return 0
