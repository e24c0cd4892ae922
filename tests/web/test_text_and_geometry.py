"""User text made visible, and the map's metres as SVG coordinates."""

from __future__ import annotations

from server.schemas import MapRead, NodeRead, RobotRead, TunnelRead
from server.schemas import PoseRead as Pose
from web import map_svg
from web.text import event_value, user_text, visible


def test_hidden_characters_become_code_points():
    assert visible("a\u202eb\u2066c\x00d\u200be") == "a⟨U+202E⟩b⟨U+2066⟩c⟨U+0000⟩d⟨U+200B⟩e"
    assert visible("Zoë — 東京 مرحبا") == "Zoë — 東京 مرحبا"  # letters of every script stay


def test_user_text_is_escaped_inside_an_isolate():
    assert str(user_text('<b a="1">&')) == "<bdi>&lt;b a=&#34;1&#34;&gt;&amp;</bdi>"
    assert str(user_text(None)) == ""


def small_map() -> MapRead:
    nodes = [NodeRead(name="A", kind="intersection", building=None, x=0, y=0),
             NodeRead(name="B", kind="destination", building="Bee", x=100, y=50)]
    tunnel = TunnelRead(id=7, a="A", b="B", side_a="east", side_b="west", length_m=150,
                        width_m=None, open=False)
    return MapRead(id=1, name="m", revision=1, tunnel_width_m=3, buildings={"Bee": "B"},
                   nodes=nodes, tunnels=[tunnel])


def test_north_is_up_and_the_margin_surrounds_the_map():
    frame = map_svg.frame_of(small_map())
    m = 5 * 100 / 45  # five units of the map's larger extent over 45
    assert frame.margin == round(m, 3)
    m = frame.margin
    assert frame.point(0, 0) == (round(m, 2), round(50 + m, 2))  # south-west: bottom left
    assert frame.point(100, 50) == (round(100 + m, 2), round(m, 2))
    assert frame.view_box == f"0 0 {100 + 2 * m:.2f} {50 + 2 * m:.2f}"


def test_a_bent_tunnel_passes_through_its_bends():
    drawn = map_svg.drawing(small_map(), {("A", "B"): [[100.0, 0.0]]})
    m = drawn.frame.margin
    low, high, right = round(50 + m, 2), round(m, 2), round(100 + m, 2)
    assert drawn.tunnels[0].points == f"{round(m, 2)},{low} {right},{low} {right},{high}"
    assert not drawn.tunnels[0].open


def test_a_robot_is_at_its_pose_else_at_its_last_beacon():
    robot = RobotRead(id=1, name="r", online=True, last_seen_at=None, layer=None, battery=None,
                      docked=True, last_beacon="B", pose=None, home=None, trip_id=None,
                      state="idle")
    assert map_svg.robot_position(robot, small_map()) == (100, 50)
    posed = robot.model_copy(update={"pose": Pose(x=5.0, y=6.0, yaw=0.0)})
    assert map_svg.robot_position(posed, small_map()) == (5.0, 6.0)
    assert map_svg.robot_position(robot.model_copy(update={"last_beacon": None}),
                                  small_map()) is None


def test_each_building_is_labelled_once_at_its_dock():
    nodes = [NodeRead(name="Loeb", kind="intersection", building="Loeb", x=0, y=0),
             NodeRead(name="LoebDock", kind="destination", building="Loeb", x=0, y=-6),
             NodeRead(name="Junction", kind="intersection", building=None, x=0, y=50)]
    tunnels = [TunnelRead(id=1, a="Loeb", b="LoebDock", side_a="south", side_b="north",
                          length_m=6, width_m=None, open=True),
               TunnelRead(id=2, a="Loeb", b="Junction", side_a="north", side_b="south",
                          length_m=50, width_m=None, open=True)]
    campus = MapRead(id=1, name="c", revision=1, tunnel_width_m=3, buildings={"Loeb": "LoebDock"},
                     nodes=nodes, tunnels=tunnels)
    labels = {n["name"]: n["label"] for n in map_svg.drawing(campus, {}).nodes}
    assert labels == {"Loeb": None, "LoebDock": "Loeb", "Junction": "Junction"}


def test_event_values_read_as_words():
    assert event_value(["B2", "I1", "B4"]) == "B2 → I1 → B4"
    assert event_value(True) == "yes" and event_value(0.5) == "0.5"
    assert event_value({"x": 1.0, "y": 2.0}) == "x 1.0, y 2.0"
