"""Which robot gets which delivery: urgent first, then oldest; each to its nearest idle robot."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

from server.domain.assignment import IdleRobot, QueuedDelivery, choose_delivery, queue_order

T0 = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)
POSITIONS = {"west": 0.0, "middle": 50.0, "east": 100.0}


def line_distance(start, goal):
    """Robots and pickups on a line; an unknown start is infinitely far."""
    if start is None:
        return float("inf")
    return abs(POSITIONS[start] - POSITIONS[goal])


def delivery(id_, pickup="west", urgent=False, age_s=0.0):
    return QueuedDelivery(id_, urgent, T0 - timedelta(seconds=age_s), pickup)


def test_queue_order_urgent_first_then_oldest():
    queue = [
        delivery(1, age_s=10),
        delivery(2, urgent=True, age_s=1),
        delivery(3, age_s=60),
        delivery(4, urgent=True, age_s=30),
    ]
    assert [d.id for d in queue_order(queue)] == [4, 2, 3, 1]


def test_the_nearest_idle_robot_takes_the_head_of_the_queue():
    robots = [IdleRobot(1, "east"), IdleRobot(2, "west")]
    queue = [delivery(10, pickup="west")]
    assert choose_delivery(2, queue, robots, line_distance) == 10
    assert choose_delivery(1, queue, robots, line_distance) is None


def test_a_farther_robot_gets_the_next_delivery():
    robots = [IdleRobot(1, "east"), IdleRobot(2, "west")]
    queue = [delivery(10, pickup="west", age_s=5), delivery(11, pickup="west")]
    assert choose_delivery(1, queue, robots, line_distance) == 11
    assert choose_delivery(2, queue, robots, line_distance) == 10


def test_urgent_goes_first_even_if_younger():
    robots = [IdleRobot(1, "middle")]
    queue = [delivery(10, pickup="west", age_s=100), delivery(11, pickup="east", urgent=True)]
    assert choose_delivery(1, queue, robots, line_distance) == 11


def test_unreachable_pickups_are_skipped_and_unknown_places_come_last():
    def distance(start, goal):
        return None if goal == "east" else line_distance(start, goal)

    robots = [IdleRobot(1, None), IdleRobot(2, "middle")]
    queue = [
        delivery(10, pickup="east", age_s=9),
        delivery(11, pickup="west", age_s=5),
        delivery(12, pickup="west"),
    ]
    assert choose_delivery(2, queue, robots, distance) == 11
    assert choose_delivery(1, queue, robots, distance) == 12


def test_ties_go_to_the_lower_robot_id():
    robots = [IdleRobot(7, "west"), IdleRobot(3, "west")]
    assert choose_delivery(3, [delivery(1)], robots, line_distance) == 1
    assert choose_delivery(7, [delivery(1)], robots, line_distance) is None


def test_match_pairs_the_whole_queue_without_giving_a_robot_twice():
    from server.domain.assignment import match

    robots = [IdleRobot(1, "west"), IdleRobot(2, "east")]
    queue = [
        delivery(10, pickup="west", age_s=3),
        delivery(11, pickup="west", age_s=2),
        delivery(12, pickup="east", age_s=1),
    ]
    assert match(queue, robots, line_distance) == [(10, 1), (11, 2)]
