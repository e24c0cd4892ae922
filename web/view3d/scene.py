"""The static campus in viser: tunnel floors and walls, node labels, beacons, docks, lights."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sim import geometry
from sim.tunnel_map import TunnelMap
from sim.world import BEACON_HEIGHT_M, build_world
from web.view3d.meshes import box_mesh, strip_mesh, wall_boxes_mesh

OPEN_FLOOR = (150, 150, 150)
CLOSED_FLOOR = (215, 60, 45)
WALL = (226, 214, 190)
BEACON = (40, 110, 230)
DOCK = (40, 160, 80)
LABEL_HEIGHT_M = BEACON_HEIGHT_M + 1.0


@dataclass
class TunnelDrawing:
    """One map tunnel in the scene: its floor (red when closed) and its two walls."""

    floor: Any
    walls: Any
    open: bool


@dataclass
class CampusScene:
    """The handles of the static scene, by the map's names."""

    map: TunnelMap
    bounds: dict[str, float]
    tunnels: dict[str, TunnelDrawing] = field(default_factory=dict)
    labels: dict[str, Any] = field(default_factory=dict)
    beacons: dict[str, Any] = field(default_factory=dict)
    docks: dict[str, Any] = field(default_factory=dict)

    def show_closed(self, closed: frozenset[str]) -> None:
        """Colours the floor of each closed tunnel red, and of each open one grey."""
        for label, drawing in self.tunnels.items():
            is_open = label not in closed
            if drawing.open != is_open:
                drawing.floor.color = OPEN_FLOOR if is_open else CLOSED_FLOOR
                drawing.open = is_open


def build_scene(scene, m: TunnelMap, *, light: bool = False) -> CampusScene:
    """Draws the campus of map `m` on a viser scene; `light` drops shadows and the environment."""
    exported = build_world(m).export_geometry()
    campus = CampusScene(map=m, bounds=exported["bounds"])
    _configure(scene, light)
    node_walls, tunnel_walls = _split_walls(m, exported["walls"])
    scene.add_mesh_simple("/campus/junctions", *wall_boxes_mesh(node_walls), color=WALL,
                          cast_shadow=not light, receive_shadow=not light)
    for tunnel, walls in zip(m.tunnels, tunnel_walls, strict=True):
        campus.tunnels[tunnel.label] = _tunnel(scene, m, tunnel, walls, light)
    for node in m.nodes:
        campus.labels[node.name] = _node_label(scene, node)
    for beacon in exported["beacons"]:
        campus.beacons[beacon["name"]] = _beacon(scene, beacon)
    for dock in exported["docks"]:
        campus.docks[dock["node"]] = _dock(scene, dock)
    _obstacles(scene, exported, light)
    return campus


def _configure(scene, light: bool) -> None:
    """Z up, lights; the full scene adds an environment map and shadows, the light one a cheap
    hemisphere light in their place (faces turned from the sun stay readable)."""
    scene.set_up_direction("+z")
    scene.configure_environment_map(None if light else "warehouse", environment_intensity=0.6)
    scene.configure_default_lights(True, cast_shadow=not light)
    if light:
        scene.add_light_hemisphere("/lights/sky", sky_color=(255, 255, 255),
                                   ground_color=(150, 140, 130), intensity=1.2)


def _split_walls(m: TunnelMap, walls: list[dict]) -> tuple[list[dict], list[list[dict]]]:
    """The export's walls, junction walls first, then each tunnel's two sides in map order."""
    count = len(geometry.node_walls(m, geometry.node_half_sizes_m(m)))
    junctions, rest, per_tunnel = walls[:count], walls[count:], []
    for tunnel in m.tunnels:
        pieces = 2 * (len(tunnel.via) + 1)  # two sides, one wall per straight stretch
        per_tunnel.append(rest[:pieces])
        rest = rest[pieces:]
    if rest or any(not w for w in per_tunnel):
        raise ValueError("the simulator's wall export no longer lists walls tunnel by tunnel")
    return junctions, per_tunnel


def _tunnel(scene, m: TunnelMap, tunnel, walls: list[dict], light: bool) -> TunnelDrawing:
    name = f"/campus/tunnels/{tunnel.a}-{tunnel.b}"
    path = [m.node(tunnel.a).position, *tunnel.via, m.node(tunnel.b).position]
    floor = scene.add_mesh_simple(
        f"{name}/floor", *strip_mesh(path, m.width_of(tunnel), 0.0),
        color=OPEN_FLOOR if tunnel.open else CLOSED_FLOOR, cast_shadow=False,
        receive_shadow=not light,
    )
    wall_mesh = scene.add_mesh_simple(f"{name}/walls", *wall_boxes_mesh(walls), color=WALL,
                                      cast_shadow=not light, receive_shadow=not light)
    return TunnelDrawing(floor=floor, walls=wall_mesh, open=tunnel.open)


def node_caption(node) -> str:
    """A node's label: its beacon name, and for a dock the building when the name hides it."""
    building = node.building or ""
    if node.kind != "destination" or building.replace("/", "") in node.name:
        return node.name
    return f"{node.name} · {building}"


def _node_label(scene, node) -> Any:
    """Intersections labelled above their beacon, docks below, so close pairs stay readable."""
    above = node.kind == "intersection"
    return scene.add_label(
        f"/campus/labels/{node.name}", node_caption(node),
        anchor="bottom-center" if above else "top-center", font_screen_scale=0.75,
        position=(node.x, node.y, LABEL_HEIGHT_M if above else 0.0),
    )


def _beacon(scene, beacon: dict) -> Any:
    return scene.add_icosphere(f"/campus/beacons/{beacon['name']}", radius=0.4, color=BEACON,
                               subdivisions=1, position=tuple(beacon["position"]),
                               cast_shadow=False)


def _dock(scene, dock: dict) -> Any:
    x, y = dock["emitter"]
    return scene.add_box(f"/campus/docks/{dock['node']}", color=DOCK, dimensions=(0.6, 0.6, 0.3),
                         position=(x, y, 0.15), cast_shadow=False)


def _obstacles(scene, exported: dict, light: bool) -> None:
    for i, c in enumerate(exported["cylinders"]):
        scene.add_cylinder(f"/campus/obstacles/post{i}", radius=c["radius"], height=c["height"],
                           color=(90, 90, 90), position=tuple(c["center"]), cast_shadow=not light)
    for i, b in enumerate(exported["boxes"]):
        scene.add_mesh_simple(f"/campus/obstacles/box{i}", *box_mesh(b["center"], b["size"],
                              b["yaw_rad"]), color=(120, 85, 50), cast_shadow=not light)

