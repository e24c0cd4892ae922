"""The 3D fleet view: a viser server beside the dispatch server, following its stream."""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

import viser

from web.view3d.api import fetch_map
from web.view3d.campus import campus_map
from web.view3d.feed import FleetFeed
from web.view3d.fleet import FleetState, with_map
from web.view3d.panel import FleetPanel
from web.view3d.robots import RobotMarkers
from web.view3d.routes import RouteLines
from web.view3d.scene import CampusScene, build_scene


@dataclass
class ViewHandle:
    """A running view: its address, its scene and fleet state, and how to stop it."""

    server: viser.ViserServer
    host: str
    campus: CampusScene
    robots: RobotMarkers
    routes: RouteLines
    panel: FleetPanel
    feed: FleetFeed

    @property
    def port(self) -> int:
        """The port the view listens on (the one chosen when 0 was asked for)."""
        return self.server.get_port()

    @property
    def url(self) -> str:
        """The address to open in a browser."""
        return f"http://{self.host}:{self.port}/"

    @property
    def state(self) -> FleetState:
        """The fleet as the view last saw it."""
        return self.feed.state

    def stop(self) -> None:
        """Stops following the stream and closes the viser server."""
        self.feed.stop()
        self.server.stop()


def start_view(
    server_url: str, key: str | None = None, host: str = "127.0.0.1", port: int = 8080,
    light: bool = False, map_file: str | Path | None = None, map_poll_s: float = 5.0,
) -> ViewHandle:
    """Starts the view of the server at `server_url` (staff API key `key`) on `host:port`;
    the map is read again every `map_poll_s` for tunnels closed or reopened."""
    api_map = fetch_map(server_url, key)
    m = campus_map(api_map, map_file)
    server = viser.ViserServer(host=host, port=port, label="Hermes fleet", verbose=False)
    try:
        campus = build_scene(server.scene, m, light=light)
        _aim_camera(server, campus)
        robots, routes = RobotMarkers(server.scene, m, light=light), RouteLines(server.scene, m)
        panel = FleetPanel(server.gui, server_url)
    except BaseException:
        server.stop()
        raise
    feed = FleetFeed(server_url, key, _redraw(campus, robots, routes, panel), map_poll_s,
                     initial=with_map(FleetState(), api_map))
    feed.start()
    return ViewHandle(server, host, campus, robots, routes, panel, feed)


def _redraw(campus: CampusScene, robots: RobotMarkers, routes: RouteLines, panel: FleetPanel):
    """The feed's callback: tunnels, robots, routes and the panel redrawn, one change at a
    time."""
    lock = threading.Lock()

    def redraw(state: FleetState) -> None:
        with lock:
            campus.show_closed(state.closed_tunnels)
            robots.show(state)
            routes.show(state)
            panel.show(state)

    return redraw


def _aim_camera(server: viser.ViserServer, campus: CampusScene) -> None:
    """The first camera: above the south of the campus, looking at its middle."""
    b = campus.bounds
    cx, cy = (b["x_min"] + b["x_max"]) / 2, (b["y_min"] + b["y_max"]) / 2
    span = max(b["x_max"] - b["x_min"], b["y_max"] - b["y_min"])
    server.initial_camera.look_at = (cx, cy, 0.0)
    server.initial_camera.position = (cx, cy - 0.7 * span, 0.65 * span)
    server.initial_camera.up = (0.0, 0.0, 1.0)
