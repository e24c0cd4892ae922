"""The 3D fleet view (viser): the tunnels, beacons, docks and robots, live from the stream.

`start_view` is the entry point (`hermes view` and `hermes demo` call it); viser is imported
only when a view starts, so importing this package stays light.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from web.view3d.app import ViewHandle


def start_view(
    server_url: str, key: str | None = None, host: str = "127.0.0.1", port: int = 8080,
    light: bool = False, map_file: str | Path | None = None, map_poll_s: float = 5.0,
) -> ViewHandle:
    """Starts the 3D view of the server at `server_url` on `host:port`; `.stop()` ends it."""
    from web.view3d.app import start_view as start

    return start(server_url, key, host, port, light, map_file, map_poll_s)
