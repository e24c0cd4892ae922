"""A dock holds one robot (`server/domain/docks.py`, pure): who holds a dock, who may take a
delivery from one, who makes way, and where to."""

from __future__ import annotations

from datetime import UTC, datetime

from server.domain.assignment import IdleRobot, QueuedDelivery, match
from server.domain.docks import (
    PickupRule,
    Place,
    docks_of,
    free_for,
    holders,
    in_ring,
    must_make_way,
    refuge,
)

T0 = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)
# A star: the hub H, docks A, B, C, D at the ends of its arms (A 1 m away, B 2 m, C 3 m, D 4 m).
ARMS = {"A": 1.0, "B": 2.0, "C": 3.0, "D": 4.0}
NODES = {"H": "intersection", **dict.fromkeys(ARMS, "destination")}
DOCKS = docks_of(NODES)


def star_distance(start, goal):
    """Route length on the star: along one arm, or in along one and out along the other."""
    if start is None:
        return float("inf")
    if start == goal:
        return 0.0
    return ARMS.get(start, 0.0) + ARMS.get(goal, 0.0)


def test_the_docks_are_the_maps_destinations():
    assert {"A", "B", "C", "D"} == DOCKS


def test_a_dock_is_held_by_the_robot_at_it_and_by_the_robot_whose_leg_ends_there():
    places = [
        Place(1, at="A", idle=True),  # idle, docked at A
        Place(2, at="H", heading="B"),  # on its way to B
        Place(3, at="C", heading="C"),  # docked at C, waiting for loading
        Place(4, at="D", waiting_for="B"),  # at D, its next leg (to B) not started
    ]
    holds = holders(places, DOCKS)
    assert holds == {"A": {1}, "B": {2}, "C": {3}, "D": {4}}  # the hub is no dock
    assert not free_for("B", 4, holds)  # robot 4 must wait for robot 2 to be done at B
    assert free_for("B", 2, holds) and free_for("H", 4, holds)


def test_a_robot_leaving_a_dock_holds_it_until_it_has_left_and_its_next_dock_as_well():
    holds = holders([Place(1, at="A", heading="B")], DOCKS)
    assert holds == {"A": {1}, "B": {1}}


def test_a_matching_sends_no_second_robot_to_a_held_pickup():
    deliveries = [QueuedDelivery(10, False, T0, "A"), QueuedDelivery(11, False, T0, "B")]
    robots = [IdleRobot(7, "H"), IdleRobot(8, "C")]
    busy_at_a = holders([Place(5, at="A", heading="A"), Place(7, "H"), Place(8, "C")], DOCKS)
    pairs = match(deliveries, robots, star_distance, PickupRule(busy_at_a, [7, 8]))
    assert pairs == [(11, 7)]  # A is held by a busy robot: its mail waits in the queue


def test_the_idle_robot_at_a_pickup_is_the_one_that_takes_it():
    deliveries = [QueuedDelivery(10, False, T0, "A")]
    robots = [IdleRobot(7, "H"), IdleRobot(8, "A")]
    holds = holders([Place(7, "H", idle=True), Place(8, "A", idle=True)], DOCKS)
    assert match(deliveries, robots, star_distance, PickupRule(holds, [7, 8])) == [(10, 8)]


def test_two_deliveries_from_one_dock_go_to_one_robot_at_a_time():
    deliveries = [QueuedDelivery(10, False, T0, "B"), QueuedDelivery(11, False, T0, "B")]
    robots = [IdleRobot(7, "A"), IdleRobot(8, "C")]
    rule = PickupRule(holders([Place(7, "A"), Place(8, "C")], DOCKS), [7, 8])
    assert match(deliveries, robots, star_distance, rule) == [(10, 7)]
    assert match(deliveries, robots, star_distance) == [(10, 7), (11, 8)]  # without the rule


def test_an_idle_robot_makes_way_only_for_a_robot_that_waits_for_its_dock():
    places = [Place(1, at="A", idle=True), Place(2, at="B", waiting_for="A")]
    holds = holders(places, DOCKS)
    assert must_make_way(1, places, holds)
    assert not must_make_way(1, [places[0], Place(2, at="B", waiting_for="C")], holds)
    assert not must_make_way(2, places, holds)  # robot 2 waits for robot 1, not in a ring


def test_a_swap_is_a_ring_and_either_robot_may_break_it():
    places = [Place(1, at="A", waiting_for="B"), Place(2, at="B", waiting_for="A")]
    holds = holders(places, DOCKS)
    assert in_ring(1, places, holds) and in_ring(2, places, holds)
    assert must_make_way(1, places, holds)


def test_a_ring_through_three_robots_and_a_chain_that_is_none():
    ring = [
        Place(1, at="A", waiting_for="B"),
        Place(2, at="B", waiting_for="C"),
        Place(3, at="C", waiting_for="A"),
    ]
    assert in_ring(2, ring, holders(ring, DOCKS))
    chain = [*ring[:2], Place(3, at="C", heading="D")]  # robot 3 is driving on: no ring
    assert not in_ring(1, chain, holders(chain, DOCKS))


def test_the_refuge_is_the_nearest_dock_nobody_holds_or_waits_for():
    places = [Place(1, at="A", waiting_for="B"), Place(2, at="B", waiting_for="A")]
    holds = holders(places, DOCKS)
    assert refuge("A", holds, places, DOCKS, star_distance) == "C"  # C (4 m) before D (5 m)
    waited = [*places, Place(3, at="H", heading="D"), Place(4, at="H", waiting_for="C")]
    assert refuge("A", holders(waited, DOCKS), waited, DOCKS, star_distance) is None


def test_no_refuge_over_closed_tunnels():
    def closed_to_c(start, goal):
        return None if "C" in (start, goal) else star_distance(start, goal)

    places = [Place(1, at="A", waiting_for="B"), Place(2, at="B", waiting_for="A")]
    holds = holders(places, DOCKS)
    assert refuge("A", holds, places, DOCKS, closed_to_c) == "D"
