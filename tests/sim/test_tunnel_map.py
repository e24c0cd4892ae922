"""The shared tunnel-map format: parsing, validation errors naming the element, round trips."""

from __future__ import annotations

import json

import pytest

from sim.tunnel_map import (
    SIDES,
    MapError,
    load_map,
    map_to_dict,
    parse_map,
    shipped_map_path,
    validate_map,
)


def maze() -> dict:
    """A fresh copy of the shipped test maze's JSON."""
    return json.loads(shipped_map_path("test-maze").read_text())


def messages(data: dict) -> list[str]:
    """Every issue of a map as `element: message`."""
    return [str(issue) for issue in validate_map(data)]


def test_shipped_maps_validate():
    for name in ("test-maze", "carleton"):
        m = load_map(shipped_map_path(name))
        assert validate_map(json.loads(shipped_map_path(name).read_text())) == []
        assert m.name == name


def test_test_maze_topology():
    m = load_map(shipped_map_path("test-maze"))
    assert len(m.nodes) == 7 and len(m.tunnels) == 6
    assert m.neighbours("I1") == ["I2", "B1", "B2", "B3"]
    assert m.neighbours("I2") == ["B4", "B5", "I1"]
    assert m.side_towards("I2", "I1") == "south"
    assert m.side_towards("I1", "B3") == "west"
    assert m.tunnel_on("B1", "west").a == "I1"
    assert m.tunnel_on("B1", "north") is None
    assert m.node("B4").position == (0.0, 20.0)
    assert m.buildings()["Building 5"] == "B5"
    assert all(m.width_of(t) == 3.0 and t.length_m == 10.0 for t in m.tunnels)


def test_carleton_has_15_locations_16_tunnels_and_a_dock_per_building():
    m = load_map(shipped_map_path("carleton"))
    docks = [n for n in m.nodes if n.name.endswith("Dock")]
    assert len(m.nodes) - len(docks) == 15
    assert len([t for t in m.tunnels if not t.b.endswith("Dock")]) == 16
    assert all(t.estimated for t in m.tunnels) and "estimate" in m.notes.lower()
    buildings = m.buildings()
    assert len(buildings) == 14
    assert all(m.node(node).kind == "destination" for node in buildings.values())
    assert buildings["UC (Nideyinan)"] == "UCDock"
    assert set(m.neighbours("Nicol")) == {"MackenzieMinto", "NicolDock", "CTTC", "Canal"}


def test_unknown_node_raises_key_error():
    m = load_map(shipped_map_path("test-maze"))
    with pytest.raises(KeyError):
        m.node("B9")
    with pytest.raises(KeyError):
        m.side_towards("B1", "B2")


@pytest.mark.parametrize("name", ["test-maze", "carleton"])
def test_round_trip(name):
    m = load_map(shipped_map_path(name))
    assert parse_map(map_to_dict(m)) == m
    assert parse_map(json.loads(json.dumps(map_to_dict(m)))) == m


def test_round_trip_keeps_optional_fields():
    data = maze()
    data["tunnels"][0].update(width_m=2.5, open=False, estimated=True)
    data["obstacles"] = [
        {"near": "I1", "dx_m": -6.0, "dy_m": -1.0, "shape": "cylinder", "radius_m": 0.25},
        {"near": "I2", "dx_m": 0.0, "dy_m": 5.0, "shape": "box", "size_m": [0.5, 1.0],
         "yaw_deg": 30.0},
    ]
    m = parse_map(data)
    assert m.tunnels[0].open is False and m.width_of(m.tunnels[0]) == 2.5
    assert m.obstacles[1].size_m == (0.5, 1.0)
    assert parse_map(map_to_dict(m)) == m


def test_positions_follow_from_a_walk_when_left_out():
    data = maze()
    for node in data["nodes"]:
        del node["x"], node["y"]
    m = parse_map(data)
    assert m.node("I1").position == (0.0, 0.0)
    assert m.node("B4").position == (0.0, 20.0)
    assert m.node("B5").position == (10.0, 10.0)
    assert m.node("B3").position == (-10.0, 0.0)


