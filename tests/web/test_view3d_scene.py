"""The 3D view's scene, built on a real viser server from the campus map (no browser)."""

from __future__ import annotations

import math
from dataclasses import replace

import httpx
import pytest

from sim.tunnel_map import load_map, map_to_dict, shipped_map_path
from tests.web.view3d_support import robot_message, serve_campus, trip_message
from web.view3d.api import ViewError, fetch_map
from web.view3d.campus import campus_map, straight_map
from web.view3d.fleet import FleetState, apply_event
from web.view3d.robots import RobotMarkers, robot_caption
from web.view3d.routes import RouteLines, route_polyline
from web.view3d.scene import CLOSED_FLOOR, OPEN_FLOOR, build_scene, node_caption


@pytest.fixture
def viser_server():
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture(scope="module")
def carleton():
    return load_map(shipped_map_path("carleton"))


def test_the_campus_has_a_tunnel_per_map_tunnel_and_a_label_per_node(viser_server, carleton):
    closed = carleton.tunnels[3]
    m = replace(carleton, tunnels=tuple(
        replace(t, open=False) if t is closed else t for t in carleton.tunnels))
    campus = build_scene(viser_server.scene, m, light=True)
    assert sorted(campus.tunnels) == sorted(t.label for t in m.tunnels)
    for tunnel in m.tunnels:
        drawing = campus.tunnels[tunnel.label]
        boxes = len(drawing.walls.vertices) // 8  # a wall is a box of 8 corners
        assert boxes == 2 * (len(tunnel.via) + 1), tunnel.label  # both sides, each stretch
        expected = CLOSED_FLOOR if tunnel.label == closed.label else OPEN_FLOOR
        assert tuple(drawing.floor.color) == expected, tunnel.label
    assert set(campus.labels) == {node.name for node in m.nodes}
    assert campus.labels["Loeb"].text == "Loeb"
    assert campus.labels["Robertson"].text == "Robertson · Robertson (Pigiarvik)"
    assert set(campus.beacons) == {node.name for node in m.nodes}
    assert set(campus.docks) == {n.name for n in m.nodes if n.kind == "destination"}


def test_closing_and_reopening_a_tunnel_recolours_its_floor(viser_server, carleton):
    campus = build_scene(viser_server.scene, carleton, light=True)
    campus.show_closed(frozenset({"Loeb-Southam"}))
    assert tuple(campus.tunnels["Loeb-Southam"].floor.color) == CLOSED_FLOOR
    assert tuple(campus.tunnels["Loeb-Steacie"].floor.color) == OPEN_FLOOR
    campus.show_closed(frozenset())
    assert tuple(campus.tunnels["Loeb-Southam"].floor.color) == OPEN_FLOOR


def test_a_bent_tunnel_is_walled_along_its_bend(viser_server, carleton):
    campus = build_scene(viser_server.scene, carleton, light=True)
    bent = next(t for t in carleton.tunnels if t.via)
    walls = campus.tunnels[bent.label].walls.vertices
    bend_x, bend_y = bent.via[0]
    nearest = min(math.hypot(x - bend_x, y - bend_y) for x, y, _z in walls)
    assert nearest < carleton.width_of(bent)  # a wall corner near the bend, not a straight cut


def test_robots_stand_at_their_pose_else_their_last_beacon(viser_server, carleton):
    markers = RobotMarkers(viser_server.scene, carleton, light=True)
    state = FleetState()
    state = apply_event(state, "robot", robot_message(1, "atlas", pose=None, last_beacon="Nicol"))
    state = apply_event(state, "robot", robot_message(2, "iris", pose={"x": 5, "y": 7, "yaw": 0}))
    state = apply_event(state, "robot", robot_message(3, "lost", last_beacon=None, home=None))
    markers.show(state)
    assert tuple(markers.markers[1].frame.position) == (340.0, 100.0, 0.0)
    assert tuple(markers.markers[2].frame.position) == (5.0, 7.0, 0.0)
    assert not markers.markers[3].frame.visible
    moved = apply_event(state, "robot", robot_message(2, "iris", pose={"x": 9, "y": 7,
                                                                    "yaw": math.pi / 2}))
    markers.show(moved)
    marker = markers.markers[2]
    assert tuple(marker.frame.position) == (9.0, 7.0, 0.0)
    assert marker.frame.wxyz == pytest.approx((math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)))
    assert marker.label.text == robot_caption(moved.robots[2]) == "iris · idle 90%"


