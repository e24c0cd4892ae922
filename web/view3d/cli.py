"""`hermes view`: the 3D fleet view beside a running dispatch server."""

from __future__ import annotations

import os
import sys
import threading


def register(subparsers) -> None:
    """Adds `hermes view` to the console script."""
    view = subparsers.add_parser(
        "view", help="the 3D fleet view (viser) of a running dispatch server",
        description="Serves a 3D view of the tunnels, beacons, docks and robots, moving live "
                    "from the dispatch server's stream, with a panel listing the fleet and the "
                    "open deliveries. It reconnects when the stream drops. Open the printed "
                    "address in a browser.")
    view.add_argument("--server", default="http://127.0.0.1:8000", metavar="URL",
                      help="the dispatch server (%(default)s)")
    view.add_argument("--key", default=os.environ.get("HERMES_API_KEY"), metavar="KEY",
                      help="a staff API key (`hermes keys create`); default $HERMES_API_KEY")
    view.add_argument("--host", default="127.0.0.1", help="address to listen on (%(default)s)")
    view.add_argument("--port", type=int, default=8080, help="port (%(default)s; 0: any free)")
    view.add_argument("--map", dest="map_file", metavar="FILE",
                      help="the server's map file, for the tunnels' bends and obstacles "
                           "(default: the shipped map of the same name, if any)")
    view.add_argument("--light", action="store_true",
                      help="a light scene: no shadows, no environment map (software WebGL)")
    view.set_defaults(handler=cmd_view)


def cmd_view(args) -> int:
    """Runs the view until Ctrl-C."""
    from web.view3d import start_view
    from web.view3d.api import ViewError

    try:
        handle = start_view(args.server, args.key, args.host, args.port, args.light,
                            args.map_file)
    except ViewError as exc:
        print(f"hermes view: error: {exc}", file=sys.stderr)
        return 1
    print(f"Hermes 3D view of {args.server}: {handle.url} (Ctrl-C stops it)", flush=True)
    try:
        _wait_for_stop_signal()
    finally:
        print("hermes view: stopping", flush=True)
        handle.stop()
    return 0


def _wait_for_stop_signal() -> None:
    """Blocks until Ctrl-C (SIGINT) or SIGTERM."""
    import signal

    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    while not stop.wait(1.0):  # a timed wait, so signals are handled promptly
        pass