def test_walk_follows_bends():
    data = maze()
    for node in data["nodes"]:
        del node["x"], node["y"]
    data["tunnels"][5].update(via=[[6.0, 10.0], [6.0, 14.0]], length_m=14.0, side_b="south")
    m = parse_map(data)
    assert m.node("B5").position == pytest.approx((6.0, 18.0))


def test_tunnel_to_unknown_node_is_named():
    data = maze()
    data["tunnels"].append({"a": "I2", "side_a": "west", "b": "B9", "side_b": "east",
                            "length_m": 10.0})
    assert "tunnels[6] (I2-B9): field 'b': unknown node 'B9'" in messages(data)


def test_duplicate_names_are_named():
    data = maze()
    data["nodes"][3]["name"] = "B1"
    assert any(m.startswith("nodes[3] (B1): duplicate name") for m in messages(data))


def test_two_tunnels_on_one_side():
    data = maze()
    data["tunnels"][5].update(side_a="north", b="B5", side_b="south")
    data["nodes"][6].update(x=0.0, y=20.0)
    found = messages(data)
    assert any(m.startswith("tunnels[5] (I2-B5): second tunnel on the north side of I2")
               for m in found)


def test_side_that_disagrees_with_positions():
    data = maze()
    data["tunnels"][1]["side_a"] = "north"
    data["tunnels"][0]["side_a"] = "east"
    data["nodes"][1].update(x=0.0, y=10.0)
    found = messages(data)
    assert any("tunnels[1] (I1-B1): field 'side_a': the tunnel does not leave I1 on its north"
               in m for m in found)


def test_length_that_disagrees_beyond_one_percent():
    data = maze()
    data["tunnels"][2]["length_m"] = 10.05
    assert validate_map(data) == []
    data["tunnels"][2]["length_m"] = 10.2
    assert any(m.startswith("tunnels[2] (I1-B2): field 'length_m'") for m in messages(data))


def test_crossing_tunnels():
    data = maze()
    data["nodes"][6].update(x=10.0, y=-5.0)
    data["tunnels"][5].update(via=[[5.0, 10.0], [5.0, -5.0]], length_m=25.0)
    assert "tunnels[1] (I1-B1): crosses tunnels[5] (I2-B5)" in messages(data)


def test_overlapping_parallel_tunnels():
    data = maze()
    data["nodes"][6].update(x=10.0, y=2.0)
    data["tunnels"][5].update(via=[[5.0, 10.0], [5.0, 2.0]], length_m=18.0)
    found = messages(data)
    assert any(m.startswith("tunnels[1] (I1-B1): overlaps tunnels[5] (I2-B5)") for m in found)
    assert not any("crosses" in m for m in found)


def test_unreachable_node():
    data = maze()
    data["nodes"].append({"name": "I9", "kind": "intersection", "x": 50.0, "y": 50.0})
    assert "nodes[7] (I9): unreachable: no tunnel path from I1" in messages(data)


def test_destination_must_be_a_dead_end():
    data = maze()
    data["nodes"][1]["kind"] = "destination"
    data["nodes"][1]["building"] = "Annex"
    assert any(m.startswith("nodes[1] (I2): a destination must end exactly one")
               for m in messages(data))