def test_node_captions_name_the_building_a_dock_name_hides(carleton):
    captions = {node.name: node_caption(node) for node in carleton.nodes}
    assert captions["LoebDock"] == "LoebDock" and captions["AzrieliToryDock"] == "AzrieliToryDock"
    assert captions["UCDock"] == "UCDock · UC (Nideyinan)"


def api_map(m, closed=()) -> dict:
    """A map as `GET /api/v1/map` gives it: nodes and tunnels, no bends, no obstacles."""
    data = map_to_dict(m)
    tunnels = [{k: t[k] for k in ("a", "side_a", "b", "side_b", "length_m")} |
               {"id": i, "width_m": t.get("width_m"), "open": i not in closed}
               for i, t in enumerate(data["tunnels"])]
    return {"id": 1, "name": m.name, "revision": 1, "tunnel_width_m": m.tunnel_width_m,
            "buildings": {}, "nodes": data["nodes"], "tunnels": tunnels}


def test_the_server_map_gets_the_shipped_bends_and_its_own_closed_tunnels(carleton):
    m = campus_map(api_map(carleton, closed={4}))
    assert [t.via for t in m.tunnels] == [t.via for t in carleton.tunnels]
    assert m.obstacles == carleton.obstacles
    assert [t.open for t in m.tunnels] == [i != 4 for i in range(len(carleton.tunnels))]


def test_an_unknown_map_is_drawn_straight_from_the_server(carleton):
    data = api_map(carleton) | {"name": "elsewhere"}
    m = campus_map(data)
    assert m == straight_map(data) and all(not t.via for t in m.tunnels)
    assert [n.position for n in m.nodes] == [n.position for n in carleton.nodes]


def test_a_map_file_that_is_not_the_servers_map_is_refused(carleton):
    maze = api_map(load_map(shipped_map_path("test-maze")))
    with pytest.raises(ViewError, match="not the server's map 'test-maze'"):
        campus_map(maze, shipped_map_path("carleton"))


@pytest.fixture
def campus(tmp_path):
    with serve_campus(tmp_path) as running:
        yield running


def test_the_map_comes_from_the_server_with_the_key(campus):
    data = fetch_map(campus.live.url, campus.key)
    assert data["name"] == "carleton" and len(data["tunnels"]) == 27
    with pytest.raises(ViewError, match="401.*--key"):
        fetch_map(campus.live.url, None)
    with pytest.raises(ViewError, match="cannot reach"):
        fetch_map("http://127.0.0.1:9", campus.key, timeout_s=2)
    assert httpx.get(campus.live.url + "/api/v1/map").status_code == 401


def test_a_report_redraws_only_the_robot_that_changed(viser_server, carleton):
    markers = RobotMarkers(viser_server.scene, carleton, light=True)
    state = apply_event(FleetState(), "robot", robot_message(1, "atlas"))
    state = apply_event(state, "robot", robot_message(2, "iris"))
    markers.show(state)
    for marker in markers.markers.values():
        marker.label.text = "untouched"
    markers.show(apply_event(state, "robot", robot_message(2, "iris", battery=0.5)))
    assert markers.markers[1].label.text == "untouched"
    assert markers.markers[2].label.text == "iris · idle 50%"


def test_a_route_follows_the_bends_of_its_tunnels_either_way(carleton):
    bent = next(t for t in carleton.tunnels if t.via)
    a, b = carleton.node(bent.a).position, carleton.node(bent.b).position
    assert route_polyline(carleton, (bent.a, bent.b)) == [a, *bent.via, b]
    assert route_polyline(carleton, (bent.b, bent.a)) == [b, *reversed(bent.via), a]


def test_a_robots_route_is_drawn_while_it_drives_and_removed_after(viser_server, carleton):
    lines = RouteLines(viser_server.scene, carleton)
    state = apply_event(FleetState(), "trip", trip_message(4, [("active", ["Loeb", "Southam"])]))
    lines.show(state)
    points = lines.lines[1].points
    assert points.shape == (1, 2, 3) and tuple(points[0, 1, :2]) == (0.0, 120.0)
    lines.show(apply_event(state, "trip", trip_message(4, [("active", ["Loeb", "Nowhere"])])))
    assert 1 not in lines.lines  # a route off this map is not drawn
    lines.show(FleetState())
    assert lines.lines == {}