@pytest.mark.parametrize(
    ("path", "value", "expected"),
    [
        (("nodes", 0, "kind"), "hub", "nodes[0] (I1): field 'kind' must be one of"),
        (("nodes", 2, "building"), None, "nodes[2] (B1): field 'building' must be"),
        (("nodes", 0, "x"), "zero", "nodes[0] (I1): field 'x' must be a number"),
        (("tunnels", 3, "side_b"), "up", "tunnels[3] (I1-B3): field 'side_b' must be one of"),
        (("tunnels", 0, "length_m"), -1, "tunnels[0] (I1-I2): field 'length_m' must be a positive"),
        (("tunnels", 0, "open"), "yes", "tunnels[0] (I1-I2): field 'open' must be true or false"),
        (("tunnels", 0, "via"), [[1]], "tunnels[0] (I1-I2): field 'via' must be a list"),
        (("tunnel_width_m",), 0, "map: field 'tunnel_width_m' must be a positive number"),
        (("name",), 7, "map: field 'name' must be a non-empty string"),
    ],
)
def test_bad_fields_are_named(path, value, expected):
    data = maze()
    target = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    assert any(m.startswith(expected) for m in messages(data)), messages(data)


def test_bad_obstacles_are_named():
    data = maze()
    data["obstacles"] = [
        {"near": "I1", "dx_m": 1.0, "dy_m": 0.0, "shape": "cone"},
        {"near": "I1", "dx_m": 1.0, "dy_m": 0.0, "shape": "cylinder"},
        {"near": "I1", "dx_m": 1.0, "dy_m": 0.0, "shape": "box", "size_m": [1.0]},
        {"near": "Z", "dx_m": 1.0, "dy_m": 0.0, "shape": "cylinder", "radius_m": 0.2},
    ]
    found = messages(data)
    assert any(m.startswith("obstacles[0] (near I1): field 'shape'") for m in found)
    assert any(m.startswith("obstacles[1] (near I1): field 'radius_m'") for m in found)
    assert any(m.startswith("obstacles[2] (near I1): field 'size_m'") for m in found)
    assert "obstacles[3] (near Z): field 'near': unknown node 'Z'" in found


def test_map_error_lists_every_issue_with_the_source():
    data = maze()
    data["nodes"][0]["kind"] = "hub"
    data["tunnels"][2]["side_a"] = "up"
    with pytest.raises(MapError) as caught:
        parse_map(data, source="maze.json")
    lines = str(caught.value).splitlines()
    assert len(caught.value.issues) == len(lines) >= 2
    assert all(line.startswith("maze.json: ") for line in lines)


def test_load_map_reports_json_line_and_column(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{\n  "name": "x",\n  "nodes": [,]\n}\n')
    with pytest.raises(MapError) as caught:
        load_map(path)
    assert f"{path}:3:13" in str(caught.value)
    assert "invalid JSON" in str(caught.value)


def test_load_map_reports_a_missing_file(tmp_path):
    with pytest.raises(MapError, match="cannot read"):
        load_map(tmp_path / "absent.json")


def test_not_an_object():
    assert [str(i) for i in validate_map([1, 2])] == ["map: must be a JSON object, not list"]


def test_sides_constant():
    assert SIDES == ("north", "east", "south", "west")


def test_tunnels_from_one_node_that_run_side_by_side_overlap():
    data = maze()
    # B3 moves: its tunnel now leaves I1 west, turns round and runs east 2 m above I1-B1.
    data["nodes"][4].update(x=9.0, y=6.0)
    data["tunnels"][3].update(via=[[-4.0, 0.0], [-4.0, 2.0], [9.0, 2.0]], length_m=23.0,
                              side_b="south")
    found = messages(data)
    assert any(m.startswith("tunnels[1] (I1-B1): overlaps tunnels[3] (I1-B3)") for m in found)
    assert "tunnels[0] (I1-I2): crosses tunnels[3] (I1-B3)" in found  # on its way round


def test_tunnel_shorter_than_wide_and_nodes_on_top_of_each_other():
    data = maze()
    data["nodes"][6].update(x=2.0, y=10.0)
    data["tunnels"][5]["length_m"] = 2.0
    found = messages(data)
    assert any(m.startswith("tunnels[5] (I2-B5): field 'length_m': 2 m is shorter") for m in found)
    assert any(m.startswith("nodes[6] (B5): overlaps node I2") for m in found)
